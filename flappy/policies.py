"""Policies: networks that map a state to a chunk of future targets.

Introduced in notebook 04. :class:`BCPolicy` is the reference answer of that
notebook's exercises.
"""

from __future__ import annotations

import torch
from torch import nn

from flappy.chunking import ACTION_CHUNK


class BCPolicy(nn.Module):
    """The behavior-cloning MLP: ``(B, 4)`` states -> ``(B, 20)`` target chunks.

    ``Linear(4, 256) -> ReLU -> Linear(256, 256) -> ReLU -> Linear(256, 20) -> Sigmoid``.
    The Sigmoid keeps every predicted target in (0, 1), the action range.

    Args:
        state_dim: size of the observation (4).
        action_dim: length of the predicted chunk (``ACTION_CHUNK`` = 20).
        hidden: width of the two hidden layers.
    """

    def __init__(self, state_dim: int = 4, action_dim: int = ACTION_CHUNK, hidden: int = 256):
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(state_dim, hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, action_dim),
            nn.Sigmoid(),
        )

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.net(state)  # (B, 4) -> (B, 20)
