"""The expert's demonstrations as a supervised dataset of (state, chunk) pairs.

Introduced in notebook 02: run the expert, record ``(s_t, a_t)`` at every step,
then window each episode into pairs ``(s_t, [a_t, ..., a_{t+19}])``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flappy import arguments
from flappy.chunking import ACTION_CHUNK
from flappy.expert import Expert
from flappy.grading import grading_size
from flappy.rollout import Episode, rollout


def window_chunks(actions: np.ndarray, chunk: int = ACTION_CHUNK) -> np.ndarray:
    """Every run of ``chunk`` consecutive actions: row ``t`` is ``actions[t : t + chunk]``.

    Only full windows are kept, so an episode of ``T`` steps gives ``T - chunk + 1``
    rows (none if ``T < chunk``): the last steps have no 20 future actions to learn.

    Args:
        actions: ``(T,)`` the executed targets of one episode.

    Returns:
        ``(max(T - chunk + 1, 0), chunk)`` float32.
    """
    chunk = arguments.positive_int("chunk", chunk)
    actions = np.asarray(actions, dtype=np.float32)
    if actions.ndim != 1:
        raise ValueError(f"actions must be one episode's targets, shape (T,), got {actions.shape}")
    if len(actions) < chunk:
        return np.zeros((0, chunk), dtype=np.float32)
    return np.lib.stride_tricks.sliding_window_view(actions, chunk).copy()


@dataclass
class Demos:
    """Demonstrations ready for supervised learning.

    Attributes:
        states: ``(N, 4)`` float32, ``s_t``.
        actions: ``(N, 20)`` float32, the chunk ``a_t .. a_{t+19}`` that followed.
        episode_ids: ``(N,)`` int64, which episode each pair came from.
        steps: ``(N,)`` int64, ``t`` within that episode.
        episodes: the raw per-step :class:`~flappy.rollout.Episode` records.
        difficulty: the mode they were collected in.
    """

    states: np.ndarray
    actions: np.ndarray
    episode_ids: np.ndarray
    steps: np.ndarray
    episodes: list[Episode]
    difficulty: str

    def __len__(self) -> int:
        return len(self.states)

    def __repr__(self) -> str:
        return (
            f"Demos({self.difficulty!r}: {len(self.episodes)} episodes, states {self.states.shape}, "
            f"action chunks {self.actions.shape})"
        )


def demos_from_episodes(
    episodes: list[Episode], difficulty: str, chunk: int = ACTION_CHUNK, window: Callable | None = None
) -> Demos:
    """Window recorded episodes into a :class:`Demos` of (state, chunk) pairs.

    ``window(actions, chunk)`` makes each episode's chunks; :func:`window_chunks`
    by default (notebook 02 passes the student's own).
    """
    window = window_chunks if window is None else window
    states, actions, ids, steps = [], [], [], []
    for i, episode in enumerate(episodes):
        chunks = np.asarray(window(episode.actions, chunk), dtype=np.float32)  # (T - chunk + 1, chunk)
        states.append(episode.obs[: len(chunks)])
        actions.append(chunks)
        ids.append(np.full(len(chunks), i, dtype=np.int64))
        steps.append(np.arange(len(chunks), dtype=np.int64))
    return Demos(
        states=np.concatenate(states).astype(np.float32),
        actions=np.concatenate(actions).astype(np.float32),
        episode_ids=np.concatenate(ids),
        steps=np.concatenate(steps),
        episodes=episodes,
        difficulty=difficulty,
    )


class ExpertController:
    """Lets an expert drive :func:`~flappy.rollout.rollout`, logging its commitments."""

    def __init__(self, expert: Expert):
        self.expert = expert
        self.log: list[np.ndarray] = []

    def reset(self, num_envs: int) -> None:
        self.expert.reset(num_envs)
        self.log = []

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray:
        targets = self.expert.act_batch(obs)
        self.log.append(self.expert.commitment.astype(np.int8))
        return targets


def run_expert(expert: Expert, episodes: int, seed: int) -> list[Episode]:
    """Roll out ``expert`` for ``episodes`` episodes seeded ``seed + i``; record them all."""
    controller = ExpertController(expert)
    result = rollout(controller, expert.difficulty, episodes, seed, record=True)
    log = np.stack(controller.log)  # (steps, n)
    for i, episode in enumerate(result.episodes):
        episode.commitment = log[: episode.length, i].copy()
    return result.episodes


def collect_demos(
    difficulty: str, episodes: int = 5, seed: int = 0, expert: Expert | None = None, window: Callable | None = None
) -> Demos:
    """Run the expert and window its episodes into (state, 20-step chunk) pairs.

    Environment episode ``i`` is seeded ``seed + i``; the expert's coin flips are
    seeded with ``seed`` too (a given ``expert`` is reseeded from its own seed),
    so the same arguments give the same demos.

    Args:
        difficulty: ``"easy"`` or ``"hard"``.
        episodes: how many expert episodes (981 pairs each; the BC recipe takes 10).
        seed: the seed of everything random.
        expert: another demonstrator (for example a ``DeterministicExpert``);
            by default ``Expert(difficulty, seed=seed)``.
        window: the windowing function, :func:`window_chunks` by default.

    Returns:
        :class:`Demos` with ``states (N, 4)``, ``actions (N, 20)`` float32.
    """
    episodes = arguments.positive_int("episodes", episodes)
    seed = arguments.seed("seed", seed, room=episodes - 1)  # episode i is seeded seed + i
    expert = Expert(difficulty, seed=seed) if expert is None else expert  # Expert checks the difficulty
    if not isinstance(expert, Expert):
        raise ValueError(f"expert must be an fb.Expert or fb.DeterministicExpert, got {type(expert).__name__}")
    if expert.difficulty != difficulty:
        raise ValueError(f"the expert is for {expert.difficulty!r} but demos are for {difficulty!r}")
    expert.reseed()  # the same expert object gives the same demos for the same arguments
    episodes = grading_size("demo_episodes", episodes)
    return demos_from_episodes(run_expert(expert, episodes, seed), difficulty, window=window)
