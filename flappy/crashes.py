"""Where an episode ended: which pipe, what kind of pipe, and on which side of its openings.

Introduced in notebook 06 (the trap), where hard-mode BC's crashes are split into
its two failure modes: drift (the bird is off the expert's path before the
double pipe, and hits it above or below both openings) and the average (it
flies into the wall between the two openings). The crash *cause* of
:mod:`flappy.physics` says ``"pipe"`` or ``"between_gaps"``; this module adds
the pipe's index and the side, from the recorded :class:`~flappy.rollout.Episode`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from flappy import physics as ph
from flappy.chunking import EXECUTE_STEPS
from flappy.evaluate import predict
from flappy.expert import COMMIT_DISTANCE
from flappy.rollout import Episode

SIDES = ("above", "wall", "below", "ceiling", "floor")


@dataclass(frozen=True)
class Crash:
    """Where one episode crashed.

    Attributes:
        pipe: the index of the pipe hit (0 is the first), or the next pipe for a ceiling or floor crash.
        double: whether that pipe has two openings.
        side: ``"above"`` (over the upper opening), ``"wall"`` (between a double
            pipe's openings), ``"below"`` (under the lower opening), ``"ceiling"`` or ``"floor"``.
        step: the step of the crash (the episode's length).
    """

    pipe: int
    double: bool
    side: str
    step: int


def is_double(gaps: np.ndarray) -> np.ndarray:
    """``(P,)`` bool: which of ``(P, 2)`` gap centres (px) belong to a double pipe."""
    gaps = np.asarray(gaps)
    return gaps[:, 1] - gaps[:, 0] > ph.GAP_HEIGHT


def crash_of(episode: Episode) -> Crash | None:
    """Where ``episode`` crashed, or None if it reached the step cap."""
    if episode.crash_cause is None:
        return None
    t = np.array([episode.length])
    y = float(episode.bird_y[episode.length])
    if episode.crash_cause in ("ceiling", "floor"):
        k = int(ph.next_pipe_index(t)[0])
        side = episode.crash_cause
    else:
        k = int(ph.overlapping_pipe_index(t)[0])
        upper, lower = episode.gaps[k]
        side = "wall" if episode.crash_cause == "between_gaps" else ("above" if y < upper else "below")
    return Crash(pipe=k, double=bool(is_double(episode.gaps[k : k + 1])[0]), side=side, step=episode.length)


def crash_table(episodes: Iterable[Episode]) -> dict[str, int]:
    """Counts of where the episodes ended, keyed ``"pipe 0 above"``, ``"later double wall"``, ...

    Pipe 0 (the first double pipe in hard mode, met after the long hover) is kept
    apart from the later pipes; ``"cap"`` counts the episodes that reached 1000 steps.
    """
    counts: Counter[str] = Counter()
    for episode in episodes:
        crash = crash_of(episode)
        if crash is None:
            counts["cap"] += 1
            continue
        where = "pipe 0" if crash.pipe == 0 else ("later double" if crash.double else "later single")
        counts[f"{where} {crash.side}"] += 1
    return dict(sorted(counts.items()))


def commit_step(pipe: int = 0) -> int:
    """The first step at which pipe ``pipe``'s ``dist_to_pipe`` is below the expert's commit distance.

    It is the step at which the hard-mode expert flips its coin for that pipe
    (219 for pipe 0): the end of the hover at the midpoint before it.
    """
    # dist = (x_k(t) - BIRD_X) / SCREEN_WIDTH < COMMIT_DISTANCE, with x_k(t) = FIRST_PIPE_X + SPACING k - SPEED t
    reach = ph.FIRST_PIPE_X + ph.PIPE_SPACING * pipe - ph.BIRD_X - COMMIT_DISTANCE * ph.SCREEN_WIDTH
    return int(np.floor(reach / ph.PIPE_SPEED)) + 1


def offset_at_commit(episodes: Iterable[Episode], pipe: int = 0) -> np.ndarray:
    """``(n,)`` px: how far above the wall's centre each bird is when the coin for ``pipe`` flips.

    Positive is above (the screen's y grows downwards). Only episodes still
    flying at that step count. At a double pipe the expert is exactly on the
    wall's centre then (it hovers at the midpoint), so the offset of a policy's
    bird is its drift from the expert's path.
    """
    t = commit_step(pipe)
    offsets = [
        (e.gaps[pipe].mean() - e.bird_y[t]) for e in episodes if e.length >= t and len(e.gaps) > pipe
    ]
    return np.asarray(offsets, dtype=np.float64)


def pipe_margins(episode: Episode) -> tuple[np.ndarray, np.ndarray]:
    """How close the bird came to the edge of an opening at each pipe it flew through, and the jump there.

    Introduced in notebook 03. For each pipe whose 90 px collision zone the bird
    crossed, the margin is ``GAP_HALF`` minus the largest distance from the
    bird's centre to the nearest gap centre while in the zone (0 would touch
    the edge); the jump is the distance from the previous pipe's upper gap (the
    start height for pipe 0) to this one's.

    Returns:
        ``margins (P,)`` px and ``jumps (P,)`` px, for the pipes flown through.
    """
    t = np.arange(episode.length + 1)
    zone = ph.overlapping_pipe_index(t)
    margins, jumps = [], []
    for k in np.unique(zone[zone >= 0]):
        if episode.crash_cause is not None and k == zone[-1]:
            continue  # the pipe it crashed at was not flown through
        y = episode.bird_y[zone == k]
        off = np.min(np.abs(y[:, None] - episode.gaps[k][None, :]), axis=1)
        margins.append(ph.GAP_HALF - off.max())
        jumps.append(abs(episode.gaps[k, 0] - (episode.gaps[k - 1, 0] if k > 0 else ph.START_Y)))
    return np.asarray(margins, dtype=np.float64), np.asarray(jumps, dtype=np.float64)


def hover_response(policy, gaps: tuple[float, float], dists: tuple[float, ...] = (0.6, 0.3, 0.2),
                   offsets: tuple[float, ...] = (20.0, 5.0, 0.0, -5.0, -20.0)) -> np.ndarray:
    """Where a policy steers a bird that is off the wall's centre, before a double pipe: ``(D, O)`` px.

    Introduced in notebook 06. For a bird ``offsets[j]`` px above the wall's
    centre of a double pipe with gap centres ``gaps`` (px), ``dists[i]`` away
    (``dist_to_pipe``; the coin flips at 0.18), the 10th target of the
    policy's chunk (the last one executed), in px above the wall's centre. A
    row that follows the offsets back to 0 pulls the bird back to the
    midpoint; a row steeper than the offsets pushes it further away.
    """
    upper, lower = gaps
    centre = (upper + lower) / 2
    states = np.array([[d, upper / ph.SCREEN_HEIGHT, lower / ph.SCREEN_HEIGHT, (centre - o) / ph.SCREEN_HEIGHT]
                       for d in dists for o in offsets], dtype=np.float32)
    targets = predict(policy, states)[:, EXECUTE_STEPS - 1] * ph.SCREEN_HEIGHT  # (D * O,) px, the 10th target
    return (centre - targets).reshape(len(dists), len(offsets))


def hover_table(policies: dict, gaps: tuple[float, float], dists: tuple[float, ...] = (0.6, 0.3, 0.2),
                offsets: tuple[float, ...] = (20.0, 5.0, 0.0, -5.0, -20.0)) -> str:
    """:func:`hover_response` of each named policy as a small text table, one line per distance."""
    head = "bird above the wall's centre (px)".ljust(40) + " ".join(f"{o:+5.0f}" for o in offsets)
    lines = [head]
    for name, policy in policies.items():
        response = hover_response(policy, gaps, dists, offsets)
        lines += [f"{name}, dist {d:.1f}: it aims at".ljust(40) + " ".join(f"{v:+5.0f}" for v in row)
                  for d, row in zip(dists, response)]
    return "\n".join(lines)
