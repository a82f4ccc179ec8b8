"""The Flappy Bird environment: one episode (the vector env is in :mod:`flappy.vector_env`).

Introduced in notebook 01. Both envs step the state held by :class:`flappy.world.World`
with the batch functions of :mod:`flappy.physics`; a test holds them equal
step for step, and both to runs recorded from the course's own env.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from flappy import arguments
from flappy import physics as ph
from flappy.plots.screen import render_frame
from flappy.world import World

ENV_ID = "flappy/FlappyBird-v0"  # registered at the end of this module
MAX_STEPS = 1000  # the step cap: reaching it counts as success
OBS_NAMES = ("dist_to_pipe", "gap1_y", "gap2_y", "bird_y")


def observation_space() -> spaces.Box:
    """The space of one observation: every value the env can emit is inside it."""
    low = np.array([ph.DIST_TO_PIPE_MIN, 0.0, 0.0, 0.0], dtype=np.float32)
    high = np.array([ph.DIST_TO_PIPE_MAX, 1.0, 1.0, 1.0], dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class ResetNeeded(gym.error.ResetNeeded, RuntimeError):
    """Gymnasium's order error (step or render before reset); a RuntimeError too."""


def warn_no_render_mode(env: gym.Env | gym.vector.VectorEnv) -> None:
    """Gymnasium's warning for ``render()`` without a render mode (as its classic-control envs give it)."""
    gym.logger.warn(
        "You are calling render method without specifying any render mode. You can specify the render_mode at "
        f'initialization, e.g. gym.make("{env.spec.id if env.spec else ENV_ID}", '
        'render_mode="rgb_array")'
    )


class FlappyBirdEnv(gym.Env):
    """A bird that holds a target height, and pipes to fly through: the course homework's task.

    ## Description
    The bird stays at ``x = 80`` px (radius 15) while pipes scroll left at
    3 px/step on an 800 x 448 px screen (y grows downwards). Each step the agent
    names a target height; a PD controller turns it into thrust, so the bird
    moves with momentum, not instantly. A pipe's x is its centre: pipes are
    60 px wide, 200 px apart, the first two at x = 880 and 1080 px. Each opening
    is 75 px tall.

    In ``"easy"`` mode every pipe has one opening. In ``"hard"`` mode pipes
    alternate: pipe 0 has two openings whose centres are 150 px apart, pipe 1
    one opening, pipe 2 two, and so on. Each single opening sits at the midpoint
    of the double pipe after it, so the bird arrives centred in front of the wall
    between its two openings. Gap centres are whole pixels: easy
    ``rng.integers(57, 391)``; hard, the upper one ``rng.integers(57, 241)`` and
    the lower 150 px below. One draw per pipe as it spawns (a single and the
    double after it share one), from ``self.np_random``.

    Dynamics per step (``H = 448``, ``g = 0.5``, ``s = 2.5``, ``v_max = 10``):
    ``thrust = clip(g/s - 3.5 * (target - y/H) + 1.2 * v / v_max, -1, 1)``,
    ``v = clip(v + g - s * thrust, -v_max, v_max)``, ``y = y + v``.

    ## Action Space
    ``Box(0, 1, (1,), float32)``: the target height as a fraction of the screen
    height (0 is the top). A float is accepted too. Out-of-range targets are
    clamped to [0, 1]; NaN, infinite and multi-valued actions raise ``ValueError``
    (execute an action chunk one target at a time), and so do bools, strings
    and complex numbers.

    ## Observation Space
    ``Box(low, high, (4,), float32)``, float32 of values computed in float64;
    the bird's velocity is not observed. The next pipe is the first whose right
    edge is right of the bird's centre (centre + 30 > 80).

    | index | name         | min      | max | meaning                                            |
    |-------|--------------|----------|-----|----------------------------------------------------|
    | 0     | dist_to_pipe | -0.03625 | 1   | next pipe's centre minus 80 px, / 800 px           |
    | 1     | gap1_y       | 0        | 1   | centre of the next pipe's upper opening, / 448 px  |
    | 2     | gap2_y       | 0        | 1   | centre of its lower opening (== gap1_y if single)  |
    | 3     | bird_y       | 0        | 1   | the bird's centre, / 448 px                        |

    ``dist_to_pipe`` is not clipped: it is 1 at reset, about 0.21 when a new
    pipe becomes the next one, and dips below 0 while the bird is inside the
    pipe, down to (51 - 80) / 800 = -0.03625 (the centre is a whole pixel > 50).

    ## Rewards
    +1 on the step a pipe is passed (its centre + 30 < 80), -1 on the step that
    crashes (even if a pipe was passed on it), otherwise 0.

    ## Starting State
    The bird at the middle of the screen (224 px) at rest; pipes 0 and 1 at
    x = 880 and 1080 px. ``reset(seed=s)`` draws the gaps from
    ``np.random.default_rng(s)``; ``reset()`` continues the generator.

    ## Episode End
    Terminated on a crash, checked after the move:

    | cause          | rule                                                                  |
    |----------------|-----------------------------------------------------------------------|
    | ``ceiling``    | ``y - 15 < 0``                                                        |
    | ``floor``      | ``y + 15 > 448``                                                      |
    | ``pipe``       | bird's extent ``80 +/- 15`` overlaps a pipe's ``x +/- 30`` (a 90 px   |
    |                | zone, about 30 steps) and its centre is more than 37.5 px from every  |
    |                | gap centre of that pipe                                               |
    | ``between_gaps`` | that, with the centre in the wall between a double pipe's openings  |

    ``info["crash_cause"]`` names it. Truncated when ``max_episode_steps``
    (1000) steps are done, even on a crashing step (then both flags are set);
    reaching it counts as success. Made with ``gym.make``, the cap is
    Gymnasium's ``TimeLimit`` (1000, or ``gym.make(..., max_episode_steps=n)``)
    and the env keeps no second one.

    ## Info
    ``velocity`` (px/step, positive is down), ``pipes_passed``, and the next
    pipe's geometry: ``pipe_x`` (its centre, px), ``gap1_px``, ``gap2_px``,
    ``double_gap``; ``crash_cause`` on termination.

    ## Arguments
    ``FlappyBirdEnv(difficulty="easy", render_mode=None, max_episode_steps=1000)``.
    As Gymnasium's envs: ``step`` or ``render`` before ``reset`` raises
    ``gymnasium.error.ResetNeeded``; ``render()`` without a render mode warns
    and returns None. ``gaps`` and ``bird_y`` are copies of the state.
    ``difficulty`` in ``{"easy", "hard"}``, ``render_mode`` in ``{None, "rgb_array"}``
    (``uint8 (448, 800, 3)`` frames drawn with numpy; openings are drawn 105 px
    tall, the room a 15 px-radius body has), ``max_episode_steps`` a positive int
    or None. Registered as ``flappy/FlappyBird-v0``, with
    :class:`~flappy.vector_env.FlappyBirdVectorEnv` as its ``vector_entry_point``.

    ## Version History
    * v0: the course homework's rules (pipe centres, 90 px collision zone, integer
      gaps, D S D S layout, +1 per pipe passed).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        difficulty: str = "easy",
        render_mode: str | None = None,
        max_episode_steps: int | None = MAX_STEPS,
    ):
        self.difficulty = ph.check_difficulty(difficulty)
        self.render_mode = arguments.render_mode("render_mode", render_mode)
        self.max_episode_steps = arguments.positive_int("max_episode_steps", max_episode_steps, or_none=True)
        self.observation_space = observation_space()
        self.action_space = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        self._world = World(difficulty, 1)
        self._needs_reset = self._never_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=arguments.seed("seed", seed, or_none=True))
        self._world = World(self.difficulty, 1)
        self._world.reset(0, self.np_random)
        self._needs_reset = self._never_reset = False
        return self._world.observe()[0], self._info()

    def step(self, action):
        if self._needs_reset:
            raise ResetNeeded("call reset() before step(), and again after an episode ends")
        targets = arguments.step_targets("action", action, None)
        causes, rewards = self._world.step(targets, np.array([0]), [self.np_random])
        terminated = bool(causes[0])
        t = int(self._world.t[0])
        truncated = self._cap is not None and t >= self._cap
        self._needs_reset = terminated or truncated
        info = self._info()
        if terminated:
            info["crash_cause"] = str(causes[0])
        return self._world.observe()[0], float(rewards[0]), terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        if self._never_reset:
            raise ResetNeeded("call reset() before render(): there is no episode to draw yet")
        w = self._world
        return render_frame(float(w.y[0]), w.gaps[0], int(w.t[0]))

    @property
    def _cap(self) -> int | None:
        """The env's own step cap; made by ``gym.make``, Gymnasium's TimeLimit holds the one cap instead."""
        return None if self.spec is not None else self.max_episode_steps

    @property
    def gaps(self) -> np.ndarray:
        """``(P, 2)`` gap centres of this episode's pipes in spawn order, px (NaN past those spawned); a copy."""
        return self._world.gaps[0].copy()

    @property
    def bird_y(self) -> float:
        """The bird's height, px (the observation holds it / 448)."""
        return float(self._world.y[0])

    def _info(self) -> dict[str, Any]:
        return {key: value[0].item() for key, value in self._world.info().items()}


if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="flappy.env:FlappyBirdEnv",
        vector_entry_point="flappy.vector_env:FlappyBirdVectorEnv",
        max_episode_steps=MAX_STEPS,
    )
