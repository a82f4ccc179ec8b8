"""Evaluate a policy with receding-horizon rollouts: predict 20, execute 10, repeat.

Introduced in notebook 01. All episodes run in lockstep in one vector env, so
the policy is queried once every ``execute`` steps with one batch of all the
episodes' states.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from flappy import arguments
from flappy.chunking import ACTION_CHUNK, EXECUTE_STEPS
from flappy.cpu import small_net_cpu
from flappy.data import run_expert
from flappy.env import MAX_STEPS
from flappy.expert import Expert
from flappy.grading import grading_size
from flappy.physics import CRASH_CAUSES
from flappy.rollout import Episode, rollout

EVAL_EPISODES = 50  # the protocol: every policy is scored on the same 50 episodes
EVAL_SEED = 1000  # evaluation episodes are seeded 1000, 1001, ...; demos use 0, 1, ...

Policy = nn.Module | Callable[[np.ndarray], np.ndarray]


def predict(policy: Policy, states: np.ndarray) -> np.ndarray:
    """Query a policy once, without gradients: ``(N, 4)`` states -> ``(N, chunk)`` float32 targets.

    A torch module gets a float32 tensor; any other callable gets the numpy array.
    """
    states = np.asarray(states, dtype=np.float32)
    if isinstance(policy, nn.Module):
        with torch.no_grad():
            out = policy(torch.as_tensor(states))
    else:
        out = policy(states)
    if isinstance(out, torch.Tensor):
        out = out.detach().cpu().numpy()
    return np.asarray(out, dtype=np.float32)


@dataclass
class EvalResult:
    """The outcome of :func:`evaluate`.

    Attributes:
        mean, std: of the episode lengths (capped at 1000).
        lengths: ``(episodes,)`` int, steps survived by each episode.
        success_rate: the share of episodes that reached the cap.
        crash_causes: counts of every cause in ``CRASH_CAUSES`` (zeros included).
        episodes: with ``record=True``, the :class:`~flappy.rollout.Episode` of
            each, with every predicted chunk and the step it was made at.
    """

    difficulty: str
    mean: float
    std: float
    lengths: np.ndarray
    success_rate: float
    crash_causes: dict[str, int]
    episodes: list[Episode] | None = None

    @property
    def crashes(self) -> int:
        return sum(self.crash_causes.values())

    def as_dict(self) -> dict:
        """The JSON-ready summary: mean, std, lengths, success_rate, crash_causes."""
        return {
            "difficulty": self.difficulty,
            "mean": self.mean,
            "std": self.std,
            "lengths": [int(n) for n in self.lengths],
            "success_rate": self.success_rate,
            "crash_causes": dict(self.crash_causes),
        }

    def __repr__(self) -> str:
        causes = ", ".join(f"{k} {v}" for k, v in self.crash_causes.items() if v) or "none"
        return (
            f"EvalResult({self.difficulty}: {self.mean:.0f} ± {self.std:.0f} over {len(self.lengths)} "
            f"episodes, success {self.success_rate:.0%}, crashes: {causes})"
        )


class ChunkController:
    """Lets a chunk policy drive :func:`~flappy.rollout.rollout`.

    Every ``execute`` steps it asks the policy for a ``(n, chunk)`` batch of
    chunks and checks it; in between it plays the next column of the last one.
    """

    def __init__(self, policy: Policy, chunk: int, execute: int):
        self.policy, self.chunk, self.execute = policy, chunk, execute
        self.steps: list[int] = []
        self.chunks: list[np.ndarray] = []

    def reset(self, num_envs: int) -> None:
        self.steps, self.chunks = [], []

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray:
        if t % self.execute == 0:
            self.steps.append(t)
            self.chunks.append(self.predict(obs))
        return self.chunks[-1][:, t % self.execute]

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """Query the policy once: ``(n, 4)`` states -> checked ``(n, chunk)`` float32."""
        out = predict(self.policy, obs)
        expected = (len(obs), self.chunk)
        if out.shape != expected:
            raise ValueError(
                f"the policy must map states (B, 4) to chunks (B, {self.chunk}); given B = {len(obs)} "
                f"states it returned shape {out.shape}, expected {expected}"
            )
        if not np.all(np.isfinite(out)):
            raise ValueError(f"the policy returned NaN or infinite targets, for example {out[~np.isfinite(out)][:3]}")
        if out.min() < 0.0 or out.max() > 1.0:
            raise ValueError(
                f"the policy returned targets in [{out.min():.3f}, {out.max():.3f}]; targets must lie in "
                "[0, 1] (end the network with a Sigmoid)"
            )
        return out


def _summarise(
    difficulty: str, lengths: np.ndarray, causes: list[str | None], episodes, cap: int = MAX_STEPS
) -> EvalResult:
    counts = Counter(c for c in causes if c is not None)
    return EvalResult(
        difficulty=difficulty,
        mean=float(np.mean(lengths)),
        std=float(np.std(lengths)),
        lengths=np.asarray(lengths, dtype=np.int64),
        success_rate=float(np.mean(np.asarray(lengths) >= cap)),
        crash_causes={cause: counts.get(cause, 0) for cause in CRASH_CAUSES},
        episodes=episodes,
    )


def check_policy(policy: object) -> Policy:
    """``policy`` if it can be queried with a batch of states, else a ValueError saying what to pass."""
    arguments.instance("policy", policy)
    if isinstance(policy, Expert):
        raise ValueError("an Expert acts at every step, not in chunks: use fb.evaluate_expert(expert)")
    if isinstance(policy, nn.Module):
        return arguments.policy_module("policy", policy)
    if not callable(policy):
        raise ValueError(f"policy must be a torch module or a callable, got {type(policy).__name__}")
    return policy


def evaluate(
    policy: Policy,
    difficulty: str,
    episodes: int = EVAL_EPISODES,
    seed: int = EVAL_SEED,
    chunk: int = ACTION_CHUNK,
    execute: int = EXECUTE_STEPS,
    record: bool = False,
    max_steps: int = MAX_STEPS,
) -> EvalResult:
    """Roll a policy out for ``episodes`` episodes with a receding horizon.

    At steps ``0, execute, 2 * execute, ...`` the policy predicts a chunk of
    ``chunk`` targets for every running episode at once; the first ``execute``
    of them are played open loop, the rest are discarded. Episode ``i`` is
    seeded ``seed + i``. A policy with a ``reseed(seed)`` method (a sampling
    policy, :class:`~flappy.flow.FlowMatchingPolicy`) is reseeded with ``seed``
    first, so that the same seed gives the same samples and lengths.

    Args:
        policy: a torch module or any callable mapping ``(B, 4)`` states to
            ``(B, chunk)`` targets in [0, 1] (the expert: :func:`evaluate_expert`).
        difficulty: ``"easy"`` or ``"hard"``.
        episodes: how many (50 in the protocol).
        seed: the seed of the first episode.
        chunk, execute: predicted and executed targets per query (20 and 10), ``1 <= execute <= chunk``.
        record: keep every episode's trajectory and predicted chunks.
        max_steps: the step cap (1000 in the protocol; the chunking widget flies shorter).

    Returns:
        :class:`EvalResult`.
    """
    policy = check_policy(policy)  # difficulty is checked by the vector env the episodes run in
    episodes, seed = arguments.positive_int("episodes", episodes), arguments.seed("seed", seed)
    episodes = grading_size("eval_episodes", episodes)
    chunk, execute = arguments.positive_int("chunk", chunk), arguments.positive_int("execute", execute)
    max_steps = arguments.positive_int("max_steps", max_steps)
    if execute > chunk:
        raise ValueError(f"execute must be at most chunk: it plays the first execute of chunk targets, "
                         f"got execute={execute}, chunk={chunk}")
    controller = ChunkController(policy, chunk, execute)
    was_training = isinstance(policy, nn.Module) and policy.training
    if isinstance(policy, nn.Module):
        policy.eval()
    if callable(getattr(policy, "reseed", None)):  # a sampling policy: same seed, same noise, same lengths
        policy.reseed(seed)
    try:
        with small_net_cpu():
            result = rollout(controller, difficulty, episodes, seed, record=record, max_steps=max_steps)
    finally:
        if was_training:
            policy.train()
    if record:
        steps = np.array(controller.steps)
        chunks = np.stack(controller.chunks)  # (Q, n, chunk)
        for i, episode in enumerate(result.episodes):
            made = steps < episode.length
            episode.chunk_steps = steps[made]
            episode.chunks = chunks[made, i]
    return _summarise(difficulty, result.lengths, result.crash_causes, result.episodes, max_steps)


def evaluate_expert(
    expert: Expert, episodes: int = EVAL_EPISODES, seed: int = EVAL_SEED, record: bool = False
) -> EvalResult:
    """The expert's score under the same protocol: it picks a target at every step, in its own mode.

    Introduced in notebook 01. Episode ``i`` is seeded ``seed + i``, as in :func:`evaluate`.
    """
    if not isinstance(expert, Expert):
        raise ValueError(f"evaluate_expert takes an fb.Expert (a policy goes to fb.evaluate), got {expert!r}")
    episodes, seed = arguments.positive_int("episodes", episodes), arguments.seed("seed", seed)
    recorded = run_expert(expert, episodes, seed)
    lengths = np.array([e.length for e in recorded])
    return _summarise(expert.difficulty, lengths, [e.crash_cause for e in recorded], recorded if record else None)
