"""The scripted experts whose demonstrations the policies imitate.

Introduced in notebook 02. The expert reads only the observation, so anything
it decides that is not in the observation (which gap it committed to) shows up
in the data as two different actions after the same state.
"""

from __future__ import annotations

import numpy as np

from flappy import arguments
from flappy.physics import check_difficulty

SMOOTHING = 0.15  # exponential moving average factor on the raw target
COMMIT_DISTANCE = 0.18  # dist_to_pipe below which the hard-mode expert picks a gap
DOUBLE_GAP_MIN = 0.05  # gap2_y - gap1_y above this marks a double-gap pipe (normalised)

UNDECIDED, UPPER, LOWER = -1, 0, 1


def commit_mask(states: np.ndarray, window: float = 0.03) -> np.ndarray:
    """Which states sit at a double-gap pipe just inside the commit distance.

    There the hard-mode expert has just flipped its coin, so the chunks that
    follow these states split between the two gaps: the multimodality.

    Args:
        states: ``(N, 4)`` observations.
        window: how far inside ``COMMIT_DISTANCE`` (in units of dist_to_pipe).

    Returns:
        ``(N,)`` bool: double gap and ``COMMIT_DISTANCE - window <= dist < COMMIT_DISTANCE``.
    """
    states = np.asarray(states)
    dist, gap1, gap2 = states[:, 0], states[:, 1], states[:, 2]
    double = gap2 - gap1 > DOUBLE_GAP_MIN
    return double & (dist < COMMIT_DISTANCE) & (dist >= COMMIT_DISTANCE - window)


class Expert:
    """The demonstrator: aims at the next opening, smoothing its target.

    Easy mode: the raw target is ``gap1_y``. Hard mode, at a double-gap pipe:
    while ``dist_to_pipe >= 0.18`` the raw target is the midpoint of the two
    gaps; the first time ``dist_to_pipe < 0.18`` it commits, with equal odds,
    to one gap for the rest of that pipe. A new pipe (a new ``(gap1_y, gap2_y)``)
    clears the commitment. The action is an exponential moving average of the
    raw target: ``a_t = a_{t-1} + 0.15 * (raw_t - a_{t-1})``, starting at the
    first raw target (``a_0 = raw_0``), clipped to [0, 1] on the way out. As in
    the course, the midpoint is computed in the observation's dtype (float32 for
    the env's observations) and the average in float64, so the targets agree
    with the course expert's to the last bit.

    Two ways to use it:

    - one episode: ``expert.reset()`` then ``expert.act(obs) -> float`` with
      ``obs`` of shape ``(4,)``;
    - ``n`` episodes in a vector env: ``expert.reset(num_envs=n)`` then
      ``expert.act_batch(obs) -> (n,) float64`` with ``obs`` of shape ``(n, 4)``;
      after sub-envs autoreset, clear their memory with ``expert.reset_envs(mask)``.

    Args:
        difficulty: ``"easy"`` or ``"hard"``.
        seed: seeds the coin flips of the commitment.
    """

    def __init__(self, difficulty: str = "easy", seed: int | np.random.Generator | None = None):
        self.difficulty = check_difficulty(difficulty)
        if not isinstance(seed, np.random.Generator):
            seed = arguments.seed("seed", seed, or_none=True)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reseed(self) -> None:
        """Start the coin flips again from the seed it was made with (an int seed; a Generator goes on)."""
        if not isinstance(self.seed, np.random.Generator):
            self.rng = np.random.default_rng(self.seed)

    def reset(self, num_envs: int = 1) -> None:
        """Forget everything: the smoothed target, the commitment, the current pipe."""
        self.smoothed = np.full(num_envs, np.nan)
        self.commitment = np.full(num_envs, UNDECIDED, dtype=np.int64)
        self.signature = np.full((num_envs, 2), np.nan)

    def reset_envs(self, mask: np.ndarray) -> None:
        """Forget the memory of the sub-envs where ``mask`` is True (new episodes)."""
        self.smoothed[mask] = np.nan
        self.commitment[mask] = UNDECIDED
        self.signature[mask] = np.nan

    def act(self, obs: np.ndarray) -> float:
        """The target for one observation ``(4,)``; the expert must be ``reset()`` for one env."""
        obs = np.asarray(obs)
        if obs.shape != (4,):
            raise ValueError(f"act takes one observation of shape (4,), got {obs.shape}; use act_batch for (n, 4)")
        if len(self.smoothed) != 1:
            raise ValueError(f"this expert was reset for {len(self.smoothed)} envs; call reset() for one")
        return float(self.act_batch(obs[None])[0])

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """Targets for a batch of observations ``(n, 4)`` -> ``(n,)`` float64."""
        given = np.asarray(obs)
        if given.ndim != 2 or given.shape[1] != 4:
            raise ValueError(f"act_batch takes observations of shape (n, 4), got {given.shape}")
        if given.dtype.kind not in "iuf" or not np.all(np.isfinite(given)):
            raise ValueError(f"act_batch takes observations of finite real numbers, got dtype {given.dtype} "
                             "with NaN, infinite or non-numeric values")
        if len(given) != len(self.smoothed):
            self.reset(num_envs=len(given))
        obs = given.astype(np.float64)
        dist, gap1, gap2 = obs[:, 0], obs[:, 1], obs[:, 2]
        midpoint = ((given[:, 1] + given[:, 2]) / 2).astype(np.float64)
        signature = obs[:, 1:3]
        new_pipe = np.any(signature != self.signature, axis=1)
        self.commitment[new_pipe] = UNDECIDED
        self.signature[new_pipe] = signature[new_pipe]

        double = (gap2 - gap1 > DOUBLE_GAP_MIN) & (self.difficulty == "hard")
        deciding = double & (self.commitment == UNDECIDED) & (dist < COMMIT_DISTANCE)
        self.commitment[deciding] = self._choose(int(deciding.sum()))

        raw = np.where(self.commitment == LOWER, gap2, gap1)
        raw = np.where(double & (self.commitment == UNDECIDED), midpoint, raw)
        start = np.isnan(self.smoothed)
        self.smoothed[~start] += SMOOTHING * (raw[~start] - self.smoothed[~start])
        self.smoothed[start] = raw[start]
        return np.clip(self.smoothed, 0.0, 1.0)

    def _choose(self, count: int) -> np.ndarray:
        return np.where(self.rng.random(count) < 0.5, UPPER, LOWER)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.difficulty!r})"


class DeterministicExpert(Expert):
    """The same expert, but it always commits to one gap: the upper (``gap1_y``) unless told ``side="lower"``.

    Its demonstrations are unimodal even in hard mode: one state, one action.
    The upper one is the relabeller of DAgger (notebook 07); notebook 06's
    scripted class has pilots of both sides.
    """

    def __init__(self, difficulty: str = "easy", side: str = "upper"):
        if side not in ("upper", "lower"):
            raise ValueError(f"side must be 'upper' or 'lower', got {side!r}")
        super().__init__(difficulty, seed=0)
        self.side = side

    def _choose(self, count: int) -> np.ndarray:
        return np.full(count, UPPER if self.side == "upper" else LOWER)

    def __repr__(self) -> str:
        side = "" if self.side == "upper" else f", side={self.side!r}"
        return f"{type(self).__name__}({self.difficulty!r}{side})"
