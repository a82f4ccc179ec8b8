"""The state of ``n`` Flappy Bird episodes as arrays, and the one place that steps it.

Shared by :class:`flappy.env.FlappyBirdEnv` (``n = 1``) and
:class:`flappy.vector_env.FlappyBirdVectorEnv`; all the rules are the batch
functions of :mod:`flappy.physics`.
"""

from __future__ import annotations

import numpy as np

from flappy import physics as ph

GAP_CAPACITY = 16  # pipes stored per episode before the arrays grow (1000 steps spawn 14)


class World:
    """The state of ``n`` episodes as arrays; the one place that steps them.

    ``gaps[i, k]`` holds pipe ``k``'s gap centres once it has spawned (NaN before);
    ``pending[i]`` the hard-mode double drawn with the last odd pipe, not spawned yet.
    The difficulty is checked by the envs' constructors, not here.
    """

    def __init__(self, difficulty: str, n: int):
        self.difficulty = difficulty
        self.y = np.full(n, ph.START_Y)
        self.velocity = np.zeros(n)
        self.t = np.zeros(n, dtype=np.int64)
        self.gaps = np.full((n, GAP_CAPACITY, 2), np.nan)
        self.spawned = np.zeros(n, dtype=np.int64)
        self.pending = np.full((n, 2), np.nan)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        self.y[i], self.velocity[i], self.t[i] = ph.START_Y, 0.0, 0
        self.gaps[i], self.spawned[i], self.pending[i] = np.nan, 0, np.nan
        self._spawn(i, rng)

    def _spawn(self, i: int, rng: np.random.Generator) -> None:
        """Draw pipes for episode ``i``, one at a time in order, until it has as many as the rules say."""
        want = int(ph.pipes_spawned(self.t[i]))
        if want > self.gaps.shape[1]:
            pad = np.full((len(self.t), max(want, 2 * self.gaps.shape[1]) - self.gaps.shape[1], 2), np.nan)
            self.gaps = np.concatenate([self.gaps, pad], axis=1)
        while self.spawned[i] < want:
            k = int(self.spawned[i])
            pending = None if np.isnan(self.pending[i, 0]) else self.pending[i].copy()
            self.gaps[i, k], pending = ph.draw_pipe(rng, self.difficulty, k, pending)
            self.pending[i] = np.nan if pending is None else pending
            self.spawned[i] += 1

    def step(self, targets: np.ndarray, rows: np.ndarray, rngs: list[np.random.Generator]):
        """Step the episodes in ``rows``; return their crash causes and rewards."""
        y, v = ph.step_bird(self.y[rows], self.velocity[rows], targets)
        self.y[rows], self.velocity[rows] = y, v
        self.t[rows] += 1
        for i in rows[ph.pipes_spawned(self.t[rows]) > self.spawned[rows]]:
            self._spawn(int(i), rngs[i])
        cause = ph.crash_cause(y, self.gaps[rows], self.t[rows])
        return cause, ph.step_reward(self.t[rows], cause != "")

    def observe(self) -> np.ndarray:
        return ph.observe(self.y, self.gaps, self.t)

    def info(self) -> dict[str, np.ndarray]:
        x, gap1, gap2 = ph.next_pipe(self.gaps, self.t)
        return {
            "velocity": self.velocity.copy(),
            "pipes_passed": ph.pipes_passed(self.t),
            "pipe_x": x.astype(np.float64),
            "gap1_px": gap1,
            "gap2_px": gap2,
            "double_gap": gap2 - gap1 > ph.GAP_HEIGHT,
        }
