"""Many Flappy Bird episodes stepped at once in numpy: the fast path.

Introduced in notebook 01, used by :func:`flappy.rollout.rollout`. Same rules,
same state (:class:`flappy.world.World`) and same arithmetic as
:class:`flappy.env.FlappyBirdEnv`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from flappy import arguments
from flappy import physics as ph
from flappy.env import MAX_STEPS, ResetNeeded, observation_space, warn_no_render_mode
from flappy.plots.screen import render_frame
from flappy.world import World


class FlappyBirdVectorEnv(VectorEnv):
    """``num_envs`` Flappy Bird episodes stepped at once in numpy: the fast path.

    Introduced in notebook 01. The physics, spaces, rewards and episode end are
    those of :class:`~flappy.env.FlappyBirdEnv`; ``reset(seed=s)`` makes sub-env
    ``i`` identical to ``FlappyBirdEnv().reset(seed=s + i)``, step for step, and
    ``reset(seed=[s0, s1, ...])`` seeds each one; ``reset()`` continues every
    sub-env's generator.

    Autoreset mode is ``AutoresetMode.NEXT_STEP`` (Gymnasium's default): the
    step that ends sub-env ``i`` returns its last observation with
    ``terminated`` or ``truncated`` set; the next ``step`` ignores its action,
    resets it with its own generator (no reseeding, as ``FlappyBirdEnv.reset()``
    without a seed) and returns the first observation of its new episode with
    reward 0.

    Actions: ``(num_envs,)`` or ``(num_envs, 1)`` targets in [0, 1], clamped.
    Info: the keys of :class:`~flappy.env.FlappyBirdEnv` as ``(num_envs,)``
    arrays, each with Gymnasium's ``_key`` mask; ``crash_cause`` holds ``""``
    where no crash. Pipe gap centres of every sub-env are in ``self.gaps`` (px),
    in spawn order (a copy). Seeds: an int, None, or a list of one per sub-env.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 8,
        difficulty: str = "easy",
        render_mode: str | None = None,
        max_episode_steps: int | None = MAX_STEPS,
    ):
        self.num_envs = arguments.positive_int("num_envs", num_envs)
        self.difficulty = ph.check_difficulty(difficulty)
        self.render_mode = arguments.render_mode("render_mode", render_mode)
        self.max_episode_steps = arguments.positive_int("max_episode_steps", max_episode_steps, or_none=True)
        self.single_observation_space = observation_space()
        self.single_action_space = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._world = World(difficulty, self.num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    @property
    def bird_y(self) -> np.ndarray:
        """``(num_envs,)`` the birds' heights, px (the observation holds them / 448)."""
        return self._world.y.copy()

    @property
    def gaps(self) -> np.ndarray:
        """``(num_envs, P, 2)`` gap centres of every sub-env's pipes, px (NaN past those spawned); a copy."""
        return self._world.gaps.copy()

    def _seeds(self, seed) -> list[int | None]:
        if not isinstance(seed, (list, tuple, np.ndarray)):
            first = arguments.seed("seed", seed, room=self.num_envs - 1, or_none=True)  # sub-env i is seeded seed + i
            return [None if first is None else first + i for i in range(self.num_envs)]
        seeds = [arguments.seed("seed", s, or_none=True) for s in seed]
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset got {len(seeds)} seeds for {self.num_envs} sub-envs")
        return seeds

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        seeds = self._seeds(seed)
        if seed is not None or self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._world = World(self.difficulty, self.num_envs)
        for i, rng in enumerate(self._rngs):
            self._world.reset(i, rng)
        self._autoreset[:] = False
        return self._world.observe(), self._info(np.zeros(self.num_envs, dtype=object))

    def step(self, actions):
        if self._rngs is None:
            raise ResetNeeded("call reset() before step()")
        targets = arguments.step_targets("action", actions, self.num_envs)
        causes = np.full(self.num_envs, "", dtype=object)
        rewards = np.zeros(self.num_envs)
        resetting = np.flatnonzero(self._autoreset)
        for i in resetting:
            self._world.reset(i, self._rngs[i])
        live = np.flatnonzero(~self._autoreset)
        causes[live], rewards[live] = self._world.step(targets[live], live, self._rngs)
        terminated = causes != ""
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = self._world.t >= self.max_episode_steps
        truncated[resetting] = False
        self._autoreset = terminated | truncated
        return self._world.observe(), rewards, terminated, truncated, self._info(causes)

    def render(self):
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        if self._rngs is None:
            raise ResetNeeded("call reset() before render(): there are no episodes to draw yet")
        w = self._world
        return tuple(render_frame(float(w.y[i]), w.gaps[i], int(w.t[i])) for i in range(self.num_envs))

    def _info(self, causes: np.ndarray) -> dict[str, np.ndarray]:
        info: dict[str, np.ndarray] = self._world.info()
        everywhere = np.ones(self.num_envs, dtype=bool)
        info = {**info, **{f"_{key}": everywhere for key in info}}
        info["crash_cause"] = causes.astype(str)
        info["_crash_cause"] = causes != ""
        return info
