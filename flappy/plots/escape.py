"""Notebook 07's pictures of the way out: the branches a policy flies, DAgger's rounds, all methods side by side.

Introduced in notebook 07.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.dagger import DaggerResult
from flappy.env import MAX_STEPS
from flappy.evaluate import EvalResult
from flappy.plots.base import (
    BC_COLOR,
    CAUSE_WORDS,
    LOWER_COLOR,
    OKABE_ITO,
    UPPER_COLOR,
    double_pipe_stage,
    legend_below,
    legend_outside,
    new_axes,
    wrap,
)
from flappy.plots.passages import FIGSIZE, double_gap_passages, name_the_stage
from flappy.rollout import Episode

RUN_COLORS = tuple(OKABE_ITO[c] for c in ("bluish green", "reddish purple", "sky blue", "black", "yellow"))


def passage_outcome(passage: dict) -> str:
    """How a passage of :func:`flappy.plots.passages.double_gap_passages` went: ``"upper"``, ``"lower"`` or ``"wall"``.

    ``"wall"`` is a crash between the two gaps; otherwise the gap on the side of
    the wall the bird was on when it reached the pipe (or when it crashed, if earlier).
    """
    if passage["cause"] == "between_gaps":
        return "wall"
    entry = min(int(np.searchsorted(passage["x"], 0.0)), len(passage["x"]) - 1)
    return "upper" if passage["y"][entry] < 0 else "lower"


def plot_policy_branches(episodes: list[Episode], ax: Axes | None = None, title: str | None = None) -> Axes:
    """A policy's flights through double-gap pipes, coloured by the gap the bird really went through.

    Introduced in notebook 07; :func:`flappy.plots.trap.plot_expert_branches` for any
    policy. Every double pipe of every episode is drawn at the same place; a
    flight that crashed into the wall between the gaps is red and ends in an x,
    other crashes at the pipe end in a black x.

    Args:
        episodes: recorded episodes, e.g. ``evaluate(policy, "hard", record=True).episodes``.
        title: the figure's title; by default one computed from the outcomes.
    """
    ax = new_axes(ax, FIGSIZE)
    double_pipe_stage(ax)
    name_the_stage(ax)
    passages = double_gap_passages(episodes)
    outcomes = [passage_outcome(p) for p in passages]
    counts = {o: outcomes.count(o) for o in ("upper", "lower", "wall")}
    for outcome, color, words in (("upper", UPPER_COLOR, "through the upper gap"),
                                  ("lower", LOWER_COLOR, "through the lower gap"),
                                  ("wall", BC_COLOR, "into the wall between the gaps")):
        mine = [p for p, o in zip(passages, outcomes) if o == outcome]
        if mine:
            x = np.concatenate([np.r_[p["x"], np.nan] for p in mine])
            y = np.concatenate([np.r_[p["y"], np.nan] for p in mine])
            ax.plot(x, y, color=color, lw=2, alpha=0.6, zorder=3 if outcome == "wall" else 2,
                    label=f"{words} ({len(mine)})")
    wall_ends = np.array([(p["x"][-1], p["y"][-1]) for p, o in zip(passages, outcomes) if o == "wall"])
    if len(wall_ends):
        ax.plot(*wall_ends.T, "x", color=BC_COLOR, ms=9, mew=2.5, zorder=4)
    for cause in ph.CRASH_CAUSES:
        if cause != "between_gaps":
            ends = np.array([(p["x"][-1], p["y"][-1]) for p in passages if p["cause"] == cause])
            if len(ends):
                ax.plot(*ends.T, "x", color="black", ms=9, mew=2.5, zorder=4,
                        label=f"crashed {CAUSE_WORDS[cause]} ({len(ends)})")
    n, wall = len(passages), counts["wall"]
    if title is None:
        if n == 0:
            title = "No episode reached a double pipe"
        elif wall == 0 and counts["upper"] and counts["lower"]:
            title = "Every passage commits to one gap, and both gaps are used"
        elif wall == 0:
            title = f"Every passage takes the {'upper' if counts['upper'] else 'lower'} gap"
        elif wall <= 0.2 * n:
            title = f"Each rollout commits to one gap per pipe; {wall} of {n} passages hit the wall"
        else:
            title = f"{wall} of {n} passages end in the wall between the gaps"
    ax.set_title(wrap(title, 55))
    if passages:
        legend_outside(ax)
    return ax


def _escaped(means: list[float], bc_mean: float) -> bool:
    """Did the last round get at least halfway from BC's mean length to the cap?"""
    return means[-1] >= bc_mean + 0.5 * (MAX_STEPS - bc_mean)


def plot_dagger_rounds(runs: dict[str, DaggerResult], bc_mean: float | None = None, ax: Axes | None = None) -> Axes:
    """The mean ± std episode length after every DAgger round, one curve per run; round 0 is BC.

    Introduced in notebook 07. A run has escaped the trap when its last round
    gets at least halfway from BC's mean to the 1000-step cap.

    Args:
        runs: name -> :class:`~flappy.dagger.DaggerResult` (``results[k]`` after ``k`` rounds).
        bc_mean: BC's mean length, drawn as a horizontal line; by default the
            first run's round 0.
    """
    if not runs:
        raise ValueError("runs is empty: pass at least one name -> DaggerResult")
    ax = new_axes(ax, (10.0, 4.6))
    bc_mean = next(iter(runs.values())).means[0] if bc_mean is None else float(bc_mean)
    ax.axhline(MAX_STEPS, color="0.4", ls=":", lw=2.5, label=f"the cap: {MAX_STEPS} steps")
    ax.axhline(bc_mean, color=BC_COLOR, ls="--", lw=2.5, label=f"BC: {bc_mean:.0f} steps")
    shift = 0.06 * (np.arange(len(runs)) - (len(runs) - 1) / 2)  # error bars side by side, not on top
    rounds = 0
    for (name, run), color, dx in zip(runs.items(), RUN_COLORS * len(runs), shift):
        k = np.arange(len(run.results))
        std, means = np.array([r.std for r in run.results]), np.array(run.means)
        spread = np.stack([np.minimum(std, means), np.minimum(std, MAX_STEPS - means)])  # lengths lie in [0, cap]
        ax.errorbar(k + dx, means, spread, fmt="o-", color=color, lw=3, ms=8, capsize=5, elinewidth=2,
                    label=f"{name}: {run.means[0]:.0f} → {run.means[-1]:.0f}")
        rounds = max(rounds, len(k) - 1)
    ax.set_xticks(range(rounds + 1), ["0\n(BC)", *map(str, range(1, rounds + 1))])
    ax.set_xlim(-0.3, rounds + 0.3)
    ax.set_ylim(0, 1.1 * MAX_STEPS)
    ax.set_xlabel("DAgger round")
    ax.set_ylabel("episode length\n(mean ± std, steps)")  # the bars stop at 0 and at the cap
    escaped = [_escaped(run.means, bc_mean) for run in runs.values()]
    relabelers = {run.relabeler for run, e in zip(runs.values(), escaped) if e}
    if all(escaped):
        title = "Every DAgger run escapes the trap"
    elif not any(escaped):
        title = "No DAgger run escapes the trap"
    elif relabelers == {"deterministic"}:
        title = "DAgger escapes only with a consistent relabeller"
    else:
        title = "DAgger escapes only in " + ", ".join(n for n, e in zip(runs, escaped) if e)
    ax.set_title(wrap(title, 60))
    # beside the picture: where a run's curve passes depends on the CPU's float rounding (see flappy.figures)
    legend_below(ax, ncol=1, drop=0.95)
    return ax


def results_table(results: dict[str, dict[str, EvalResult]]) -> str:
    """A plain-text table of every method's evaluation: mean ± std length, success rate, crashes into the wall.

    Introduced in notebook 07, to print the series' results side by side.

    Args:
        results: method -> difficulty -> :class:`~flappy.evaluate.EvalResult`.
    """
    header = ("method", "difficulty", "length", "success", "crashes in the wall")
    rows = [
        (method, difficulty, f"{r.mean:.0f} ± {r.std:.0f}", f"{r.success_rate:.0%}",
         f"{r.crash_causes.get('between_gaps', 0)} of {r.crashes}")
        for method, by_difficulty in results.items() for difficulty, r in by_difficulty.items()
    ]
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths)))
             for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
