"""Flow matching: a generative policy that samples one chunk instead of averaging two.

Introduced in notebook 07. MSE regression (notebook 05) predicts the mean of
the expert's chunks at a state, and at a double-gap pipe that mean is the wall.
A flow-matching policy learns a velocity field that carries Gaussian noise to
the distribution of chunks, so a sample lands on one gap or the other.

Training (conditional flow matching, linear path): draw noise ``x0 ~ N(0, I)``,
a data chunk ``x1`` and a time ``t ~ U(0, 1)``; the point on the straight line
between them and its velocity are

    x_t = (1 - t) * x0 + t * x1,        v_target = x1 - x0,

and the network ``v_theta(x_t, t, s)`` regresses ``v_target`` with MSE.
Sampling integrates ``dx/dt = v_theta(x, t, s)`` from ``t = 0`` (noise) to
``t = 1`` (a chunk) with Euler steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import nn

from flappy import arguments
from flappy.chunking import ACTION_CHUNK

# Euler steps from noise to a chunk. One step returns x0 + v(x0, 0), which is
# about the mean chunk: the MSE answer again. Measured on the recipe's hard-mode
# policy (seed 0, notebook 07), 200 samples at the first commit state of each of
# 20 double pipes: 1 step puts 72% in the wall; 10 steps split 40% upper, 56%
# lower, 3% in the wall. (On an earlier version of the task, 20 and 50 steps
# changed that little at 2x and 5x the cost.)
SAMPLE_STEPS = 10

# Actions live in [0, 1] with mean ~0.5 and std ~0.15, while the noise is
# N(0, I): the flow starts centred with a spread of 1. So the chunks are centred
# and scaled to a comparable spread first, x = (a - 0.5) / ACTION_SCALE (std ~0.6,
# the two gaps ~1.3 apart), and mapped back and clipped to [0, 1] after sampling.
# Measured with the recipe on an earlier version of the task, share of samples at
# commit states landing in the wall: raw [0, 1] 17%; [-1, 1] 4%; this scale 3%.
ACTION_CENTRE = 0.5
ACTION_SCALE = 0.25


PairFn = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], tuple[torch.Tensor, torch.Tensor]]


def flow_pair(x0: torch.Tensor, x1: torch.Tensor, t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The point on the straight path from noise to data at time ``t``, and its velocity.

    ``x_t = (1 - t) * x0 + t * x1`` and ``v_target = x1 - x0`` (constant along the path).

    Args:
        x0: ``(B, 20)`` noise. x1: ``(B, 20)`` data (normalised chunks).
        t: ``(B, 1)`` times in [0, 1], broadcast over the chunk.

    Returns:
        ``(x_t, v_target)``, both ``(B, 20)``.
    """
    x_t = (1 - t) * x0 + t * x1  # (B, 20)
    return x_t, x1 - x0


def time_features(t: torch.Tensor, num_frequencies: int) -> torch.Tensor:
    """Sinusoidal features of ``t``: ``(B, 1) -> (B, 2 * num_frequencies)``.

    Frequencies are geometric from 1 to 100 rad per unit time, the usual time
    embedding of diffusion and flow models: the network gets smooth and sharp
    functions of ``t`` to condition on, rather than one raw number.
    """
    freqs = torch.exp(torch.linspace(0.0, math.log(100.0), num_frequencies, device=t.device))  # (F,)
    angles = t * freqs  # (B, F)
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=1)


class ResidualBlock(nn.Module):
    """``h + MLP(FiLM(LayerNorm(h)))``: the condition scales and shifts the features."""

    def __init__(self, hidden: int, cond: int):
        super().__init__()
        self.norm = nn.LayerNorm(hidden, elementwise_affine=False)
        self.film = nn.Linear(cond, 2 * hidden)
        self.mlp = nn.Sequential(nn.Linear(hidden, hidden), nn.SiLU(), nn.Linear(hidden, hidden))

    def forward(self, h: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        scale, shift = self.film(c).chunk(2, dim=1)  # (B, hidden) each
        return h + self.mlp(self.norm(h) * (1 + scale) + shift)


class FlowMatchingPolicy(nn.Module):
    """A conditional flow over 20-step chunks: ``(B, 4)`` states -> sampled ``(B, 20)`` chunks.

    The velocity network ``v_theta(x_t, t, s)`` embeds the state and the time
    (sinusoidal features) into a condition ``c``, lifts ``x_t`` to ``hidden``
    features and passes them through ``blocks`` residual blocks, each scaled and
    shifted by ``c`` (FiLM), then projects back to 20 numbers. FiLM lets the
    state and the time gate every layer, not only the first one: the same noisy
    chunk must move up at one state and down at another. With the defaults
    (width 96, 3 blocks) it has 128,756 parameters.

    ``forward(state)`` draws a sample: noise from the policy's own generator,
    ``steps`` Euler steps, mapped back to [0, 1] and clipped, so that
    :func:`flappy.evaluate.evaluate` runs it like any other policy.
    ``reseed(seed)`` restarts the generator (evaluate calls it with its seed),
    so the same seed gives the same samples.

    Args:
        state_dim: size of the observation (4).
        action_dim: length of the chunk (``ACTION_CHUNK`` = 20).
        hidden: width of the residual stream.
        blocks: number of residual blocks.
        num_frequencies: sinusoidal frequencies of the time features.
        steps: Euler steps per sample (``SAMPLE_STEPS``).
        seed: the initial seed of the sampling noise.
    """

    def __init__(
        self,
        state_dim: int = 4,
        action_dim: int = ACTION_CHUNK,
        hidden: int = 96,
        blocks: int = 3,
        num_frequencies: int = 16,
        steps: int = SAMPLE_STEPS,
        seed: int = 0,
    ):
        super().__init__()
        steps = arguments.positive_int("steps", steps)
        self.action_dim, self.steps, self.num_frequencies = action_dim, steps, num_frequencies
        cond = hidden
        self.embed = nn.Sequential(
            nn.Linear(state_dim + 2 * num_frequencies, cond), nn.SiLU(), nn.Linear(cond, cond), nn.SiLU()
        )
        self.lift = nn.Linear(action_dim, hidden)
        self.blocks = nn.ModuleList([ResidualBlock(hidden, cond) for _ in range(blocks)])
        self.out = nn.Sequential(nn.LayerNorm(hidden), nn.Linear(hidden, action_dim))
        self.generator = torch.Generator()
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        """Restart the sampling noise from ``seed``."""
        self.generator.manual_seed(int(seed))

    @staticmethod
    def normalise(actions: torch.Tensor) -> torch.Tensor:
        """Chunks in [0, 1] -> the flow's coordinates: ``(a - 0.5) / ACTION_SCALE``."""
        return (actions - ACTION_CENTRE) / ACTION_SCALE

    @staticmethod
    def denormalise(x: torch.Tensor) -> torch.Tensor:
        """The flow's coordinates -> targets ``x * ACTION_SCALE + 0.5``, clipped to [0, 1]."""
        return (x * ACTION_SCALE + ACTION_CENTRE).clamp(0.0, 1.0)

    def velocity(self, x_t: torch.Tensor, t: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """``v_theta(x_t, t, s)``: ``(B, 20)``, ``(B, 1)``, ``(B, 4)`` -> ``(B, 20)``."""
        c = self.embed(torch.cat([state, time_features(t, self.num_frequencies)], dim=1))  # (B, cond)
        h = self.lift(x_t)  # (B, hidden)
        for block in self.blocks:
            h = block(h, c)
        return self.out(h)  # (B, 20)

    def sample(
        self, state: torch.Tensor, steps: int | None = None, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """Integrate the flow from noise with Euler steps: ``(B, 4)`` -> ``(B, 20)`` in [0, 1].

        ``x_{k+1} = x_k + v_theta(x_k, k / K, s) / K`` for ``k = 0 .. K - 1``.

        Args:
            state: ``(B, 4)`` observations.
            steps: ``K``, the number of Euler steps (default ``self.steps``).
            generator: the noise's generator (default the policy's own).
        """
        steps = self.steps if steps is None else arguments.positive_int("steps", steps)
        if state.ndim != 2:
            raise ValueError(f"states must have shape (B, 4), got {tuple(state.shape)}")
        generator = self.generator if generator is None else generator
        x = torch.randn(len(state), self.action_dim, generator=generator).to(state)  # (B, 20) noise
        for k in range(steps):
            t = torch.full((len(state), 1), k / steps).to(state)
            x = x + self.velocity(x, t, state) / steps
        return self.denormalise(x)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.sample(state)  # (B, 4) -> (B, 20)


def flow_matching_loss(
    policy: FlowMatchingPolicy, s_batch: torch.Tensor, a_batch: torch.Tensor, pair: PairFn = flow_pair
) -> torch.Tensor:
    """Conditional flow matching with the linear path.

    ``L = E_{t, x0} || v_theta(x_t, t, s) - (x1 - x0) ||^2`` with ``x1`` the
    normalised expert chunk, ``x0 ~ N(0, I)``, ``t ~ U(0, 1)`` and
    ``x_t = (1 - t) x0 + t x1`` (:func:`flow_pair`), averaged over batch and chunk.
    The noise and times come from torch's global generator, which
    :func:`flappy.train.train` seeds.

    Args:
        s_batch: ``(B, 4)`` states. a_batch: ``(B, 20)`` expert chunks in [0, 1].
        pair: the function that makes ``(x_t, v_target)``; notebook 07 passes the student's.

    Returns:
        a scalar tensor with a gradient.
    """
    if not isinstance(policy, FlowMatchingPolicy):
        raise ValueError(f"flow_matching_loss trains a FlowMatchingPolicy (it needs its velocity field), got "
                         f"{type(policy).__name__}; a BCPolicy is trained with fb.mse_loss")
    x1 = policy.normalise(a_batch)  # (B, 20)
    x0 = torch.randn_like(x1)  # (B, 20)
    t = torch.rand(len(x1), 1, dtype=x1.dtype)  # (B, 1)
    x_t, v_target = pair(x0, x1, t)
    return nn.functional.mse_loss(policy.velocity(x_t, t, s_batch), v_target)
