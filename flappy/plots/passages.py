"""The double pipe's stage: every flight past a double pipe, cut out and drawn at the same place.

Introduced in notebook 02 (and used by :mod:`flappy.plots.trap` and
:mod:`flappy.plots.escape`). Heights are measured from the centre of the
pipe's wall, x from its left edge; the stage names the single and the double
pipe and marks where the expert flips its coin.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.expert import COMMIT_DISTANCE
from flappy.plots.base import AFTER, BEFORE, double_pipe_stage, is_double, pipe_left
from flappy.rollout import Episode


def double_gap_passages(episodes: list[Episode], crashes_only: bool = False) -> list[dict]:
    """Cut each episode's flight past every double-gap pipe, relative to that pipe.

    Introduced in notebook 02. For each double pipe an episode reached, the steps
    with the bird between ``BEFORE`` and ``AFTER`` px of the pipe's left edge.

    Args:
        episodes: recorded episodes (the expert's demos or a policy's evaluation).
        crashes_only: keep only the pipe each crashed episode ended at.

    Returns:
        one dict per passage: ``x (n,)`` px from the pipe's left edge, ``y (n,)``
        px from its wall's centre, ``choice`` (0 upper, 1 lower, -1 unknown:
        the expert's commitment at the pipe), ``crashed`` (bool) and ``cause``
        (the episode's crash cause if it crashed at this pipe, else None),
        ``target (n,)`` the target it was steering to at each step, px from the
        wall's centre (a policy's: :func:`played_targets`; the expert's: its own
        executed targets)
        and ``first`` (this is pipe 0, which no single pipe precedes).
    """
    passages = []
    for episode in episodes:
        x = episode.world_x()  # (T + 1,)
        played = played_targets(episode)
        if played is None and len(episode.actions):  # the expert: the target it executed at each step
            played = np.r_[episode.actions, episode.actions[-1:]] * ph.SCREEN_HEIGHT
        at_end = np.array([episode.length])
        hit = int(ph.overlapping_pipe_index(at_end)[0])  # the pipe it crashed into, or -1
        end = hit if hit >= 0 else int(ph.next_pipe_index(at_end)[0])  # else the pipe ahead when it ended
        for k in np.flatnonzero(is_double(episode.gaps)):
            rel = x - pipe_left(int(k))
            crashed = episode.crash_cause is not None and k == end
            steps = np.flatnonzero((rel >= BEFORE) & (rel <= AFTER))
            if len(steps) == 0 or not (crashed or rel[-1] >= AFTER and not crashes_only):
                continue
            choice = -1 if episode.commitment is None else int(
                episode.commitment[min(int(np.searchsorted(rel, 0.0)), episode.length - 1)])
            passages.append({"x": rel[steps], "y": episode.bird_y[steps] - episode.gaps[k].mean(),
                             "choice": choice, "crashed": crashed,
                             "cause": episode.crash_cause if crashed else None, "first": k == 0,
                             "target": None if played is None else played[steps] - episode.gaps[k].mean()})
    return passages


def played_targets(episode: Episode) -> np.ndarray | None:
    """The target a policy steered to at every step, from its recorded chunks: ``(T + 1,)`` px; None without chunks.

    Step ``t`` plays target ``t - s`` of the chunk predicted at step ``s``, the
    last query at or before ``t``; the last entry repeats the one before it.
    """
    if len(episode.chunks) == 0:
        return None
    t = np.arange(episode.length + 1)
    q = np.clip(np.searchsorted(episode.chunk_steps, t, side="right") - 1, 0, len(episode.chunk_steps) - 1)
    j = np.clip(t - episode.chunk_steps[q], 0, episode.chunks.shape[1] - 1)
    return episode.chunks[q, j] * ph.SCREEN_HEIGHT


FIGSIZE = (10.0, 4.6)
STAGE_EXTENT = 140.0  # px above and below the wall shown by the headline figure and its two siblings
# inches of a figure left of the stage (the heights' names), below it (the x ticks and label), right of it
# (the legend) and above it (a two-line title and the pipes' names): the same box in every stage figure
STAGE_MARGINS = (1.45, 0.95, 3.95, 1.0)


def flight_stage(ax: Axes, extent: float = STAGE_EXTENT) -> None:
    """The headline figure's stage, for it and every figure set beside it: one scale, one size, one place.

    :func:`flappy.plots.base.double_pipe_stage` filling its box (x and heights both px, read off
    the axes), the pipes named (:func:`name_the_stage`) and the pipe's front face marked. When
    ``ax`` is its figure's only Axes, it is pinned :data:`STAGE_MARGINS` inches from the
    figure's edges, whatever the title and legend hold, so that :func:`flappy.plots.trap.plot_bc_hits_the_wall`,
    :func:`flappy.plots.trap.plot_expert_branches` and :func:`flappy.plots.escape.plot_policy_branches`,
    drawn at :data:`FIGSIZE`, put the same pipe at the same pixels.
    """
    double_pipe_stage(ax, extent)
    ax.set_aspect("auto")
    name_the_stage(ax)
    ax.set_xticks([-200, -100, 0, 60], ["-200", "-100", "0: front\nface", "60"])
    figure = ax.get_figure(root=True)
    if figure.axes == [ax]:
        figure.set_layout_engine("none")
        width, height = figure.get_size_inches()
        left, bottom, right, top = STAGE_MARGINS
        ax.set_position([left / width, bottom / height, (width - left - right) / width,
                         (height - bottom - top) / height])


def joined(xs: list[np.ndarray], ys: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Many curves as one line, pen up (NaN) between them: one legend entry, a fast draw."""
    return (np.concatenate([np.r_[x, np.nan] for x in xs]) if xs else np.array([]),
            np.concatenate([np.r_[y, np.nan] for y in ys]) if ys else np.array([]))


def commit_x() -> float:
    """Where the expert flips its coin, px from the double pipe's left edge: ``dist_to_pipe < 0.18``.

    ``dist_to_pipe`` is measured from the bird (``x = 80``) to the pipe's centre,
    30 px right of its left edge: ``0.18 * 800 = 144`` px before the centre is
    ``-114`` px on the stage of :func:`flappy.plots.base.double_pipe_stage`.
    """
    return float(ph.PIPE_HALF_WIDTH - COMMIT_DISTANCE * ph.SCREEN_WIDTH)


def name_the_stage(ax: Axes) -> None:
    """Name the single and the double pipe (above the picture), mark the commit distance, name the heights."""
    names = ax.secondary_xaxis("top")
    names.set_xticks([-ph.PIPE_SPACING + ph.PIPE_HALF_WIDTH, ph.PIPE_HALF_WIDTH], ["single pipe", "double pipe"])
    names.tick_params(length=0)
    ax.axvline(commit_x(), color="black", ls=":", lw=2, zorder=1.5)
    top = ax.get_ylim()[1]
    ax.text(commit_x() + 4, top + 4, f"coin flip\n({COMMIT_DISTANCE * ph.SCREEN_WIDTH:.0f} px to\nthe centre)",
            va="top", ha="left", zorder=6)
    ax.set_ylabel("above / below the wall (px)")


def mean_branch(xs: list[np.ndarray], ys: list[np.ndarray], step: float = float(ph.PIPE_SPEED)
                ) -> tuple[np.ndarray, np.ndarray]:
    """The average of curves ``ys`` over ``xs`` on a common grid, where at least half of them reach: px.

    A curve counts only over its own span (a crash ends it), so the mean is not
    pulled by curves that already stopped.
    """
    grid = np.arange(BEFORE, AFTER + step / 2, step)
    on = np.array([np.where((grid >= x[0]) & (grid <= x[-1]), np.interp(grid, x, y), np.nan)
                   for x, y in zip(xs, ys)])  # (M, n)
    keep = np.sum(~np.isnan(on), axis=0) >= max(1, len(xs)) / 2
    return grid[keep], np.nanmean(on[:, keep], axis=0)
