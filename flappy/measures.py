"""Notebook 06's claims about the trap as numbers: the pure measurements behind the ``trap_anatomy`` control.

Introduced in notebook 06, which states each of them for training seed 0; the
``trap_anatomy`` control of :mod:`flappy.controls` takes them over seeds 0-4.
Heights are px *above* the centre of a double pipe's wall (the screen's y
grows downwards, so they are the negated ``y`` of
:func:`flappy.plots.passages.double_gap_passages`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flappy import crashes
from flappy import physics as ph
from flappy.data import Demos
from flappy.evaluate import Policy, predict
from flappy.expert import UNDECIDED, commit_mask
from flappy.plots.passages import double_gap_passages, mean_branch
from flappy.rollout import Episode

if TYPE_CHECKING:
    from flappy.recipes import Run

WALL_HALF = ph.DOUBLE_GAP_SEPARATION / 2 - ph.GAP_HALF  # 37.5 px: the wall reaches this far from its centre


def lean_at_front_face(episodes: list[Episode]) -> float | None:
    """BC's mean executed target on its crash flights at a double pipe's front face: px above the wall's centre.

    The dashed line of :func:`flappy.plots.trap.plot_bc_hits_the_wall` ("BC: its
    mean target, crash flights"), :func:`~flappy.plots.passages.mean_branch` over
    the played targets of every double-pipe passage that ended in a crash, read
    where it ends at the front face: its last point at or before x = 0 (about
    -14 px, where the bird's body meets the face and most crash flights stop).

    Args:
        episodes: hard-mode episodes of ``evaluate(policy, "hard", record=True)``.

    Returns:
        px above the wall's centre, or None if no crash flight nears the front face.
    """
    aimed = [p for p in double_gap_passages(episodes) if p["crashed"] and p["target"] is not None]
    if not aimed:
        return None
    grid, mean = mean_branch([p["x"] for p in aimed], [p["target"] for p in aimed])  # (n,), (n,) px below
    before = grid <= 0.0
    return round(-float(mean[before][-1]), 1) if before.any() else None


def flip_step(episode: Episode) -> int:
    """The step at which the expert flipped its coin for pipe 0: its first commitment (219 on hard mode)."""
    if episode.commitment is None or not np.any(episode.commitment != UNDECIDED):
        raise ValueError("flip_step needs a hard-mode expert episode with its commitments (demos.episodes)")
    return int(np.argmax(episode.commitment != UNDECIDED))


def hover_offsets(episode: Episode) -> np.ndarray:
    """``(flip,)`` px: how far above pipe 0's wall centre the expert's bird is at each step before the flip."""
    return episode.gaps[0].mean() - episode.bird_y[: flip_step(episode)]


def settled_from(episode: Episode, tolerance: float = 1.0) -> int:
    """The first step from which the expert's bird stays within ``tolerance`` px of pipe 0's midpoint until the flip."""
    far = np.flatnonzero(np.abs(hover_offsets(episode)) > tolerance)
    return int(far[-1]) + 1 if len(far) else 0


def expert_hover(episodes: list[Episode], tolerance: float = 1.0) -> dict[str, float | int]:
    """The expert's hover before pipe 0 over its demo episodes.

    Returns:
        ``settled_from``: the latest :func:`settled_from` of the episodes (every
        bird is within ``tolerance`` px of the midpoint from that step to the flip);
        ``start_offset``: the largest |offset| at step 0, px; ``flip_first``,
        ``flip_last``: the earliest and latest :func:`flip_step`.
    """
    flips = [flip_step(e) for e in episodes]
    return {"settled_from": max(settled_from(e, tolerance) for e in episodes),
            "start_offset": round(max(abs(float(hover_offsets(e)[0])) for e in episodes), 1),
            "flip_first": min(flips), "flip_last": max(flips)}


def wall_share(policy: Policy, demos: Demos) -> float:
    """The share of the demos' commit states whose predicted chunk ends inside the wall, in %.

    A chunk's end (its last target) is in the wall when it is less than
    :data:`WALL_HALF` (37.5 px) from the wall's centre, ``|a_20 - (g_up + g_low) / 2| * 448 < 37.5``,
    at the states of :func:`flappy.expert.commit_mask` (notebook 06, "Over every commit state").
    """
    states = demos.states[commit_mask(demos.states)]  # (M, 4)
    if len(states) == 0:
        raise ValueError("wall_share needs hard-mode demos: these have no commit states")
    ends = predict(policy, states)[:, -1]  # (M,)
    from_wall = np.abs(ends - (states[:, 1] + states[:, 2]) / 2) * ph.SCREEN_HEIGHT  # (M,) px
    return round(100 * float(np.mean(from_wall < WALL_HALF)), 1)


HOVER_PROBES = ((0.6, 20.0), (0.6, -20.0), (0.2, 20.0), (0.2, -20.0))  # (dist_to_pipe, px above the midpoint)
TRAP_COLUMNS = {  # a short name for the table: the row of the trap_anatomy control
    "lean": "BC's mean target at the front face, crash flights (px above the wall's centre)",
    "settled": "expert: within 1 px of pipe 0's midpoint from step (latest demo)",
    "start": "expert: largest offset at step 0 (px)",
    "flip first": "expert: pipe 0's coin flip at step (earliest demo)",
    "flip last": "expert: pipe 0's coin flip at step (latest demo)",
    "loss easy": "final training loss, easy recipe",
    "loss hard": "final training loss, hard recipe",
    "wall% 10": "commit states whose chunk ends in the wall, 10 episodes (%)",
    "wall% 50": "commit states whose chunk ends in the wall, 50 episodes (%)",
    **{f"{short} {o:+.0f}@{d}": f"{who}: 10th target for a bird {o:+.0f} px off, dist {d} (px above the centre)"
       for short, who in (("BC", "BC"), ("1ans", "one answer")) for d, o in HOVER_PROBES},
}


def trap_anatomy(hard: Run, easy: Run, more: Run, one_answer: Policy) -> dict[str, float | int | None]:
    """Every measurement of :data:`TRAP_COLUMNS` for one training seed: ``{row: value}``.

    Args:
        hard, easy: the BC recipe's runs on both modes (``hard`` evaluated with ``record=True``).
        more: the recipe on 50 hard-mode demo episodes. one_answer: BC trained on the
            demos of an expert that always takes the upper gap.
    The hover probes (:func:`flappy.crashes.hover_response`) use pipe 0 of the first demo, as notebook 06 does.
    """
    gaps = tuple(float(g) for g in hard.demos.episodes[0].gaps[0])
    values = [lean_at_front_face(hard.result.episodes), *expert_hover(hard.demos.episodes).values(),
              round(easy.history.final_loss, 6), round(hard.history.final_loss, 6),
              wall_share(hard.policy, hard.demos), wall_share(more.policy, more.demos)]
    for policy in (hard.policy, one_answer):
        values += [round(float(crashes.hover_response(policy, gaps, (d,), (o,))[0, 0]), 1) for d, o in HOVER_PROBES]
    return dict(zip(TRAP_COLUMNS.values(), values, strict=True))


def seeds_table(columns: dict[str, list], seeds: tuple[int, ...]) -> str:
    """Per-seed values as a text table: one line per seed, then their mean, min and max (None shows as -)."""
    if not columns:
        raise ValueError(f"no columns to show; the columns are {', '.join(TRAP_COLUMNS)}")
    width = [max(len(short), 7) for short in columns]

    def line(head: str, values: list) -> str:
        return f"{head:<5}" + "".join(f"  {'-' if v is None else f'{v:.4g}':>{w}}" for v, w in zip(values, width))

    lines = [f"{'seed':<5}" + "".join(f"  {short:>{w}}" for short, w in zip(columns, width))]
    lines += [line(str(seed), [runs[i] for runs in columns.values()]) for i, seed in enumerate(seeds)]
    for head, reduce in (("mean", np.mean), ("min", np.min), ("max", np.max)):
        known = [[v for v in runs if v is not None] for runs in columns.values()]
        lines.append(line(head, [float(reduce(k)) if k else None for k in known]))
    return "\n".join(lines)
