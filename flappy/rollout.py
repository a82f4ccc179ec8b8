"""Run many episodes in lockstep and record what happened in each.

Introduced in notebook 02 (the expert's demonstrations) and used again in
notebook 05 (evaluating a policy). :func:`rollout` steps every episode at once
in a :class:`~flappy.vector_env.FlappyBirdVectorEnv`; a *controller* turns the batch of
observations into one target per episode at every step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from flappy import arguments
from flappy.env import MAX_STEPS
from flappy.vector_env import FlappyBirdVectorEnv


@dataclass
class Episode:
    """Everything recorded about one episode of ``length`` steps.

    Attributes:
        obs: ``(T + 1, 4)`` float32, ``obs[t]`` is seen before action ``t``.
        actions: ``(T,)`` float32, the executed targets.
        bird_y: ``(T + 1,)`` float64, the bird's centre in px.
        velocity: ``(T + 1,)`` float64, px/step (positive is down).
        gaps: ``(P, 2)`` float64, the gap centres of every pipe spawned in this
            episode (including on its last step), in spawn order, px.
        length: ``T``, the number of steps survived (1000 is success).
        crash_cause: ``"ceiling"``, ``"floor"``, ``"pipe"``, ``"between_gaps"``,
            or ``None`` if it reached the step cap.
        commitment: ``(T,)`` int8, the expert's gap choice at each step
            (-1 undecided, 0 upper, 1 lower); ``None`` for a policy.
        chunk_steps: ``(Q,)`` int, the steps at which a chunk was predicted.
        chunks: ``(Q, chunk)`` float32, the predicted chunks (empty for the expert).
    """

    obs: np.ndarray
    actions: np.ndarray
    bird_y: np.ndarray
    velocity: np.ndarray
    gaps: np.ndarray
    length: int
    crash_cause: str | None
    commitment: np.ndarray | None = None
    chunk_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    chunks: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.float32))

    def world_x(self) -> np.ndarray:
        """``(T + 1,)`` the bird's x in world pixels (the pipes stand still there)."""
        from flappy.physics import BIRD_X, PIPE_SPEED

        return BIRD_X + PIPE_SPEED * np.arange(self.length + 1)

    def __repr__(self) -> str:
        end = self.crash_cause or "reached the cap"
        return f"Episode(length={self.length}, {end})"


class Controller(Protocol):
    """What :func:`rollout` asks for a target at every step."""

    def reset(self, num_envs: int) -> None: ...

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray: ...


@dataclass
class RolloutResult:
    """The outcome of :func:`rollout`: one entry per episode."""

    lengths: np.ndarray  # (n,) int
    crash_causes: list[str | None]
    episodes: list[Episode] | None  # only with record=True


def rollout(
    controller: Controller,
    difficulty: str,
    episodes: int,
    seed: int | list[int],
    record: bool = True,
    max_steps: int = MAX_STEPS,
) -> RolloutResult:
    """Run ``episodes`` episodes in lockstep; episode ``i`` is seeded ``seed + i`` (or ``seed[i]``, given a list).

    All episodes start together, so step ``t`` of the loop is step ``t`` of every
    episode still running. A finished episode is autoreset by the vector env;
    what happens after its end is ignored.
    """
    episodes = arguments.positive_int("episodes", episodes)
    if isinstance(seed, (list, tuple, np.ndarray)):  # each a seed, no None (every episode is seeded)
        seed = [arguments.seed("seed", s) for s in seed]
    else:
        seed = arguments.seed("seed", seed, room=episodes - 1)  # episode i is seeded seed + i
    env = FlappyBirdVectorEnv(episodes, difficulty, max_episode_steps=max_steps)
    obs, info = env.reset(seed=seed)
    controller.reset(env.num_envs)
    n = env.num_envs
    lengths = np.zeros(n, dtype=np.int64)
    causes: list[str | None] = [None] * n
    done = np.zeros(n, dtype=bool)
    gaps: list[np.ndarray | None] = [None] * n
    if record:
        obs_buf = np.zeros((max_steps + 1, n, 4), dtype=np.float32)
        act_buf = np.zeros((max_steps, n), dtype=np.float32)
        y_buf = np.zeros((max_steps + 1, n))
        v_buf = np.zeros((max_steps + 1, n))
        obs_buf[0], y_buf[0], v_buf[0] = obs, env.bird_y, info["velocity"]
    for t in range(max_steps):
        targets = controller(obs, t)
        obs, _, terminated, truncated, info = env.step(targets)
        if record:
            act_buf[t] = np.clip(targets, 0.0, 1.0)
            obs_buf[t + 1], y_buf[t + 1], v_buf[t + 1] = obs, env.bird_y, info["velocity"]
        ended = (terminated | truncated) & ~done
        every_gap = env.gaps if record and ended.any() else None  # (n, P, 2), one copy per step that ends one
        for i in np.flatnonzero(ended):
            lengths[i] = t + 1
            causes[i] = str(info["crash_cause"][i]) if terminated[i] else None
            if record:
                gaps[i] = every_gap[i][~np.isnan(every_gap[i, :, 0])]  # the ended episode's, till the next step
        done |= ended
        if done.all():
            break
    if not done.all():
        raise RuntimeError("an episode outlived max_steps: the env's step cap is broken")
    result = RolloutResult(lengths=lengths, crash_causes=causes, episodes=None)
    if record:
        result.episodes = [
            Episode(
                obs=obs_buf[: lengths[i] + 1, i].copy(),
                actions=act_buf[: lengths[i], i].copy(),
                bird_y=y_buf[: lengths[i] + 1, i].copy(),
                velocity=v_buf[: lengths[i] + 1, i].copy(),
                gaps=gaps[i],
                length=int(lengths[i]),
                crash_cause=causes[i],
            )
            for i in range(n)
        ]
    return result
