"""Losses: how far a policy's prediction is from the expert's chunk.

Introduced in notebook 04. Every loss has the signature
``loss_fn(policy, s_batch, a_batch) -> scalar tensor``, so one training loop
(:func:`flappy.train.train`) serves them all; notebook 06's flow-matching
loss lives with the rest of flow matching, in :mod:`flappy.flow`.
"""

from __future__ import annotations

import torch
from torch import nn


def mse_loss(policy: nn.Module, s_batch: torch.Tensor, a_batch: torch.Tensor) -> torch.Tensor:
    """Mean squared error between predicted and expert chunks.

    ``L = 1 / (B * T) * sum_i sum_k (pi(s_i)[k] - a_i[k])^2``, averaged over the
    batch and the chunk. Its minimiser at a state is the conditional mean
    ``E[a | s]`` of the expert's chunks there.

    Args:
        s_batch: ``(B, 4)`` states. a_batch: ``(B, 20)`` expert chunks.

    Returns:
        a scalar tensor with a gradient.
    """
    if not isinstance(s_batch, torch.Tensor) or not isinstance(a_batch, torch.Tensor):
        raise ValueError(f"mse_loss takes torch tensors s_batch (B, 4) and a_batch (B, 20), got "
                         f"{type(s_batch).__name__} and {type(a_batch).__name__}: wrap numpy arrays with "
                         "torch.as_tensor(x, dtype=torch.float32)")
    predicted = policy(s_batch)  # (B, 20)
    if predicted.shape != a_batch.shape:
        raise ValueError(f"the policy predicted shape {tuple(predicted.shape)} for expert chunks of shape "
                         f"{tuple(a_batch.shape)}; they must match, (B, 20) each")
    return nn.functional.mse_loss(predicted, a_batch)
