"""Notebook 01's pictures of the task: the screen at one step, and easy against hard pipes."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.data import collect_demos
from flappy.plots.base import (
    chunk_at,
    draw_bird,
    draw_chunks,
    draw_world,
    executed_steps,
    is_double,
    new_axes,
    pipe_left,
)
from flappy.rollout import Episode


def plot_scene(episode: Episode, t: int = 0, ax: Axes | None = None) -> Axes:
    """The screen at step ``t`` in world coordinates: pipes, the path so far, the bird and its chunk.

    Introduced in notebook 01; the building block of the trajectory figures.

    Args:
        episode: a recorded :class:`~flappy.rollout.Episode`. t: ``0 <= t <= episode.length``.
    """
    ax = new_axes(ax, (10.0, 4.6))
    t = int(np.clip(t, 0, episode.length))
    x = episode.world_x()  # (T + 1,)
    draw_world(ax, episode.gaps, x[t] - ph.BIRD_X, x[t] - ph.BIRD_X + ph.SCREEN_WIDTH)
    ax.plot(x[: t + 1], episode.bird_y[: t + 1], color="black", lw=2.5, label="path flown")
    if chunk_at(episode, t) is not None:
        draw_chunks(ax, *chunk_at(episode, t), executed_steps(episode))
    draw_bird(ax, x[t], episode.bird_y[t])
    ax.set_aspect("equal")
    ax.set_title(f"Step {t} of {episode.length}")
    return ax


def plot_pipes(difficulty: str, seed: int = 0, num_pipes: int = 10, ax: Axes | None = None) -> Axes:
    """The first pipes of the real environment reset with ``seed`` (the bird starts 800 px before them).

    The pipes of the expert's episode at that seed, which flies past all of them.

    Introduced in notebook 01, to compare ``"easy"`` with ``"hard"``. In hard mode
    a dotted line runs from each single opening to the wall of the double pipe
    after it: the bird arrives lined up with the wall.
    """
    ax = new_axes(ax, (11.0, 3.2))
    gaps = collect_demos(difficulty, episodes=1, seed=seed).episodes[0].gaps[:num_pipes]  # (num_pipes, 2) px
    # the environment spawns pipes as the bird flies: the expert's seeded episode has them all
    draw_world(ax, gaps, pipe_left(0) - 40, pipe_left(num_pipes - 1) + ph.PIPE_WIDTH + 40)
    for k in range(len(gaps) - 1):
        if is_double(gaps[k + 1]) and not is_double(gaps[k]):
            wall = gaps[k + 1].mean()
            ax.plot([pipe_left(k) + ph.PIPE_WIDTH, pipe_left(k + 1)], [wall, wall], ":", color="k", lw=2.5)
    ax.set_aspect("equal")
    ax.set_title("Easy: every pipe has one opening" if difficulty == "easy" else
                 "Hard: doubles and singles alternate (dotted: in line with the wall)")
    return ax
