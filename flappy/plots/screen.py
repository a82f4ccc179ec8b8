"""The game's own picture as pixels: its colours and the numpy rasteriser behind ``render()``.

Introduced in notebook 01. :meth:`flappy.env.FlappyBirdEnv.render` returns
:func:`render_frame`, the episode player (:mod:`flappy.plots.frames`) paints its
plan on it, and :mod:`flappy.plots.base` takes its palette from these colours.
numpy only, no matplotlib: the envs draw with it without loading a plotting library.
"""

from __future__ import annotations

import numpy as np

from flappy import physics as ph

SKY = np.array([112, 197, 206], dtype=np.uint8)
PIPE_GREEN = np.array([84, 160, 52], dtype=np.uint8)
BIRD_YELLOW = np.array([250, 200, 40], dtype=np.uint8)
# The rules test the bird's centre against a 75 px opening; a body of radius 15
# then stays inside an opening 30 px taller. Openings are drawn that tall, so the
# drawn bird never overlaps a drawn pipe unless it crashed.
DRAWN_GAP_HALF = ph.GAP_HALF + ph.BIRD_RADIUS


def pipe_pixels(gaps: np.ndarray, t: int) -> np.ndarray:
    """``(SCREEN_HEIGHT, SCREEN_WIDTH)`` bool: where pipes are drawn after ``t`` steps.

    Pipe ``k`` fills columns ``[x_k - 30, x_k + 30)`` except its openings, drawn
    ``DRAWN_GAP_HALF`` (52.5 px) either side of each gap centre.

    Args:
        gaps: ``(P, 2)`` gap centres of this episode's pipes, px (NaN rows: not spawned).
        t: steps since reset.
    """
    solid = np.zeros((ph.SCREEN_HEIGHT, ph.SCREEN_WIDTH), dtype=bool)
    rows = np.arange(ph.SCREEN_HEIGHT)
    for k in range(len(gaps)):
        left = int(ph.pipe_x(k, t)) - ph.PIPE_HALF_WIDTH
        cols = slice(max(left, 0), min(left + ph.PIPE_WIDTH, ph.SCREEN_WIDTH))
        if cols.start >= cols.stop or np.isnan(gaps[k, 0]):
            continue
        wall = (np.abs(rows - gaps[k, 0]) > DRAWN_GAP_HALF) & (np.abs(rows - gaps[k, 1]) > DRAWN_GAP_HALF)
        solid[wall, cols] = True
    return solid


def bird_pixels(y: float) -> np.ndarray:
    """``(SCREEN_HEIGHT, SCREEN_WIDTH)`` bool: the bird's disc (pixels strictly within its radius)."""
    yy, xx = np.ogrid[: ph.SCREEN_HEIGHT, : ph.SCREEN_WIDTH]
    return (yy - y) ** 2 + (xx - ph.BIRD_X) ** 2 < ph.BIRD_RADIUS**2


def render_frame(y: float, gaps: np.ndarray, t: int) -> np.ndarray:
    """Draw one frame with numpy: ``(SCREEN_HEIGHT, SCREEN_WIDTH, 3)`` uint8.

    Args:
        y: the bird's height, px. gaps: ``(P, 2)`` gap centres of this episode's
        pipes, px. t: steps since reset.
    """
    frame = np.empty((ph.SCREEN_HEIGHT, ph.SCREEN_WIDTH, 3), dtype=np.uint8)
    frame[:] = SKY
    frame[pipe_pixels(gaps, t)] = PIPE_GREEN
    frame[bird_pixels(y)] = BIRD_YELLOW
    return frame
