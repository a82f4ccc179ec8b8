"""Notebook 03's picture of action chunking: predict 20, execute 10, re-plan, along a flight.

Introduced in notebook 03 (and drawn by :func:`flappy.widgets.chunking_widget`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.legend_handler import HandlerTuple

from flappy import physics as ph
from flappy.plots.base import (
    ALT_COLOR,
    BC_COLOR,
    CAUSE_WORDS,
    draw_chunks,
    draw_world,
    executed_steps,
    legend_outside,
    new_axes,
    screen_y_axis,
)
from flappy.rollout import Episode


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
    them, so the path lags behind. Successive plans alternate vermillion and
    purple, so that where two overlap each stays readable (the legend says so);
    when they overlap more than twice (``execute`` small against ``chunk``)
    only every :func:`plan_stride`-th plan is drawn, and the legend says so.

    Args:
        episode: recorded by ``evaluate(..., record=True)`` or ``simulate_chunking``.
        start, stop: the steps to show; by default :func:`busiest_window`.
    """
    if len(episode.chunks) == 0:
        raise ValueError("this episode has no predicted chunks: record one with evaluate(..., record=True)")
    ax = new_axes(ax, (11.0, 4.6))
    if start is None or stop is None:
        start, stop = busiest_window(episode)
    stop = min(int(stop), episode.length)
    start = min(max(0, int(start)), stop)
    x, execute, size = episode.world_x(), executed_steps(episode), episode.chunks.shape[1]
    draw_world(ax, episode.gaps, x[start], x[stop] + ph.PIPE_SPEED * size)
    (path,) = ax.plot(x[start : stop + 1], episode.bird_y[start : stop + 1], color="black", lw=3)
    every = plan_stride(size, execute)
    shown = np.flatnonzero((episode.chunk_steps >= start) & (episode.chunk_steps <= stop))[::every]
    made = episode.chunk_steps[shown]
    executed, discarded = draw_chunks(ax, made, episode.chunks[shown], execute, (BC_COLOR, ALT_COLOR))
    (replan,) = ax.plot(x[made], episode.bird_y[made], "v", color="black", ms=11, zorder=4)
    heights = np.r_[episode.bird_y[start : stop + 1], episode.chunks[shown].ravel() * ph.SCREEN_HEIGHT]
    pad = max(25.0, 0.15 * np.ptp(heights))
    screen_y_axis(ax, max(0.0, heights.min() - pad), min(float(ph.SCREEN_HEIGHT), heights.max() + pad))
    if episode.crash_cause is not None and stop == episode.length:
        ax.set_title(f"Predict {size}, execute {execute}: the bird crashes {CAUSE_WORDS[episode.crash_cause]}")
    else:
        ax.set_title(f"Predict {size}, execute {execute},\nthen re-plan from where the bird really is")
    plans = "every plan" if every == 1 else f"every {_ordinal(every)} plan"
    replans = "re-plan every step" if execute == 1 else f"re-plan every {execute} steps"
    labels = ["path flown (it lags\nbehind the targets)", f"targets executed:\nthe first {execute} of {size}",
              "targets predicted,\nthen discarded", f"{replans}\n({plans} shown)"]
    alternate = "\nsuccessive plans take\nturns in two colours" if len(made) > 1 else ""
    legend_outside(ax, handles=[path, tuple(executed), tuple(discarded), replan], labels=labels,
                   handler_map={tuple: HandlerTuple(None)}, title=f"dots: target heights{alternate}",
                   alignment="left", labelspacing=0.8)
    return ax
