"""Backpropagation through ``BCPolicy`` and the MSE loss, written out by hand.

Used by :func:`flappy.train.train` (notebook 04) when it trains the series'
own ``BCPolicy`` with ``mse_loss``: the lecturer's retrain. For a net this
small, autograd's bookkeeping costs about as much as the arithmetic, so the
gradient is computed here with the same ATen kernels autograd calls, in the
same order. The result is bitwise what ``loss.backward()`` gives
(``tests/test_train_fast_path.py`` holds the two equal over whole trainings), so no number
in the series depends on which path ran.

The chain rule, layer by layer, for ``y = sigmoid(W3 relu(W2 relu(W1 s + b1) + b2) + b3)``
and ``L = mean((y - a)^2)`` over the ``B x T`` entries::

    dL/dy  = 2 (y - a) / (B T)
    dL/dz3 = dL/dy * y (1 - y)                      # through the Sigmoid
    dL/dW3 = dz3^T h2,      dL/db3 = sum_i dz3
    dL/dz2 = (dz3 W3) * [h2 > 0]                    # through the ReLU
    dL/dW2 = dz2^T h1,      dL/db2 = sum_i dz2
    dL/dz1 = (dz2 W2) * [h1 > 0]
    dL/dW1 = dz1^T s,       dL/db1 = sum_i dz1

Any other policy or loss (a student's own ``BCPolicy``, the flow-matching
loss) goes through autograd as usual.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import nn
from torch.nn import functional as F

from flappy.losses import mse_loss
from flappy.policies import BCPolicy

_ATEN = torch.ops.aten
_MEAN = 1  # ATen's code for reduction="mean"
_LAYOUT = (nn.Linear, nn.ReLU, nn.Linear, nn.ReLU, nn.Linear, nn.Sigmoid)

GradientFn = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


# The methods the hand-written pass stands in for, as torch defines them: a
# patched class (nn.Linear.forward = ...) no longer has them.
_STOCK_METHODS = {cls: cls.forward for cls in set(_LAYOUT) | {nn.Sequential}}
_STOCK_METHODS[BCPolicy] = BCPolicy.forward


def _customised(module: nn.Module) -> bool:
    """Whether ``module`` runs anything but its class's stock forward: hooks or a patched ``forward``."""
    return bool(
        module._forward_hooks
        or module._forward_pre_hooks
        or module._backward_hooks
        or getattr(module, "_backward_pre_hooks", None)
        or "forward" in module.__dict__
        or type(module).forward is not _STOCK_METHODS.get(type(module))
    )


def _global_hooks() -> bool:
    module = nn.modules.module
    names = ("_global_forward_pre_hooks", "_global_forward_hooks", "_global_backward_pre_hooks",
             "_global_backward_hooks")
    return any(getattr(module, name, None) for name in names)


def _parameter_hooks(p: torch.Tensor) -> bool:
    return bool(getattr(p, "_backward_hooks", None) or getattr(p, "_post_accumulate_grad_hooks", None))


def applies(policy: nn.Module, loss_fn: Callable) -> bool:
    """Whether ``policy`` and ``loss_fn`` are exactly the series' BCPolicy and mse_loss, as torch defines them.

    Anything else goes through autograd: subclasses, other layers, module or
    parameter hooks (global ones too), a patched ``forward`` (on the policy, a
    layer or a layer's class), frozen, shared or non-float32 parameters, hidden
    layers of width 1 (where autograd's bias gradient takes another kernel),
    and calls under ``torch.no_grad()`` (which autograd refuses, as it should).
    """
    if loss_fn is not mse_loss or type(policy) is not BCPolicy or not torch.is_grad_enabled():
        return False
    net = getattr(policy, "net", None)
    if type(net) is not nn.Sequential or tuple(type(m) for m in net) != _LAYOUT:
        return False
    if any(_customised(m) for m in policy.modules()) or _global_hooks():
        return False
    params = list(policy.parameters())
    linears = [m for m in net if isinstance(m, nn.Linear)]
    return (
        len(params) == 6  # fewer when two layers share a weight
        and all(m.bias is not None for m in linears)
        and all(m.out_features > 1 for m in linears[:2])
        and all(p.requires_grad and p.dtype == torch.float32 and p.device.type == "cpu" for p in params)
        and not any(_parameter_hooks(p) for p in params)
    )


def bc_mse_gradients(policy: BCPolicy) -> GradientFn:
    """A function ``(s (B, 4), a (B, T)) -> loss`` that fills every ``p.grad`` of ``policy``.

    The returned loss is detached: the scalar MSE of the batch, as ``mse_loss`` gives it.
    """
    first, _, second, _, third, _ = policy.net
    w1, b1, w2, b2, w3, b3 = first.weight, first.bias, second.weight, second.bias, third.weight, third.bias
    for p in (w1, b1, w2, b2, w3, b3):
        p.grad = torch.zeros_like(p)  # written in place every step below
    one = torch.ones((), dtype=torch.float32)  # dL/dL, as backward() seeds it

    def gradients(s: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            h1 = torch.relu(F.linear(s, w1, b1))  # forward, as BCPolicy.forward computes it
            h2 = torch.relu(F.linear(h1, w2, b2))
            y = torch.sigmoid(F.linear(h2, w3, b3))
            loss = F.mse_loss(y, a)
            dz3 = _ATEN.sigmoid_backward(_ATEN.mse_loss_backward(one, y, a, _MEAN), y)
            torch.mm(dz3.t(), h2, out=w3.grad)
            torch.sum(dz3, 0, out=b3.grad)
            dz2 = _ATEN.threshold_backward(dz3.mm(w3), h2, 0)
            torch.mm(dz2.t(), h1, out=w2.grad)
            torch.sum(dz2, 0, out=b2.grad)
            dz1 = _ATEN.threshold_backward(dz2.mm(w2), h1, 0)
            torch.mm(dz1.t(), s, out=w1.grad)
            torch.sum(dz1, 0, out=b1.grad)
        return loss

    return gradients
