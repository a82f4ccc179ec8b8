"""The probe of the MSE loss checker: a known linear policy and a batch with exactly known answers.

The checker hands the student's ``mse_loss`` a :class:`Probe` policy, a linear
map with exactly representable outputs that records what it is called with,
and a :class:`Case`'s batch, so that each value the loss returns can be matched
to one known mistake.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch import nn

from flappy.checks.result import Incorrect, call


class Probe(nn.Module):
    """``state @ weight + bias``; remembers every input it was called with, and how many calls went through
    ``policy(x)`` (``__call__``, which runs the hooks) rather than ``policy.forward(x)``."""

    def __init__(self, weight: torch.Tensor, bias: torch.Tensor):
        super().__init__()
        self.weight = nn.Parameter(weight.clone())  # (state_dim, chunk)
        self.bias = nn.Parameter(bias.clone())  # (chunk,)
        self.inputs: list[torch.Tensor] = []
        self.called = 0
        self.register_forward_pre_hook(self._count)

    def _count(self, module: nn.Module, args: tuple) -> None:
        self.called += 1

    @property
    def forward_called_directly(self) -> bool:
        return len(self.inputs) > self.called

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        self.inputs.append(state)
        return state @ self.weight + self.bias  # (B, chunk)


class Case:
    """A batch on a grid of eighths: predictions, targets and squared errors are exact in float32.

    Like a Sigmoid policy's, every prediction lies inside (0, 1), so a loss that
    clamps the prediction to [0, 1] first computes the same thing; every target
    lies in [0, 1].
    """

    def __init__(self, batch: int, state_dim: int, chunk: int, seed: int, wide: bool = False):
        """``wide``: predictions in [1, 3), so that some errors exceed 1 (where Huber is not half the MSE)."""
        rng = np.random.default_rng(seed)
        self.s = torch.tensor(rng.integers(0, 2, (batch, state_dim)), dtype=torch.float32)  # (B, S) 0 or 1
        self.w = torch.tensor(rng.integers(0, 6 // state_dim + 1, (state_dim, chunk)) / 8, dtype=torch.float32)
        self.b = torch.tensor(rng.integers(1, 3, chunk) / 8 + 1.5 * wide, dtype=torch.float32)  # (C,)
        self.a = torch.tensor(rng.integers(0, 9, (batch, chunk)) / 8, dtype=torch.float32)  # (B, C)
        self.p = (self.s @ self.w + self.b).double()  # (B, C)
        self.d = self.p - self.a.double()  # (B, C)
        self.mse = float(self.d.pow(2).mean())
        self.where = f"For a batch of {batch} states and chunks of length {chunk},"

    def run(self, fn: Callable[..., Any]) -> tuple[Any, Probe, bool]:
        """Call ``fn(probe, s, a)``: its result, the probe, and whether torch warned of broadcasting."""
        probe = self.probe = Probe(self.w, self.b)  # kept, to tell what an answer that raised did
        s, a = self.s.clone(), self.a.clone()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            loss = call(fn, probe, s, a, what="`mse_loss(policy, s_batch, a_batch)`")
        for name, given, kept in (("a_batch", a, self.a), ("s_batch", s, self.s)):
            if given.shape != kept.shape or not torch.equal(given.detach(), kept):
                raise Incorrect(
                    f"{self.where} your loss changes `{name}` in place (`{name}.sub_(...)`, `{name} -= ...`): "
                    "the training loop still needs that batch, and the next epoch would train on the damaged "
                    "copy. Compute new tensors, `policy(s_batch) - a_batch`, and leave the arguments as they are."
                )
        return loss, probe, any("broadcast" in str(w.message) for w in caught)
