"""The episode player's frames: the game's picture at one step, with the plan on it.

Introduced in notebook 06 (drawn by :func:`flappy.widgets.episode_player`);
:func:`plot_frame` is the player's static picture, so that a reader of the
committed notebook sees the same frame the widget opens on.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.patches import Circle, Rectangle

from flappy import physics as ph
from flappy.plots.base import BC_COLOR, CAUSE_WORDS, Y_LABEL, chunk_at, executed_steps, legend_outside, new_axes, wrap
from flappy.plots.screen import render_frame
from flappy.rollout import Episode

# RGB of the plan painted on a frame: executed targets (vermillion), discarded ones (white), the expert's
# (blue), the path flown (white), and the dark ring around every dot, which keeps it visible on the bird
_EXECUTED, _DISCARDED, _EXPERT_PLAN, _TRAIL, _RING = (
    np.array(c, dtype=np.uint8)
    for c in ((213, 94, 0), (255, 255, 255), (0, 114, 178), (255, 255, 255), (20, 20, 20))
)


def default_step(episode: Episode) -> int:
    """The step whose frame shows the lesson: where the episode player opens.

    A policy that crashed: its last query at least 12 steps before the crash,
    when its plan runs into what it will hit. The hard-mode expert: 8 steps
    after its first coin flip, when its plan has turned to one gap. Otherwise
    the step at which the first pipe is 200 px ahead of the bird.
    """
    if len(episode.chunks) and episode.crash_cause is not None:
        early = episode.chunk_steps[episode.chunk_steps <= episode.length - 12]
        return int(early[-1]) if len(early) else max(0, episode.length - 12)
    if episode.commitment is not None and np.any(episode.commitment >= 0):
        return min(int(np.argmax(episode.commitment >= 0)) + 8, episode.length)
    return min(episode.length, (ph.FIRST_PIPE_X - ph.BIRD_X - 200) // ph.PIPE_SPEED)


def _ringed(frame: np.ndarray, xs: np.ndarray, ys: np.ndarray, color: np.ndarray, radius: int = 4) -> None:
    """Dots of ``color`` with a dark ring: readable on the sky, the pipes and the bird."""
    _stamp(frame, xs, ys, _RING, radius + 1)
    _stamp(frame, xs, ys, color, radius - 1)


def _stamp(frame: np.ndarray, xs: np.ndarray, ys: np.ndarray, color: np.ndarray, radius: int = 3) -> None:
    """Paint discs of ``radius`` px centred at ``(xs, ys)`` into ``frame``, in place, clipped to it."""
    dy, dx = np.nonzero(np.hypot(*np.ogrid[-radius : radius + 1, -radius : radius + 1]) <= radius)
    rows = (np.round(ys)[:, None] + dy - radius).astype(int).ravel()
    cols = (np.round(xs)[:, None] + dx - radius).astype(int).ravel()
    keep = (rows >= 0) & (rows < frame.shape[0]) & (cols >= 0) & (cols < frame.shape[1])
    frame[rows[keep], cols[keep]] = color


def _centre_rule(frame: np.ndarray, gaps: np.ndarray, t: int) -> None:
    """Dashes where the collision rule puts each opening's edges for the bird's *centre* (gap ± 37.5 px).

    The game draws openings 30 px taller than that (:data:`flappy.plots.screen.DRAWN_GAP_HALF`), so that the
    drawn bird's body fits; a target between a dash and the drawn green edge still crashes.
    """
    for k, centres in enumerate(gaps):
        if np.isnan(centres[0]):
            continue
        left = int(ph.pipe_x(k, t)) - ph.PIPE_HALF_WIDTH
        cols = np.arange(max(left, 0), min(left + ph.PIPE_WIDTH, ph.SCREEN_WIDTH))
        cols = cols[(cols - left) % 8 < 5]  # dashes of 5 px, gaps of 3
        for centre in set(centres.tolist()):
            for edge in (centre - ph.GAP_HALF, centre + ph.GAP_HALF):
                row = int(round(edge))
                if 0 <= row < frame.shape[0] - 1 and len(cols):
                    frame[row : row + 2, cols] = _RING


def episode_frame(episode: Episode, t: int, trail: int = 25) -> np.ndarray:
    """The game's frame at step ``t`` with the plan drawn on it: ``(448, 800, 3)`` uint8.

    Introduced in notebook 06 (drawn by :func:`flappy.widgets.episode_player`). A
    policy's frame shows the chunk it is playing: the targets it will execute
    vermillion, those it will discard white, every dot ringed in black and
    painted over the bird, so none hides under it. Black dashes across each
    opening mark the collision rule for the bird's centre (:func:`_centre_rule`):
    the green is drawn 15 px further out, for the bird's body. The expert's frame shows its
    next 20 targets in blue: the chunk a policy learns there. White: the last ``trail`` positions.
    """
    t = int(np.clip(t, 0, episode.length))
    frame = render_frame(float(episode.bird_y[t]), episode.gaps, t)
    _centre_rule(frame, episode.gaps, t)
    past = np.arange(max(0, t - trail), t)
    _stamp(frame, ph.BIRD_X - ph.PIPE_SPEED * (t - past), episode.bird_y[past], _TRAIL, radius=2)
    if chunk_at(episode, t) is None:
        plan = episode.actions[t : t + 20]
        _ringed(frame, ph.BIRD_X + ph.PIPE_SPEED * np.arange(len(plan)), plan * ph.SCREEN_HEIGHT, _EXPERT_PLAN)
        return frame
    made, chunk = chunk_at(episode, t)
    j = np.arange(len(chunk))
    xs, ys, ahead = ph.BIRD_X + ph.PIPE_SPEED * (made + j - t), chunk * ph.SCREEN_HEIGHT, j >= t - made
    played = j < executed_steps(episode)
    _ringed(frame, xs[ahead & ~played], ys[ahead & ~played], _DISCARDED)
    _ringed(frame, xs[ahead & played], ys[ahead & played], _EXECUTED)
    return frame


def frame_caption(episode: Episode, t: int) -> str:
    """One line on what the frame of step ``t`` shows, in plain words: the player's caption and the static frame's."""
    t = int(np.clip(t, 0, episode.length))
    end = (f"crashes {CAUSE_WORDS[episode.crash_cause]} at step {episode.length}" if episode.crash_cause
           else "no crash")
    if len(episode.chunks):
        plan = f"Orange dots: the {executed_steps(episode)} targets it will execute; white: planned, then discarded"
    else:
        plan = "Blue: the expert's next 20 targets"
        if episode.commitment is not None and t < episode.length and episode.commitment[t] >= 0:
            plan += ", committed to the " + ("upper" if episode.commitment[t] == 0 else "lower") + " gap"
    return f"Step {t} of {episode.length}: it {end}. {plan}. Dashes: where its centre must pass"


def _show_the_collision(ax: Axes, episode: Episode, t: int) -> None:
    """Over a crashing plan's frame: the bird's body at the plan's last dot, and each double pipe's wall as
    the collision rule sees the bird's centre (hatched, between the dashes), so the picture alone shows where
    the plan ends."""
    made, chunk = chunk_at(episode, t)
    j = np.arange(len(chunk))
    ahead = j >= t - made
    xs = ph.BIRD_X + ph.PIPE_SPEED * (made + j[ahead] - t)
    ys = chunk[ahead] * ph.SCREEN_HEIGHT
    if len(xs):
        ax.add_patch(Circle((xs[-1], ys[-1]), ph.BIRD_RADIUS, fill=False, ec="black", lw=2, ls="--", zorder=3,
                            label="the bird at the\nplan's last dot"))
    labelled = False
    for k, (gap1, gap2) in enumerate(episode.gaps):
        if np.isnan(gap1) or gap2 - gap1 <= ph.GAP_HEIGHT:
            continue
        left = int(ph.pipe_x(k, t)) - ph.PIPE_HALF_WIDTH
        if left + ph.PIPE_WIDTH < 0 or left > ph.SCREEN_WIDTH:
            continue
        top, bottom = gap1 + ph.GAP_HALF, gap2 - ph.GAP_HALF
        ax.add_patch(Rectangle((left, top), ph.PIPE_WIDTH, bottom - top, fc=(*to_rgb(BC_COLOR), 0.25), ec=BC_COLOR,
                               hatch="//", lw=1.5, zorder=2,
                               label=None if labelled else "the wall, for\nthe bird's centre"))
        labelled = True
    legend_outside(ax)


def plot_frame(episode: Episode, t: int | None = None, ax: Axes | None = None) -> Axes:
    """The frame of :func:`episode_frame`: the static picture of the episode player.

    Introduced in notebook 06. ``t=None`` picks :func:`default_step`, the frame the player opens on.
    When the plan runs into the crash, the picture shows it without words: each double pipe's wall
    for the bird's centre hatched, and the bird's body drawn at the plan's last dot.
    """
    ax = new_axes(ax, (10.0, 4.6))
    t = default_step(episode) if t is None else int(t)
    ax.imshow(episode_frame(episode, t), extent=(0, ph.SCREEN_WIDTH, ph.SCREEN_HEIGHT, 0))
    ax.set_ylabel(Y_LABEL)
    if len(episode.chunks) and episode.crash_cause and t >= episode.length - episode.chunks.shape[1]:
        headline = f"Its plan runs {CAUSE_WORDS[episode.crash_cause]}"
        _show_the_collision(ax, episode, t)
    elif episode.commitment is not None and t < episode.length and episode.commitment[t] >= 0:
        headline = f"The expert has picked the {('upper', 'lower')[episode.commitment[t]]} gap"
    else:
        headline = f"Step {t}"
    ax.set_title(headline)
    ax.set_xlabel(wrap(frame_caption(episode, t), 66), loc="left")
    return ax
