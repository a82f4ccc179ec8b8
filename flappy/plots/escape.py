"""Notebook 07's pictures of the way out: the branches a policy flies, DAgger's rounds, all methods side by side,
and the experiment a student runs.

Introduced in notebook 07.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.env import MAX_STEPS
from flappy.evaluate import EvalResult
from flappy.experiment import KNOBS, Experiment
from flappy.plots.base import (
    BC_COLOR,
    CAUSE_WORDS,
    LOWER_COLOR,
    OKABE_ITO,
    UPPER_COLOR,
    legend_outside,
    new_axes,
    wrap,
)
from flappy.plots.passages import FIGSIZE, double_gap_passages, flight_stage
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
    other crashes at the pipe end in a black x. On the headline figure's stage
    (:func:`flappy.plots.passages.flight_stage`), to be set beside it.

    Args:
        episodes: recorded episodes, e.g. ``evaluate(policy, "hard", record=True).episodes``.
        title: the figure's title; by default one computed from the outcomes.
    """
    ax = new_axes(ax, FIGSIZE)
    flight_stage(ax)
    passages = double_gap_passages(episodes)
    outcomes = [passage_outcome(p) for p in passages]
    counts = {o: outcomes.count(o) for o in ("upper", "lower", "wall")}
    for outcome, color, words in (("upper", UPPER_COLOR, "through the upper gap"),
                                  ("lower", LOWER_COLOR, "through the lower gap"),
                                  ("wall", BC_COLOR, "into the wall")):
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
    ax.set_title(wrap(title, 60))
    if passages:
        legend_outside(ax)
    return ax


def _escaped(last: float, bc_mean: float) -> bool:
    """Did a last round get at least halfway from BC's mean length to the cap?"""
    return last >= bc_mean + 0.5 * (MAX_STEPS - bc_mean)


def plot_dagger_rounds(rounds: dict[str, Sequence[Sequence[float]]], ax: Axes | None = None) -> Axes:
    """The mean episode length after every DAgger round over training seeds, with its spread; round 0 is BC.

    Introduced in notebook 07. Each curve is the mean over seeds of each seed's mean
    length (over the 50 evaluation episodes); its band is the population std
    (``ddof=0``) of those per-seed means. A run has escaped the trap when its last
    round gets at least halfway from BC's mean to the 1000-step cap.

    Args:
        rounds: name -> the per-seed mean length after each round, ``(seeds, rounds + 1)``:
            the ``round_means`` of :func:`flappy.controls.rows` ``("dagger")``, one list per seed.
    """
    if not rounds:
        raise ValueError("rounds is empty: pass at least one name -> per-seed round means (seeds, rounds + 1)")
    curves = {name: np.asarray(r, dtype=np.float64) for name, r in rounds.items()}
    for name, per_seed in curves.items():
        if per_seed.ndim != 2 or per_seed.shape[1] < 2:
            raise ValueError(f"rounds[{name!r}] must be (seeds, rounds + 1) per-seed mean lengths, round 0 BC, "
                             f"got shape {per_seed.shape}")
    ax = new_axes(ax, (10.0, 4.6))
    seeds = {len(per_seed) for per_seed in curves.values()}
    n = seeds.pop() if len(seeds) == 1 else None
    bc_mean = float(next(iter(curves.values()))[:, 0].mean())
    last = max(per_seed.shape[1] for per_seed in curves.values()) - 1
    for y, color, ls, words, side in ((MAX_STEPS, "0.4", ":", f"the cap: {MAX_STEPS} steps", 1),
                                      (bc_mean, BC_COLOR, "--", f"BC: {bc_mean:.0f} steps", -1)):
        ax.axhline(y, color=color, ls=ls, lw=2.5)
        ax.text(last + 0.15, y + side * 12, words, color=color, ha="right", va="bottom" if side > 0 else "top")
    escaped, every_seed = [], []
    for (name, per_seed), color in zip(curves.items(), RUN_COLORS * len(curves)):
        k = np.arange(per_seed.shape[1])
        mean, std = per_seed.mean(axis=0), per_seed.std(axis=0, ddof=0)
        ax.fill_between(k, np.maximum(mean - std, 0), np.minimum(mean + std, MAX_STEPS), color=color, alpha=0.25,
                        lw=0)
        ax.plot(k, mean, "o-", color=color, lw=3, ms=8, label=f"{name}: {mean[0]:.0f} → {mean[-1]:.0f}")
        if _escaped(mean[-1], bc_mean):
            escaped.append(name)
            every_seed.append(all(_escaped(last, first) for first, last in per_seed[:, [0, -1]]))
    ax.set_xticks(range(last + 1), ["0\n(BC)", *map(str, range(1, last + 1))])
    ax.set_xlim(-0.2, last + 0.2)
    ax.set_ylim(0, 1.1 * MAX_STEPS)
    ax.set_xlabel("DAgger round")
    over = f"{n} training seeds" if n else "training seeds"
    ax.set_ylabel(f"episode length (steps),\nmean over {over}")
    ax.fill_between([], [], color="0.6", alpha=0.4, label=f"band: ± std over {n or 'the'} seeds (population, ddof=0)")
    if not escaped:
        title = "No DAgger run escapes the trap"
    elif len(escaped) == len(curves):
        title = "Every DAgger run escapes the trap"
    else:
        title = "DAgger escapes the trap only with the " + " and the ".join(escaped)
    if escaped and all(every_seed) and n and n > 1:
        title += f", on all {n} seeds"
    ax.set_title(wrap(title, 60))
    # just above BC's line, where the curves have parted: the trapped runs below it, the escaped ones near the cap
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, (bc_mean + 25) / ax.get_ylim()[1]), frameon=False)
    return ax


def plot_experiment(experiment: Experiment, ax: Axes | None = None) -> Axes:
    """One knob against the mean episode length over training seeds: each seed's point, their mean ± std.

    Introduced in notebook 07, for the experiment a student runs (:func:`flappy.experiment.run`).
    The values sit evenly spaced in the order given; the std is the population std
    (``ddof=0``) of the per-seed means. The title is :meth:`~flappy.experiment.Experiment.takeaway`.
    """
    ax = new_axes(ax, (10.0, 4.6))
    per_seed, x = experiment.per_seed, np.arange(len(experiment.values))  # (V, S), (V,)
    seeds, n = experiment.seeds, len(experiment.results[experiment.values[0]][0].lengths)
    spelled = f"{seeds[0]}-{seeds[-1]}" if list(seeds) == list(range(seeds[0], seeds[-1] + 1)) else ", ".join(
        map(str, seeds))
    ax.axhline(MAX_STEPS, color="0.4", ls=":", lw=2.5, label=f"the cap:\n{MAX_STEPS} steps")
    jitter = 0.04 * (np.arange(len(seeds)) - (len(seeds) - 1) / 2)  # the seeds side by side, not on top
    for j in range(len(seeds)):
        ax.plot(x + jitter[j], per_seed[:, j], "o", color=OKABE_ITO["sky blue"], ms=9, alpha=0.8,
                mec="white", mew=1, label=f"one training seed:\nits mean over {n} episodes" if j == 0 else None)
    numeric = experiment.knob != "relabeler"  # an order to join the means along
    ax.errorbar(x, experiment.mean, experiment.std, fmt="D-" if numeric else "D", color="black", lw=3, ms=10,
                capsize=8, elinewidth=2.5, capthick=2.5, zorder=5,
                label=f"mean over seeds {spelled}\n± std (population, ddof=0)")
    ax.set_xticks(x, [str(v) for v in experiment.values])
    ax.set_xlim(-0.5, len(x) - 0.5)
    ax.set_ylim(0, 1.1 * MAX_STEPS)
    ax.set_xlabel(KNOBS[experiment.knob].axis)
    ax.set_ylabel(f"mean episode length\n(steps, {experiment.difficulty} mode)")
    ax.set_title(wrap(experiment.takeaway(), 60))
    legend_outside(ax, labelspacing=0.9)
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
