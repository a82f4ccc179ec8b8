"""The trap's figures: the expert's two branches, BC flying between them, how episodes end.

Introduced in notebooks 02 and 05. Around a double-gap pipe, heights are
measured from the centre of its wall, so the upper opening is at -75 px and
the lower one at +75 px for every pipe.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb

from flappy import physics as ph
from flappy.data import Demos
from flappy.env import MAX_STEPS
from flappy.evaluate import EvalResult, Policy, predict
from flappy.expert import commit_mask
from flappy.plots.base import (
    ALT_COLOR,
    BC_COLOR,
    CAUSE_WORDS,
    HALF,
    LOWER_COLOR,
    OKABE_ITO,
    UPPER_COLOR,
    WALL_COLOR,
    gap_place,
    legend_below,
    legend_outside,
    new_axes,
    shares,
    wall_y_axis,
    wrap,
)
from flappy.plots.passages import (
    FIGSIZE,
    STAGE_EXTENT,
    double_gap_passages,
    flight_stage,
    joined,
    mean_branch,
)
from flappy.rollout import Episode


def draw_expert_branches(ax: Axes, episodes: list[Episode], label: str, alpha: float = 0.7) -> list[dict]:
    """The expert's double-pipe passages on ``ax``, one colour per gap chosen; returns the passages drawn.

    ``label`` is formatted with the gap's name and the count: ``"expert: {} gap ({})"``.
    """
    passages = [p for p in double_gap_passages(episodes) if p["choice"] >= 0]
    for choice, color, name in ((0, UPPER_COLOR, "upper"), (1, LOWER_COLOR, "lower")):
        mine = [p for p in passages if p["choice"] == choice]
        if mine:
            ax.plot(*joined([p["x"] for p in mine], [p["y"] for p in mine]), color=color, lw=2, alpha=alpha,
                    label=label.format(name, len(mine)))
    return passages


def plot_expert_branches(episodes: list[Episode], ax: Axes | None = None, legend: bool = True,
                         extent: float = STAGE_EXTENT) -> Axes:
    """The expert's flights through double-gap pipes, coloured by the gap it chose.

    Introduced in notebook 02. Every double pipe of every episode is drawn at the
    same place, so the two branches that leave the same approach are side by side; on the
    headline figure's stage (:func:`flappy.plots.passages.flight_stage`), to be set beside it.

    Args:
        episodes: hard-mode expert episodes (with ``commitment``), e.g. ``demos.episodes``.
        extent: show heights from ``-extent`` to ``extent`` px around the wall.
    """
    ax = new_axes(ax, FIGSIZE)
    flight_stage(ax, extent)
    draw_expert_branches(ax, episodes, "expert chose the {} gap ({})")
    ax.set_title(wrap("The expert splits between two gaps, from the same approach", 70))
    if legend:
        legend_outside(ax)
    return ax


def _hero_title(crashed: list[dict], passages: list[dict]) -> str:
    """The takeaway from where BC's double-pipe passages end: the wall, or which side, and how often."""
    if not passages:
        return "BC meets no double pipe"
    if not crashed:
        return f"BC clears all {len(passages)} of its double-pipe passages"
    ends = np.array([p["y"][-1] for p in crashed])
    places = shares(gap_place(ends, -HALF, HALF))
    if places["between"] >= 0.5:
        return (f"BC aims at the wall: {len(crashed)} of its {len(passages)} double-pipe passages end in it"
                if places["between"] == 1.0 else
                f"BC aims at the wall: {places['between']:.0%} of its {len(crashed)} crashes at a double pipe")
    below, above = np.mean(ends > HALF), np.mean(ends < -HALF)
    side = "below the lower gap" if below >= above else "above the upper gap"
    return f"BC misses both gaps: {max(below, above):.0%} of its double-pipe crashes are {side}"


def plot_bc_hits_the_wall(
    expert_episodes: list[Episode], bc_episodes: list[Episode], ax: Axes | None = None, who: str = "expert",
    extent: float = STAGE_EXTENT,
) -> Axes:
    """The hero figure: the expert's two branches, and every BC passage of a double pipe, cleared or crashed.

    Introduced in notebook 06. Every double pipe is drawn at the same place.
    Blue and orange: the expert's demos, split by the gap it chose. Vermillion:
    BC's evaluation flights past every double pipe they reached; bold ending in
    an x where the episode crashed there; thin purple where it flew through. Two means, each
    labelled with whose it is: the *data's* (the expert's targets at each x,
    averaged over both branches: what MSE is asked to fit) and *BC's* (the
    targets BC steered to along its crash flights, :func:`played_targets`).
    The title says where the crashes end (:func:`flappy.plots.base.gap_place`).

    Args:
        expert_episodes: hard-mode expert episodes (the demos BC learned from).
        bc_episodes: hard-mode episodes from ``evaluate(policy, "hard", record=True)`` (with their chunks).
        who: whose demonstrations they are, for the legend (``"your class"`` for a class's flights).
        extent: show heights from ``-extent`` to ``extent`` px around the wall, on the stage
            (:func:`flappy.plots.passages.flight_stage`) that :func:`plot_expert_branches` and
            :func:`flappy.plots.escape.plot_policy_branches` share.
    """
    passages = double_gap_passages(bc_episodes)
    crashed = [p for p in passages if p["crashed"]]
    cleared = [p for p in passages if not p["crashed"]]
    ax = new_axes(ax, FIGSIZE)
    flight_stage(ax, extent)
    demos = draw_expert_branches(ax, expert_episodes, who + ": {} gap ({})", alpha=0.5)
    if cleared:
        ax.plot(*joined([p["x"] for p in cleared], [p["y"] for p in cleared]), color=ALT_COLOR, lw=2,
                alpha=0.3, zorder=3, label=f"BC: flew through ({len(cleared)})")
    if crashed:
        ax.plot(*joined([p["x"] for p in crashed], [p["y"] for p in crashed]), color=BC_COLOR, lw=2, alpha=0.7,
                zorder=3, label=f"BC: crashed ({len(crashed)})")
        ends = np.array([(p["x"][-1], p["y"][-1]) for p in crashed])
        ax.plot(*ends.T, "x", color=BC_COLOR, ms=9, mew=2.5, zorder=4)
    labelled = [p for p in demos if p["target"] is not None]
    if labelled:
        grid, mean = mean_branch([p["x"] for p in labelled], [p["target"] for p in labelled])
        ax.plot(grid, mean, ":", color="black", lw=3.5, zorder=5, label=f"data: {who}'s mean target".replace(
            "expert's", "the expert's"))
    aimed = [p for p in crashed if p["target"] is not None]
    if aimed:
        grid, mean = mean_branch([p["x"] for p in aimed], [p["target"] for p in aimed])
        ax.plot(grid, mean, "--", color="black", lw=3, zorder=5, label="BC: its mean target, crash flights")
    ax.set_title(wrap(_hero_title(crashed, passages), 70))
    legend_outside(ax)
    return ax


def _from_wall(states: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Targets ``(N, ...)`` in [0, 1] as px from the wall's centre of each state's (``(N, 4)``) pipe."""
    wall = (states[:, 1] + states[:, 2]) / 2  # (N,)
    return (targets - wall.reshape(-1, *[1] * (targets.ndim - 1))) * ph.SCREEN_HEIGHT


def _ends_words(share: dict[str, float]) -> str:
    words = f"{share['upper']:.0%} upper, {share['lower']:.0%} lower"
    words += f", {share['between']:.0%} in the wall" if share["between"] >= 0.005 else ""
    return words + (f", {share['outside']:.0%} outside" if share["outside"] >= 0.005 else "")


def coin_flips(demos: Demos) -> tuple[int, int]:
    """How many double pipes of the demos the expert took upper and lower: one fair coin flip per pipe.

    The commit states of one pipe are consecutive (8 steps of the 0.03 window), so
    each run of them is one flip; its branch is where its chunks end.
    """
    idx = np.flatnonzero(commit_mask(demos.states))
    if len(idx) == 0:
        return 0, 0
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    upper = sum(float(np.mean(_from_wall(demos.states[r], demos.actions[r, -1]))) < 0 for r in runs)
    return upper, len(runs) - upper


def plot_commit_targets(demos: Demos, policy: Policy | None = None, ax: Axes | None = None) -> Axes:
    """Where the chunks lead from the commit states: the expert's two modes, BC's one answer.

    Introduced in notebook 02 (the expert) and notebook 06 (with BC). A horizontal
    histogram, so its vertical axis is the picture's: where the chunk after each
    state of :func:`flappy.expert.commit_mask` ends (its last target), from the
    wall's centre, in 10 px bins for both; the title gives the shares in each
    opening and in the wall (:func:`flappy.plots.base.gap_place`) and, as the
    coin is fair but flipped once per pipe, how many pipes went each way (:func:`coin_flips`).

    Args:
        demos: hard-mode demos. policy: a trained policy to query at the same states.
    """
    ax = new_axes(ax, FIGSIZE)
    mask = commit_mask(demos.states)
    states = demos.states[mask]  # (M, 4)
    bins = np.arange(-150, 151, 10)
    ax.axhspan(-HALF - ph.GAP_HALF, -HALF + ph.GAP_HALF, color=UPPER_COLOR, alpha=0.12, label="the upper gap")
    ax.axhspan(HALF - ph.GAP_HALF, HALF + ph.GAP_HALF, color=LOWER_COLOR, alpha=0.15, label="the lower gap")
    ax.axhspan(-HALF + ph.GAP_HALF, HALF - ph.GAP_HALF, color=WALL_COLOR, alpha=0.15, label="the wall")
    expert = _from_wall(states, demos.actions[mask, -1])  # (M,) px
    ax.hist(expert, bins=bins, orientation="horizontal", color="0.2", zorder=3,
            label=f"expert, {mask.sum()} commit states")
    expert_shares = shares(gap_place(expert, -HALF, HALF))
    at_gaps = "end at the gaps" if expert_shares["upper"] + expert_shares["lower"] >= 0.95 else "end"
    title = f"The expert's chunks {at_gaps}: {_ends_words(expert_shares)}"
    upper, lower = coin_flips(demos)
    if upper + lower:
        title += f"\n(a fair coin, flipped once at each of {upper + lower} pipes: {upper} up, {lower} down)"
    if policy is not None:
        bc = _from_wall(states, predict(policy, states)[:, -1])  # (M,) px
        ax.hist(bc, bins=bins, orientation="horizontal", color=BC_COLOR, alpha=0.85, label="BC at the same states")
        bc_shares = shares(gap_place(bc, -HALF, HALF))
        title += ("\nBC's end in the wall: " if bc_shares["between"] >= 0.5 else "\nBC's: ") + (
            f"{bc_shares['between']:.0%}" if bc_shares["between"] >= 0.5 else _ends_words(bc_shares))
    ax.set_title(title)
    wall_y_axis(ax, 150)
    ax.set_ylabel("where the chunk ends (px)")
    ax.set_xlabel("commit states per 10 px")
    legend_outside(ax)
    return ax


def plot_chunk_vs_expert(demos: Demos, policy: Policy, index: int = 0, ax: Axes | None = None) -> Axes:
    """BC's 20-step chunk at one commit state against the expert's chunks at nearly that state.

    Introduced in notebook 06. The reference is the ``index``-th state of
    :func:`flappy.expert.commit_mask`; the expert's chunks are those from every
    commit state at the same distance to the pipe (one per double pipe), relative
    to their own wall, with the closest one of each branch in bold.

    Args:
        demos: hard-mode demos. policy: the trained policy.
        index: which commit state to query.
    """
    ax = new_axes(ax, FIGSIZE)
    idx = np.flatnonzero(commit_mask(demos.states))
    ref = demos.states[idx[index]]  # (4,)
    near = idx[np.abs(demos.states[idx, 0] - ref[0]) < 0.5 * ph.PIPE_SPEED / ph.SCREEN_WIDTH]
    chunks = _from_wall(demos.states[near], demos.actions[near])  # (M, 20) px from each one's wall
    bird = _from_wall(demos.states[near], demos.states[near, 3])  # (M,) where each bird was
    j = np.arange(chunks.shape[1])
    for upper, color, name in ((True, UPPER_COLOR, "upper"), (False, LOWER_COLOR, "lower")):
        branch = np.flatnonzero((chunks[:, -1] < 0) == upper)
        if len(branch):
            best = branch[np.argmin(np.abs(bird[branch] - _from_wall(ref[None], ref[3:])[0]))]
            ax.plot(j, chunks[best], "o-", color=color, lw=3, ms=7,
                    label=f"expert, {name} gap: the closest state")
            others = branch[branch != best]
            # over the bold chunk, darker, so that the others show where they run along it
            ax.plot(*joined([j] * len(others), list(chunks[others])), color=_darker(color), lw=2.0, alpha=0.6,
                    zorder=4, label=f"expert, {name} gap: {len(others)} other state{'s' * (len(others) != 1)}")
    bc = _from_wall(ref[None], predict(policy, ref[None]))[0]  # (20,)
    ax.plot(j, bc, "o-", color=BC_COLOR, lw=3.5, ms=8, label="BC's prediction", zorder=5)
    ax.set_xlim(-0.5, len(j) - 0.5)
    ax.set_xticks(range(0, len(j), 5))
    wall_y_axis(ax, 120)
    ax.set_xlabel(f"steps ahead in the chunk (pipe {ref[0] * ph.SCREEN_WIDTH:.0f} px ahead)")
    ax.set_ylabel("above / below the wall (px)")
    mid = float(np.mean([chunks[(chunks[:, -1] < 0) == u][:, -1].mean() for u in (True, False)
                         if np.any((chunks[:, -1] < 0) == u)]))
    where = {"upper": "at the upper gap", "lower": "at the lower gap", "between": "in the wall",
             "outside": "outside both gaps"}[str(gap_place(bc[-1], -HALF, HALF))]
    ax.set_title(wrap(f"Same state, two expert chunks: BC's ends {where} ({bc[-1]:+.0f} px;"
                      f" halfway between the branches is {mid:+.0f} px)", 62))
    legend_outside(ax)
    for line, text in zip(ax.get_legend().get_lines(), ax.get_legend().get_texts()):
        if "other" in text.get_text():  # thin in the legend as on the picture, yet visible
            line.set_linewidth(2.5)
            line.set_alpha(0.8)
    return ax


def _darker(color: str) -> tuple[float, float, float]:
    """``color`` halfway to black."""
    return tuple(0.5 * c for c in to_rgb(color))


OUTCOME_WORDS = {"ceiling": "ceiling", "floor": "floor", "pipe": "a pipe", "between_gaps": "in the wall"}


def plot_crash_causes(results: dict[str, EvalResult], ax: Axes | None = None) -> Axes:
    """How each run's episodes ended: a stacked bar per run, from ``EvalResult.crash_causes``.

    Introduced in notebook 06. Outcomes that no run had are left out; each count is written inside
    its bar, or not at all where the bar is too narrow to hold it clear of its edges.

    Args:
        results: name -> :class:`~flappy.evaluate.EvalResult`, drawn top to bottom.
    """
    ax = new_axes(ax, (10.0, min(4.6, 1.6 + 0.9 * len(results))))
    names = list(results)[::-1]  # barh draws the first row at the bottom
    rows = [f"{n}\n{results[n].mean:.0f} ± {results[n].std:.0f} steps" for n in names]
    reached = f"reached {MAX_STEPS}"
    table = {reached: np.array([len(results[n].lengths) - results[n].crashes for n in names])}
    table.update({c: np.array([results[n].crash_causes.get(c, 0) for n in names]) for c in ph.CRASH_CAUSES})
    colors = dict(zip(table, (OKABE_ITO["bluish green"], "0.4", "#8c564b", OKABE_ITO["reddish purple"], BC_COLOR)))
    left, drawn = np.zeros(len(names)), []
    for outcome, counts in table.items():
        if outcome == reached or counts.any():
            drawn.append((ax.barh(rows, counts, left=left, color=colors[outcome],
                                  label=OUTCOME_WORDS.get(outcome, outcome)), counts))
            left += counts
    # a count is written inside its bar, clear of its edges, where the bar has room for it: a digit at the
    # legend's size is about 10 px wide; the Axes' width before the layout is a lower bound of its final width
    fig = ax.get_figure()
    px_per_episode = ax.get_position().width * fig.get_figwidth() * fig.dpi / np.diff(ax.get_xlim())[0]
    for bars, counts in drawn:
        ax.bar_label(bars, [str(c) if c and 10 * len(str(c)) + 10 <= c * px_per_episode else "" for c in counts],
                     label_type="center", color="white")
    ax.set_xlabel("episodes")
    crashes = {c: int(table[c].sum()) for c in ph.CRASH_CAUSES}
    worst = max(crashes, key=crashes.get)
    if crashes[worst] == 0:
        ax.set_title("No episode crashed")
    else:
        every = crashes[worst] == sum(crashes.values())
        ax.set_title(f"{'Every crash is' if every else 'Most crashes are'} {CAUSE_WORDS[worst]}")
    legend_below(ax, ncol=5)
    return ax
