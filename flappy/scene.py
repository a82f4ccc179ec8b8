"""Drawing the world: pipes, the bird, its path and its plans.

Introduced in notebook 01; :mod:`flappy.plots`, :mod:`flappy.frames` and
:mod:`flappy.pd_plots` build on these pieces, and ``flappy.plots`` re-exports
them. One convention in every picture: the vertical axis is the
screen's ``y`` in pixels, 0 at the top, drawn inverted so that up on the screen
is up on the page. Horizontally a picture is in *world* coordinates, where the
pipes stand still (pipe ``k``'s left edge at ``880 + 200 k`` px) and the bird
moves right 3 px a step (``episode.world_x()``), or in *screen* coordinates,
where the bird stays at ``x = 80`` px, as in the game. Around a double pipe,
heights are measured from the centre of its wall (``HALF``): the upper
opening at -75 px, the lower one at +75 px.
"""

from __future__ import annotations

import importlib
import warnings

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

from flappy import physics as ph
from flappy.env import BIRD_YELLOW, PIPE_GREEN, SKY, FlappyBirdVectorEnv
from flappy.rollout import Episode

PIPE_COLOR, SKY_COLOR, BIRD_COLOR = (tuple(c / 255) for c in (PIPE_GREEN, SKY, BIRD_YELLOW))
UPPER_COLOR, LOWER_COLOR = "tab:blue", "tab:orange"  # the expert's two choices, in every figure
BC_COLOR = "tab:red"
Y_LABEL = "screen y (px, 0 = top)"
CAUSE_WORDS = {"ceiling": "into the ceiling", "floor": "into the floor", "pipe": "into a pipe",
               "between_gaps": "into the wall between the two gaps"}
HALF = ph.DOUBLE_GAP_SEPARATION / 2  # a double pipe's openings sit this far above and below its wall's centre
MODES = (ph.START_Y - HALF, ph.START_Y + HALF)  # a double pipe's two openings, centred on the screen, px


def new_axes(ax: Axes | None, figsize: tuple[float, float] = (8.0, 4.5)) -> Axes:
    """Return ``ax``, or the Axes of a new figure of ``figsize`` inches when it is None."""
    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def screen_y_axis(ax: Axes, top: float = 0.0, bottom: float = ph.SCREEN_HEIGHT, label: str = Y_LABEL) -> Axes:
    """Show screen ``y`` from ``top`` (small y, drawn at the top) to ``bottom``."""
    ax.set_ylim(bottom, top)
    ax.set_ylabel(label)
    return ax


def gap_place(p: float, modes: tuple[float, float]) -> str:
    """Where a prediction ``p`` (px) lands around two openings centred at ``modes`` (px).

    ``"the upper gap"`` or ``"the lower gap"`` within ``GAP_HALF`` of its centre
    (the nearer one when both are), ``"the wall"`` strictly between the two
    openings, else ``"neither gap"`` (outside both).
    """
    lo, hi = sorted(modes)
    near = min((abs(p - lo), "the upper gap"), (abs(p - hi), "the lower gap"))
    if near[0] <= ph.GAP_HALF:
        return near[1]
    return "the wall" if lo < p < hi else "neither gap"


def pipe_left(k: int) -> float:
    """World x of pipe ``k``'s left edge, px: ``880 + 200 k``."""
    return float(ph.FIRST_PIPE_X + ph.PIPE_SPACING * k)


def is_double(gaps: np.ndarray) -> np.ndarray:
    """Which pipes of ``gaps (..., 2)`` have two openings: bool ``(...)``."""
    gaps = np.asarray(gaps)
    return gaps[..., 1] - gaps[..., 0] > ph.GAP_HEIGHT


def draw_pipe(ax: Axes, left: float, gap1: float, gap2: float, top: float = 0.0,
              bottom: float = ph.SCREEN_HEIGHT) -> None:
    """One pipe: green blocks from ``top`` to ``bottom`` around openings centred at ``gap1``, ``gap2`` px."""
    centres = sorted({float(gap1), float(gap2)})
    edges = [top, *(c + d for c in centres for d in (-ph.GAP_HALF, ph.GAP_HALF)), bottom]
    for y0, y1 in zip(edges[::2], edges[1::2]):
        if y1 > y0:
            ax.add_patch(Rectangle((left, y0), ph.PIPE_WIDTH, y1 - y0, fc=PIPE_COLOR, ec="#2d5a1b"))


def draw_world(ax: Axes, gaps: np.ndarray, left: float, right: float) -> None:
    """Sky and every pipe of ``gaps (P, 2)`` between world x ``left`` and ``right``, screen y pointing up."""
    ax.set_facecolor(SKY_COLOR)
    for k, (gap1, gap2) in enumerate(gaps):
        if right > pipe_left(k) and pipe_left(k) + ph.PIPE_WIDTH > left:
            draw_pipe(ax, pipe_left(k), gap1, gap2)
    ax.set_xlim(left, right)
    screen_y_axis(ax)
    ax.set_xlabel("world x (px)")


def draw_bird(ax: Axes, x: float, y: float) -> None:
    """The bird, a 15 px disc centred at ``(x, y)`` px (round when the aspect is equal)."""
    ax.add_patch(Circle((x, y), ph.BIRD_RADIUS, facecolor=BIRD_COLOR, edgecolor="black", zorder=5))


def draw_chunks(ax: Axes, made: np.ndarray, chunks: np.ndarray, execute: int,
                colors: tuple[str, ...] = (BC_COLOR,)) -> tuple[list[Line2D], list[Line2D]]:
    """Predicted chunks in world coordinates: the ``execute`` played targets filled, the rest as rings.

    Consecutive chunks take turns in ``colors`` so that overlapping ones stay
    apart; all chunks of one colour are one line, which keeps a redraw fast.

    Args:
        made: ``(Q,)`` the steps they were predicted at. chunks: ``(Q, chunk)`` targets in [0, 1].

    Returns:
        the lines of the executed dots and of the discarded rings, one per colour (for a legend).
    """
    made, chunks = np.atleast_1d(made), np.atleast_2d(chunks)
    size = chunks.shape[1]
    cx = ph.BIRD_X + ph.PIPE_SPEED * (made[:, None] + np.arange(size + 1))  # (Q, chunk + 1) world px
    cy = np.concatenate([chunks * ph.SCREEN_HEIGHT, np.full((len(made), 1), np.nan)], axis=1)  # NaN: pen up
    executed, discarded = [], []
    for n, color in enumerate(colors):
        x, y = cx[n :: len(colors)], cy[n :: len(colors)]
        ax.plot(x.ravel(), y.ravel(), color=color, lw=0.8, alpha=0.5)
        executed += ax.plot(x[:, :execute].ravel(), y[:, :execute].ravel(), "o", color=color, ms=5,
                            label=f"executed: the first {execute} of {size}" if n == 0 else None)
        discarded += ax.plot(x[:, execute:].ravel(), y[:, execute:].ravel(), "o", mfc="white", mec=color, ms=5,
                             alpha=0.6, label="predicted, then discarded" if n == 0 else None)
    return executed, discarded


def chunk_at(episode: Episode, t: int) -> tuple[int, np.ndarray] | None:
    """The chunk played at step ``t``: (its step of prediction, ``(chunk,)`` targets); None for the expert."""
    if len(episode.chunks) == 0:
        return None
    q = max(int(np.searchsorted(episode.chunk_steps, t, side="right")) - 1, 0)
    return int(episode.chunk_steps[q]), episode.chunks[q]


def executed_steps(episode: Episode) -> int:
    """How many targets of each chunk were played: the spacing of the queries (10 by default)."""
    steps = episode.chunk_steps
    return int(steps[1] - steps[0]) if len(steps) > 1 else episode.chunks.shape[1]


def plot_scene(episode: Episode, t: int = 0, ax: Axes | None = None) -> Axes:
    """The screen at step ``t`` in world coordinates: pipes, the path so far, the bird and its chunk.

    Introduced in notebook 01; the building block of the trajectory figures.

    Args:
        episode: a recorded :class:`~flappy.rollout.Episode`. t: ``0 <= t <= episode.length``.
    """
    ax = new_axes(ax, (8.0, 4.8))
    t = int(np.clip(t, 0, episode.length))
    x = episode.world_x()  # (T + 1,)
    draw_world(ax, episode.gaps, x[t] - ph.BIRD_X, x[t] - ph.BIRD_X + ph.SCREEN_WIDTH)
    ax.plot(x[: t + 1], episode.bird_y[: t + 1], color="black", lw=1.2, label="path flown")
    if chunk_at(episode, t) is not None:
        draw_chunks(ax, *chunk_at(episode, t), executed_steps(episode))
    draw_bird(ax, x[t], episode.bird_y[t])
    ax.set_aspect("equal")
    ax.set_title(f"Step {t} of {episode.length}")
    return ax


def plot_pipes(difficulty: str, seed: int = 0, num_pipes: int = 10, ax: Axes | None = None) -> Axes:
    """The first pipes of the real environment reset with ``seed`` (the bird starts 800 px before them).

    Introduced in notebook 01, to compare ``"easy"`` with ``"hard"``. In hard mode
    a dotted line runs from each single opening to the wall of the double pipe
    after it: the bird arrives lined up with the wall.
    """
    ax = new_axes(ax, (10.0, 3.0))
    env = FlappyBirdVectorEnv(1, difficulty)
    env.reset(seed=seed)
    gaps = env.gaps[0, :num_pipes]  # (num_pipes, 2) px
    draw_world(ax, gaps, pipe_left(0) - 40, pipe_left(num_pipes - 1) + ph.PIPE_WIDTH + 40)
    for k in range(len(gaps) - 1):
        if is_double(gaps[k + 1]) and not is_double(gaps[k]):
            wall = gaps[k + 1].mean()
            ax.plot([pipe_left(k) + ph.PIPE_WIDTH, pipe_left(k + 1)], [wall, wall], ":", color="k", lw=1.5)
    ax.set_aspect("equal")
    ax.set_title("Easy: every pipe has one opening" if difficulty == "easy" else
                 "Hard: one opening, then two; the single one lines up with the wall between them")
    return ax


def busiest_window(episode: Episode, steps: int = 90) -> tuple[int, int]:
    """The ``(start, stop)`` steps of the ``steps``-long stretch in which the bird climbs or dives most."""
    steps = min(steps, episode.length)
    travel = [np.ptp(episode.bird_y[s : s + steps + 1]) for s in range(episode.length - steps + 1)]
    start = int(np.argmax(travel))
    return start, start + steps


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``4th``, ``11th``, ``21st``."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def plan_stride(chunk: int, execute: int) -> int:
    """Show every ``k``-th plan, so that at most two plans overlap at any step: ``ceil(chunk / (2 execute))``."""
    return max(1, -(-chunk // (2 * execute)))


def plot_receding_horizon(
    episode: Episode, start: int | None = None, stop: int | None = None, ax: Axes | None = None
) -> Axes:
    """The chunks a policy predicted along an episode, over the path it flew, in world coordinates.

    Introduced in notebook 03 (and drawn by :func:`flappy.widgets.chunking_widget`).
    A triangle marks each query; its chunk's executed targets are filled dots,
    the rest (predicted, then thrown away when the policy re-plans) rings.
    The dots are target heights: the PD controller steers the bird towards
    them, so the path lags behind. Successive plans alternate red and purple;
    when they overlap more than twice (``execute`` small against ``chunk``)
    only every :func:`plan_stride`-th plan is drawn, and the legend says so.

    Args:
        episode: recorded by ``evaluate(..., record=True)`` or ``simulate_chunking``.
        start, stop: the steps to show; by default :func:`busiest_window`.
    """
    if len(episode.chunks) == 0:
        raise ValueError("this episode has no predicted chunks: record one with evaluate(..., record=True)")
    ax = new_axes(ax, (8.0, 4.5))
    if start is None or stop is None:
        start, stop = busiest_window(episode)
    stop = min(int(stop), episode.length)
    start = min(max(0, int(start)), stop)
    x, execute, size = episode.world_x(), executed_steps(episode), episode.chunks.shape[1]
    draw_world(ax, episode.gaps, x[start], x[stop] + ph.PIPE_SPEED * size)
    (path,) = ax.plot(x[start : stop + 1], episode.bird_y[start : stop + 1], color="black", lw=2)
    every = plan_stride(size, execute)
    shown = np.flatnonzero((episode.chunk_steps >= start) & (episode.chunk_steps <= stop))[::every]
    made = episode.chunk_steps[shown]
    executed, discarded = draw_chunks(ax, made, episode.chunks[shown], execute, ("tab:red", "tab:purple"))
    (replan,) = ax.plot(x[made], episode.bird_y[made], "v", color="black", ms=7)
    heights = np.r_[episode.bird_y[start : stop + 1], episode.chunks[shown].ravel() * ph.SCREEN_HEIGHT]
    pad = max(25.0, 0.15 * np.ptp(heights))
    screen_y_axis(ax, max(0.0, heights.min() - pad), min(float(ph.SCREEN_HEIGHT), heights.max() + pad))
    if episode.crash_cause is not None and stop == episode.length:
        ax.set_title(f"Predict {size}, execute {execute}: the bird crashes ({episode.crash_cause})")
    else:
        ax.set_title(f"Predict {size}, execute {execute}, then re-plan from where the bird really is")
    plans = "every plan shown" if every == 1 else f"every {_ordinal(every)} plan shown"
    replans = "re-plan every step" if execute == 1 else f"re-plan every {execute} steps"
    labels = ["path flown (the PD controller lags behind the targets)",
              f"executed targets: the first {execute} of {size}", "predicted targets, then discarded",
              f"{replans} ({plans})"]
    alternate = "; successive plans red / purple" if len(made) > 1 else ""
    ax.legend([path, tuple(executed), tuple(discarded), replan], labels, handler_map={tuple: HandlerTuple(None)},
              title=f"dots: target heights{alternate}", title_fontsize=8, loc="best", fontsize=8, framealpha=0.9)
    return ax


# Pictures that moved to modules of their own; still found here, with a
# warning that names the new home, so that notebooks written before keep working.
_MOVED = {name: "flappy.frames" for name in ("default_step", "episode_frame", "frame_caption", "plot_frame")}
_MOVED.update({name: "flappy.pd_plots" for name in ("edge_crash", "pd_response", "plot_pd_response")})


def __getattr__(name: str):
    if name in _MOVED:
        home = _MOVED[name]
        warnings.warn(f"flappy.scene.{name} is now {home}.{name} (fb.{home.split('.')[1]}.{name})",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(home), name)
    raise AttributeError(f"module 'flappy.scene' has no attribute {name!r}")
