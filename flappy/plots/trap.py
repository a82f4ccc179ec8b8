"""The trap's figures: the expert's two branches, BC's averaged plan, how episodes end.

Introduced in notebooks 02 and 05. Around a double-gap pipe, heights are
measured from the centre of its wall, so the upper opening is at -75 px and
the lower one at +75 px for every pipe.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.data import Demos, commit_mask
from flappy.evaluate import EvalResult, Policy, predict
from flappy.plots.base import (
    AFTER,
    BC_COLOR,
    BEFORE,
    CAUSE_WORDS,
    HALF,
    LOWER_COLOR,
    UPPER_COLOR,
    WALL_COLOR,
    double_pipe_stage,
    gap_place,
    is_double,
    legend_below,
    new_axes,
    pipe_left,
    shares,
    wall_y_axis,
)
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
        (the episode's crash cause if it crashed at this pipe, else None).
    """
    passages = []
    for episode in episodes:
        x = episode.world_x()  # (T + 1,)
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
                             "cause": episode.crash_cause if crashed else None})
    return passages


def plot_expert_branches(episodes: list[Episode], ax: Axes | None = None, legend: bool = True) -> Axes:
    """The expert's flights through double-gap pipes, coloured by the gap it chose.

    Introduced in notebook 02. Every double pipe of every episode is drawn at the
    same place, so the two branches that leave the same approach are side by side.

    Args:
        episodes: hard-mode expert episodes (with ``commitment``), e.g. ``demos.episodes``.
    """
    ax = new_axes(ax, (7.0, 5.0))
    double_pipe_stage(ax)
    passages = [p for p in double_gap_passages(episodes) if p["choice"] >= 0]
    for choice, color, name in ((0, UPPER_COLOR, "upper"), (1, LOWER_COLOR, "lower")):
        mine = [p for p in passages if p["choice"] == choice]
        for i, p in enumerate(mine):
            ax.plot(p["x"], p["y"], color=color, lw=1, alpha=0.6,
                    label=f"expert chose the {name} gap ({len(mine)})" if i == 0 else None)
    ax.set_title("The expert splits between two gaps, from the same approach")
    if legend:
        legend_below(ax)
    return ax


def mean_branch(passages: list[dict], step: float = float(ph.PIPE_SPEED)) -> tuple[np.ndarray, np.ndarray]:
    """The average of the passages' heights on a common grid: ``x (n,)`` and ``y (n,)`` px."""
    grid = np.arange(BEFORE, AFTER + step / 2, step)
    return grid, np.mean([np.interp(grid, p["x"], p["y"]) for p in passages], axis=0)


def plot_bc_hits_the_wall(
    expert_episodes: list[Episode], bc_episodes: list[Episode], ax: Axes | None = None
) -> Axes:
    """The hero figure: the expert's two branches, their average, and BC flying into the wall.

    Introduced in notebook 05. BC's curves are its evaluation episodes at the pipe
    where each one crashed; the dashed black curve is the mean of the expert's
    passages, which is what MSE learns to predict.

    Args:
        expert_episodes: hard-mode expert episodes (the demos BC learned from).
        bc_episodes: hard-mode episodes from ``evaluate(policy, "hard", record=True)``.
    """
    ax = plot_expert_branches(expert_episodes, ax, legend=False)
    grid, mean = mean_branch([p for p in double_gap_passages(expert_episodes) if p["choice"] >= 0])
    ax.plot(grid, mean, "--", color="black", lw=2.5, zorder=4,
            label="mean of the expert's branches: what MSE learns")
    crashes = double_gap_passages(bc_episodes, crashes_only=True)
    for i, p in enumerate(crashes):
        ax.plot(p["x"], p["y"], color=BC_COLOR, lw=1.4, alpha=0.7, zorder=3,
                label=f"BC, {len(crashes)} of {len(bc_episodes)} episodes crash here" if i == 0 else None)
        ax.plot(p["x"][-1], p["y"][-1], "x", color=BC_COLOR, ms=7, mew=2, zorder=3)
    ax.set_title("BC aims at the wall: it flies the average of the expert's two branches")
    legend_below(ax)
    return ax


def _from_wall(states: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Targets ``(N, ...)`` in [0, 1] as px from the wall's centre of each state's (``(N, 4)``) pipe."""
    wall = (states[:, 1] + states[:, 2]) / 2  # (N,)
    return (targets - wall.reshape(-1, *[1] * (targets.ndim - 1))) * ph.SCREEN_HEIGHT


def _ends_words(share: dict[str, float]) -> str:
    words = f"{share['upper']:.0%} upper, {share['lower']:.0%} lower, {share['between']:.0%} between"
    return words + (f", {share['outside']:.0%} outside" if share["outside"] >= 0.005 else "")


def plot_commit_targets(demos: Demos, policy: Policy | None = None, ax: Axes | None = None) -> Axes:
    """Where the chunks lead from the commit states: the expert's two modes, BC's one answer.

    Introduced in notebook 02 (the expert) and notebook 05 (with BC). A horizontal
    histogram, so its vertical axis is the picture's: where the chunk after each
    state of :func:`flappy.data.commit_mask` ends (its last target), from the
    wall's centre; the title gives the shares in each opening and in the wall
    (:func:`flappy.plots.base.gap_place`).

    Args:
        demos: hard-mode demos. policy: a trained policy to query at the same states.
    """
    ax = new_axes(ax, (7.0, 5.0))
    mask = commit_mask(demos.states)
    states = demos.states[mask]  # (M, 4)
    bins = np.arange(-150, 151, 6)
    ax.axhspan(-HALF - ph.GAP_HALF, -HALF + ph.GAP_HALF, color=UPPER_COLOR, alpha=0.08)
    ax.axhspan(HALF - ph.GAP_HALF, HALF + ph.GAP_HALF, color=LOWER_COLOR, alpha=0.08)
    ax.axhspan(-HALF + ph.GAP_HALF, HALF - ph.GAP_HALF, color=WALL_COLOR, alpha=0.12, label="the wall")
    expert = _from_wall(states, demos.actions[mask, -1])  # (M,) px
    ax.hist(expert, bins=bins, orientation="horizontal", color="grey", label=f"expert, {mask.sum()} commit states")
    expert_shares = shares(gap_place(expert, -HALF, HALF))
    at_gaps = "end at the gaps" if expert_shares["upper"] + expert_shares["lower"] >= 0.95 else "end"
    title = f"The expert's chunks {at_gaps}: {_ends_words(expert_shares)}"
    if policy is not None:
        bc = _from_wall(states, predict(policy, states)[:, -1])  # (M,) px
        ax.hist(bc, bins=bins, orientation="horizontal", color=BC_COLOR, alpha=0.8, label="BC at the same states")
        bc_shares = shares(gap_place(bc, -HALF, HALF))
        title += ("\nBC's end in the wall: " if bc_shares["between"] >= 0.5 else "\nBC's: ") + (
            f"{bc_shares['between']:.0%}" if bc_shares["between"] >= 0.5 else _ends_words(bc_shares))
    ax.set_title(title, fontsize=10)
    wall_y_axis(ax, 150)
    ax.set_ylabel("where the chunk ends (px from the wall's centre)")
    ax.set_xlabel("number of commit states")
    ax.legend(loc="center right", fontsize=9)
    return ax


def plot_chunk_vs_expert(demos: Demos, policy: Policy, index: int = 0, ax: Axes | None = None) -> Axes:
    """BC's 20-step chunk at one commit state against the expert's chunks at nearly that state.

    Introduced in notebook 05. The reference is the ``index``-th state of
    :func:`flappy.data.commit_mask`; the expert's chunks are those from every
    commit state at the same distance to the pipe (one per double pipe), relative
    to their own wall, with the closest one of each branch in bold.

    Args:
        demos: hard-mode demos. policy: the trained policy.
        index: which commit state to query.
    """
    ax = new_axes(ax, (7.0, 4.5))
    idx = np.flatnonzero(commit_mask(demos.states))
    ref = demos.states[idx[index]]  # (4,)
    near = idx[np.abs(demos.states[idx, 0] - ref[0]) < 0.5 * ph.PIPE_SPEED / ph.SCREEN_WIDTH]
    chunks = _from_wall(demos.states[near], demos.actions[near])  # (M, 20) px from each one's wall
    bird = _from_wall(demos.states[near], demos.states[near, 3])  # (M,) where each bird was
    j = np.arange(chunks.shape[1])
    for upper, color, name in ((True, UPPER_COLOR, "upper"), (False, LOWER_COLOR, "lower")):
        branch = np.flatnonzero((chunks[:, -1] < 0) == upper)
        if len(branch):
            ax.plot(j, chunks[branch].T, color=color, lw=0.8, alpha=0.3)
            best = branch[np.argmin(np.abs(bird[branch] - _from_wall(ref[None], ref[3:])[0]))]
            ax.plot(j, chunks[best], "o-", color=color, lw=2, ms=4, label=f"expert, to the {name} gap")
    bc = _from_wall(ref[None], predict(policy, ref[None]))[0]  # (20,)
    ax.plot(j, bc, "o-", color=BC_COLOR, lw=2.5, ms=5, label="BC's prediction", zorder=5)
    ax.set_xlim(-0.5, len(j) - 0.5)
    ax.set_xticks(range(0, len(j), 5))
    wall_y_axis(ax, 120)
    ax.set_xlabel(f"steps ahead in the chunk (dist_to_pipe = {ref[0]:.3f})")
    ax.set_title("Same state, two expert chunks: BC predicts their average")
    ax.legend(loc="upper left", fontsize=9)
    return ax


def plot_crash_causes(results: dict[str, EvalResult], ax: Axes | None = None) -> Axes:
    """How each run's episodes ended: a stacked bar per run, from ``EvalResult.crash_causes``.

    Introduced in notebook 05. Outcomes that no run had are left out.

    Args:
        results: name -> :class:`~flappy.evaluate.EvalResult`, drawn top to bottom.
    """
    ax = new_axes(ax, (7.0, 0.8 + 0.7 * len(results)))
    names = list(results)[::-1]  # barh draws the first row at the bottom
    rows = [f"{n}\n{results[n].mean:.0f} ± {results[n].std:.0f} steps" for n in names]
    table = {"reached 1000": np.array([len(results[n].lengths) - results[n].crashes for n in names])}
    table.update({c: np.array([results[n].crash_causes.get(c, 0) for n in names]) for c in ph.CRASH_CAUSES})
    colors = dict(zip(table, ("tab:green", "tab:gray", "tab:brown", "tab:olive", BC_COLOR)))
    left = np.zeros(len(names))
    for outcome, counts in table.items():
        if outcome == "reached 1000" or counts.any():
            bars = ax.barh(rows, counts, left=left, color=colors[outcome], label=outcome.replace("_", " "))
            ax.bar_label(bars, [str(c) if c else "" for c in counts], label_type="center", color="white")
            left += counts
    ax.set_xlabel("episodes")
    crashes = {c: int(table[c].sum()) for c in ph.CRASH_CAUSES}
    worst = max(crashes, key=crashes.get)
    if crashes[worst] == 0:
        ax.set_title("No episode crashed")
    else:
        every = crashes[worst] == sum(crashes.values())
        ax.set_title(f"{'Every crash is' if every else 'Most crashes are'} {CAUSE_WORDS[worst]}")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=5, fontsize=9, frameon=False)
    return ax
