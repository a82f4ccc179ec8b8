"""The physics of the Flappy Bird task, as pure functions over batches.

Introduced in notebook 01. Every function works on arrays with a leading batch
axis ``(n,)`` so that :class:`flappy.env.FlappyBirdEnv` (``n = 1``) and
:class:`flappy.vector_env.FlappyBirdVectorEnv` (``n = num_envs``) run the very
same arithmetic: they cannot drift apart. The rules are the course homework's,
held by ``tests/test_course_reference.py`` against runs of the course's own env.

Coordinates are screen pixels with ``y`` growing downwards. The world scrolls,
the bird does not: it stays at ``x = BIRD_X`` while the centre of pipe ``k``
sits at ``x_k(t) = FIRST_PIPE_X + k * PIPE_SPACING - PIPE_SPEED * t`` after
``t`` steps. All three are whole pixels, so every pipe position is an integer
and the pipe rules below are exact integer arithmetic.
"""

from __future__ import annotations

import numpy as np

# Screen, in pixels.
SCREEN_WIDTH = 800
SCREEN_HEIGHT = 448

# The bird, in pixels.
BIRD_X = 80
BIRD_RADIUS = 15
START_Y = SCREEN_HEIGHT / 2

# Dynamics, per step.
GRAVITY = 0.5  # px / step^2, downwards
THRUST_SCALE = 2.5  # px / step^2 per unit of thrust
MAX_VELOCITY = 10.0  # px / step, |v| is clamped to this
HOVER_THRUST = GRAVITY / THRUST_SCALE  # the thrust that exactly cancels gravity
KP = 3.5  # on the position error, as a fraction of the screen height
KD = 1.2  # on the velocity, as a fraction of MAX_VELOCITY

# Pipes, in pixels.
PIPE_SPEED = 3  # px / step, leftwards
PIPE_WIDTH = 60
PIPE_HALF_WIDTH = PIPE_WIDTH // 2  # a pipe spans its centre +/- this
PIPE_SPACING = 200  # from one pipe's centre to the next one's
FIRST_PIPE_X = 880  # the centre of pipe 0 at reset; pipe 1 is at 1080
GAP_HEIGHT = 75  # the height of one opening
GAP_HALF = GAP_HEIGHT / 2  # the bird passes if its centre is this close to a gap centre
DOUBLE_GAP_SEPARATION = 150  # between the two centres of a double-gap pipe
GAP_MARGIN = GAP_HEIGHT // 2 + 20  # 57: gap centres stay this far from the top and bottom
# Gap centres are whole pixels drawn from half-open ranges [low, high).
EASY_GAP_RANGE = (GAP_MARGIN, SCREEN_HEIGHT - GAP_MARGIN)  # [57, 391)
HARD_UPPER_GAP_RANGE = (GAP_MARGIN, SCREEN_HEIGHT - GAP_MARGIN - DOUBLE_GAP_SEPARATION)  # [57, 241)

# Pipe bookkeeping: two pipes exist at reset; a pipe is dropped once its centre is
# left of PIPE_DROP_X, and a new one appended whenever fewer than PIPES_KEPT remain.
PIPES_AT_RESET = 2
PIPES_KEPT = 3
PIPE_DROP_X = -PIPE_WIDTH  # px, the centre x left of which a pipe is dropped

# The range of dist_to_pipe = (x_next - BIRD_X) / SCREEN_WIDTH. The next pipe's
# centre is a whole pixel right of BIRD_X - PIPE_HALF_WIDTH, so at least 51 px;
# the largest value is pipe 0 at reset.
DIST_TO_PIPE_MIN = (BIRD_X - PIPE_HALF_WIDTH + 1 - BIRD_X) / SCREEN_WIDTH  # -29/800 = -0.03625
DIST_TO_PIPE_MAX = (FIRST_PIPE_X - BIRD_X) / SCREEN_WIDTH  # 1.0

DIFFICULTIES = ("easy", "hard")
CRASH_CAUSES = ("ceiling", "floor", "pipe", "between_gaps")


def check_difficulty(difficulty: str) -> str:
    """Return ``difficulty`` unchanged, or raise a ValueError naming the allowed values."""
    if not isinstance(difficulty, str) or difficulty not in DIFFICULTIES:
        raise ValueError(f"difficulty must be 'easy' or 'hard', got {difficulty!r}")
    return difficulty


def draw_pipe(
    rng: np.random.Generator, difficulty: str, k: int, pending: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The gap centres of pipe ``k``, drawn when it spawns; pipes spawn in order ``k = 0, 1, ...``.

    Easy: one draw ``c = rng.integers(*EASY_GAP_RANGE)`` per pipe, ``(c, c)``.
    Hard: pipe 0 is a double ``(u, u + 150)`` with ``u = rng.integers(*HARD_UPPER_GAP_RANGE)``.
    Each odd pipe draws the double that follows it and is itself a single at
    that double's midpoint ``u + 75``; the even pipe after it takes the drawn
    double (``pending``) without a draw. So the layout is D S D S ..., and the
    bird arrives at every double centred in front of its wall.

    One scalar draw at a time, in spawn order: numpy's ``rng.integers(a, b, size=n)``
    need not give the same numbers as ``n`` calls of ``rng.integers(a, b)``.

    Args:
        rng: the episode's generator. difficulty: ``"easy"`` or ``"hard"`` (not
            checked here: the env's constructor did). k: the index of the pipe.
        pending: the double drawn with the previous (odd) pipe, or None.

    Returns:
        ``(gaps, pending)``: ``(2,)`` float64 ``(gap1, gap2)`` px with ``gap1 <= gap2``,
        and the double to hand to the next call.
    """
    if difficulty == "easy":
        c = float(rng.integers(*EASY_GAP_RANGE))
        return np.array([c, c]), None
    if k % 2 == 0 and pending is not None:
        return pending, None
    upper = float(rng.integers(*HARD_UPPER_GAP_RANGE))
    double = np.array([upper, upper + DOUBLE_GAP_SEPARATION])
    if k % 2 == 0:
        return double, None
    middle = upper + DOUBLE_GAP_SEPARATION / 2
    return np.array([middle, middle]), double


def thrust(
    y: np.ndarray, velocity: np.ndarray, target: np.ndarray, kp: float = KP, kd: float = KD
) -> np.ndarray:
    """The PD controller: turn a target height into thrust.

    ``thrust = HOVER - KP * (target - y / H) + KD * v / MAX_VELOCITY``, clipped
    to ``[-1, 1]`` (evaluated in this order, as the course does, so that the
    float64 results agree to the last bit). A target above the bird (smaller y)
    gives more thrust; so does falling (positive v), which damps the motion.
    Negative thrust pushes down.

    Args:
        y: ``(n,)`` bird heights, px. velocity: ``(n,)`` px/step, positive is down.
        target: ``(n,)`` targets in ``[0, 1]`` (fractions of the screen height).
        kp, kd: the gains; the environment always uses ``KP`` and ``KD`` (the
            PD widget of notebook 01 varies them).
    """
    error = target - y / SCREEN_HEIGHT
    raw = HOVER_THRUST - kp * error + kd * (velocity / MAX_VELOCITY)
    return np.clip(raw, -1.0, 1.0)


def step_bird(
    y: np.ndarray, velocity: np.ndarray, target: np.ndarray, kp: float = KP, kd: float = KD
) -> tuple[np.ndarray, np.ndarray]:
    """Advance the bird one step: ``v' = clip(v + (g - s * thrust))``, ``y' = y + v'``."""
    velocity = np.clip(velocity + (GRAVITY - thrust(y, velocity, target, kp, kd) * THRUST_SCALE),
                       -MAX_VELOCITY, MAX_VELOCITY)
    return y + velocity, velocity


def pipe_x(k: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Centre of pipe ``k`` after ``t`` steps, px (an integer)."""
    return FIRST_PIPE_X + PIPE_SPACING * np.asarray(k) - PIPE_SPEED * np.asarray(t)


def first_pipe_right_of(x: int, t: np.ndarray) -> np.ndarray:
    """Index of the first pipe whose centre is right of the whole pixel ``x`` after ``t`` steps.

    The smallest ``k >= 0`` with ``x_k(t) > x``; pipes before it have ``x_k(t) <= x``.
    """
    offset = PIPE_SPEED * np.asarray(t, dtype=np.int64) + x - FIRST_PIPE_X
    return np.maximum(0, offset // PIPE_SPACING + 1)


def next_pipe_index(t: np.ndarray) -> np.ndarray:
    """Index of the observed pipe: the first with ``x_k + PIPE_HALF_WIDTH > BIRD_X``.

    It is the pipe the bird has not yet cleared: it stays "next" until its right
    edge is at or left of the bird's centre (centre <= 50 px).
    """
    return first_pipe_right_of(BIRD_X - PIPE_HALF_WIDTH, t)


def pipes_passed(t: np.ndarray) -> np.ndarray:
    """How many pipes are passed after ``t`` steps: those with ``x_k + PIPE_HALF_WIDTH < BIRD_X``.

    The reward is +1 on the step this count goes up. (A pipe whose right edge is
    exactly at the bird's centre is neither next nor passed, for one step.)
    """
    return first_pipe_right_of(BIRD_X - PIPE_HALF_WIDTH - 1, t)


def pipes_spawned(t: np.ndarray) -> np.ndarray:
    """How many pipes exist (in total, since reset) after ``t`` steps.

    Two at reset; from step 1 on, ``PIPES_KEPT`` plus those dropped so far
    (centre left of ``PIPE_DROP_X``), since one is appended for each dropped.
    """
    t = np.asarray(t, dtype=np.int64)
    dropped = first_pipe_right_of(PIPE_DROP_X - 1, t)
    return np.where(t == 0, PIPES_AT_RESET, PIPES_KEPT + dropped)


def overlapping_pipe_index(t: np.ndarray) -> np.ndarray:
    """Index of the pipe whose horizontal extent overlaps the bird's, or -1 if none.

    Bird ``BIRD_X +/- BIRD_RADIUS`` against pipe ``x_k +/- PIPE_HALF_WIDTH``, strict
    on both sides: ``35 < x_k < 125``, a 90 px zone the pipe crosses in about
    30 steps. Pipes are 200 px apart, so at most one overlaps.
    """
    reach = BIRD_RADIUS + PIPE_HALF_WIDTH
    k = first_pipe_right_of(BIRD_X - reach, t)
    return np.where(pipe_x(k, t) < BIRD_X + reach, k, -1)


def next_pipe(gaps: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The next pipe's centre x and gap centres, all ``(n,)`` px.

    Args:
        gaps: ``(n, P, 2)`` gap centres of each sub-env's pipes.
        t: ``(n,)`` int steps since each sub-env's reset.
    """
    k = next_pipe_index(t)
    rows = np.arange(len(t))
    return pipe_x(k, t), gaps[rows, k, 0], gaps[rows, k, 1]


def observe(y: np.ndarray, gaps: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The observation ``(dist_to_pipe, gap1_y, gap2_y, bird_y)``, ``(n, 4)`` float32.

    ``dist_to_pipe = (x_next - BIRD_X) / SCREEN_WIDTH``, not clipped: from 1.0 at
    reset down to ``DIST_TO_PIPE_MIN`` (-0.03625) while the bird is inside the
    pipe. The others are px / ``SCREEN_HEIGHT``. Computed in float64, then
    rounded once to float32. The bird's velocity is not observed.
    """
    x, gap1, gap2 = next_pipe(gaps, t)
    obs = np.stack([(x - BIRD_X) / SCREEN_WIDTH, gap1 / SCREEN_HEIGHT, gap2 / SCREEN_HEIGHT,
                    y / SCREEN_HEIGHT], axis=1)
    return obs.astype(np.float32)


def crash_cause(y: np.ndarray, gaps: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Why each bird crashed, or ``""`` if it did not: ``(n,)`` array of str.

    - ``"ceiling"`` / ``"floor"``: ``y - BIRD_RADIUS < 0`` / ``y + BIRD_RADIUS > SCREEN_HEIGHT``.
    - Pipes: the bird's horizontal extent overlaps a pipe's
      (:func:`overlapping_pipe_index`) and its centre is more than ``GAP_HALF``
      from every gap centre of that pipe.
    - ``"between_gaps"``: that, at a double-gap pipe, with the centre in the wall
      between the two openings: where the averaged action points.
    - ``"pipe"``: that, anywhere else (above, below, or at a single-gap pipe).
    """
    k = overlapping_pipe_index(t)
    rows = np.arange(len(t))
    gap1, gap2 = gaps[rows, np.maximum(k, 0), 0], gaps[rows, np.maximum(k, 0), 1]
    in_gap = (np.abs(y - gap1) <= GAP_HALF) | (np.abs(y - gap2) <= GAP_HALF)
    between = (gap2 - gap1 > GAP_HEIGHT) & (y > gap1 + GAP_HALF) & (y < gap2 - GAP_HALF)
    cause = np.full(len(y), "", dtype=object)
    hit = (k >= 0) & ~in_gap
    cause[hit] = "pipe"
    cause[hit & between] = "between_gaps"
    cause[y + BIRD_RADIUS > SCREEN_HEIGHT] = "floor"
    cause[y - BIRD_RADIUS < 0] = "ceiling"
    return cause


def step_reward(t: np.ndarray, crashed: np.ndarray) -> np.ndarray:
    """The reward of the step that ended at ``t`` (>= 1): -1 on a crash, else +1 if a pipe was just passed, else 0."""
    passed = pipes_passed(t) > pipes_passed(np.asarray(t) - 1)
    return np.where(crashed, -1.0, np.where(passed, 1.0, 0.0))
