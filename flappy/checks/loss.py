"""Checker of the MSE loss exercise, 5.1 (notebook 05): ``mse_loss(policy, s_batch, a_batch)``.

The right loss is ``mean_{i,k} (policy(s)[i, k] - a[i, k])^2``, a scalar tensor
with a gradient. The checker hands the student's function a probe policy
(:mod:`flappy.checks.loss_probe`), so each value it returns can be matched to
one known mistake.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from flappy.checks.loss_probe import Case, Probe
from flappy.checks.result import Incorrect, StudentRaised, call, checker, kind, shape_of
from flappy.policies import BCPolicy

_MEAN = "the mean of the squared errors over the batch and the chunk"


_NOT_ON_STATES = (
    "Your loss calls `policy` on something other than `s_batch`. The policy predicts a chunk from a state: "
    "`policy(s_batch)`, then compare that prediction with `a_batch`."
)


def _called_on_states(probe: Probe, case: Case) -> bool:
    return any(x.shape == case.s.shape and torch.equal(x.detach().float(), case.s) for x in probe.inputs)


_FIXED_CHUNK = (
    "divides by a fixed chunk length of 20. The loss must work for any batch and chunk size: let `.mean()` "
    "count the elements"
)


def _mistakes(case: Case) -> list[tuple[float, str]]:
    d, (batch, chunk) = case.d, case.d.shape
    grid = (
        (case.p[:, None, :] - case.a.double()[None, :, :]).pow(2).mean()
    )  # every prediction vs every target
    fixed = [] if chunk == 20 else [(float(d.pow(2).sum() / (batch * 20)), _FIXED_CHUNK)]
    fixed.append((
        float(d.pow(2).sum() / case.s.numel()),
        f"divides the summed squared errors by the number of values in the states, `s_batch.numel()` = "
        f"{case.s.numel()} ({batch} states x {case.s.shape[1]} numbers), instead of the number of errors, "
        f"`a_batch.numel()` = {batch * chunk}. Let `.mean()` count the squared errors themselves",
    ))
    huber = float(torch.where(d.abs() < 1, 0.5 * d.pow(2), d.abs() - 0.5).mean())
    return fixed + [
        (
            float(d.pow(2).sum()),
            "sums the squared errors instead of averaging them. A sum grows with the batch size and the "
            "chunk length, which silently changes the step size of training; use `.mean()`",
        ),
        (
            float(d.pow(2).sum(1).mean()),
            f"sums over the chunk and averages over the batch only, so it is {chunk} times the mean. Average "
            "over both the batch and the chunk",
        ),
        (
            float(d.pow(2).mean(1).sum()),
            f"averages over the chunk but sums over the batch, so it is {batch} times the mean. Average over "
            "both",
        ),
        (
            float(d.abs().mean()),
            "averages absolute errors (L1) instead of squared errors. L1's minimiser is the median, not the "
            "mean that MSE teaches; square the difference",
        ),
        (
            float(d.pow(2).mean().sqrt()),
            "takes the square root (RMSE). The minimiser is the same but the gradient is not: the notes' "
            "loss is the mean of the squared errors, with no root",
        ),
        (float(d.pow(2).mean() / 2), "is half the mean squared error; drop the factor 1/2"),
        (
            huber,
            "is a Huber (smooth L1) loss, squared only for small errors and absolute for large ones. Its "
            "minimiser is not the mean; use the plain squared error",
        ),
        *[
            (
                float(sign * d.mean()),
                "does not square the errors, so positive and negative ones cancel out; square `(prediction - "
                "target)` before averaging",
            )
            for sign in (1, -1)
        ],
        (
            float(d.mean().pow(2)),
            "squares the mean error instead of averaging the squared errors: errors of opposite signs cancel "
            "before the square. Square first, then average",
        ),
        (
            float(grid),
            "compares every prediction with every target: inside your function the two have different shapes "
            "(for example `(B, 1, T)` against `(B, T)`, or a `squeeze` that turns `(B, 1)` into `(B,)`), and "
            "torch silently broadcasts them into a `(B, B, T)` grid. Keep prediction and target the same "
            "shape",
        ),
    ]


def _huber_not_half(fn: Callable[..., Any] | None) -> bool:
    """Whether ``fn``, half the MSE on errors below 1, is a Huber loss: it is where errors exceed 1."""
    wide = Case(batch=5, state_dim=4, chunk=20, seed=14, wide=True)
    try:
        value = float(torch.as_tensor(wide.run(fn)[0]).detach().double())
    except Exception:
        return False
    d = wide.d
    huber = float(torch.where(d.abs() < 1, 0.5 * d.pow(2), d.abs() - 0.5).mean())
    return bool(np.isclose(value, huber, rtol=1e-4, atol=1e-7))


def _check_value(
    loss: Any, probe: Probe, warned: bool, case: Case, fn: Callable[..., Any] | None = None
) -> torch.Tensor:
    where = case.where
    if loss is None:
        raise Incorrect(f"{where} your loss returned `None`: did you forget the `return`?")
    if isinstance(loss, (np.ndarray, np.generic)):
        raise Incorrect(
            f"{where} your loss returned a numpy value (`{type(loss).__name__}`), not a tensor: `.numpy()` (after "
            "`.detach()`) or an `np.` function leaves torch, and numpy has no gradients, so `loss.backward()` "
            "cannot train the policy. Compute the loss with torch operations and return the tensor."
        )
    if isinstance(loss, (bool, float, int)):
        raise Incorrect(
            f"{where} your loss returned a Python {type(loss).__name__}, not a tensor. `.item()` or "
            "`float()` throws the gradient away, so `loss.backward()` cannot train the policy; return the "
            "tensor itself."
        )
    if not isinstance(loss, torch.Tensor):
        raise Incorrect(f"{where} your loss returned {kind(loss)}; it must return one scalar tensor.")
    batch, chunk = case.d.shape
    if loss.ndim != 0:
        said = (
            f"{where} your loss has shape {shape_of(loss)}; a loss is one number, a scalar tensor of shape ()"
        )
        if tuple(loss.shape) == (batch, chunk):
            raise Incorrect(
                f"{said}. It is not reduced (`reduction='none'`): average the squared errors with `.mean()`."
            )
        if tuple(loss.shape) == (batch,):
            raise Incorrect(f"{said}. It averages over the chunk only; average over the batch too.")
        if tuple(loss.shape) == (chunk,):
            raise Incorrect(f"{said}. It averages over the batch only; average over the chunk too.")
        raise Incorrect(f"{said}. Reduce it with `.mean()` over every dimension, without `keepdim`.")
    if not probe.inputs:
        raise Incorrect(
            f"{where} your loss never calls `policy`: it compares things that do not depend on the network, "
            "so training cannot change it. Predict with `policy(s_batch)` and compare that with `a_batch`."
        )
    if not _called_on_states(probe, case):
        raise Incorrect(f"{where} {_NOT_ON_STATES[0].lower()}{_NOT_ON_STATES[1:]}")
    if warned:
        raise Incorrect(
            f"{where} torch warned that your prediction and target have different shapes and were broadcast: "
            "the loss then compares every prediction with every target. Keep both the same shape, `(B, T)`."
        )
    value = float(loss.detach())
    if not np.isclose(value, case.mse, rtol=1e-4, atol=1e-7):
        for wrong, why in _mistakes(case):
            if not np.isclose(value, wrong, rtol=1e-4, atol=1e-7):
                continue
            if why.startswith("is half") and fn is not None and _huber_not_half(fn):
                continue  # every error here is below 1, where a Huber loss is half the MSE
            raise Incorrect(f"{where} your loss is {value:.4f} while {_MEAN} is {case.mse:.4f}: it {why}.")
        raise Incorrect(f"{where} your loss is {value:.4f}; {_MEAN} is {case.mse:.4f}.")
    return loss


def _check_gradient(loss: torch.Tensor, probe: Probe, case: Case) -> None:
    where = case.where
    if not loss.requires_grad or loss.grad_fn is None:
        raise Incorrect(
            f"{where} your loss has the right value but no gradient: it is detached from the policy "
            "(`.detach()`, `torch.no_grad()`, `torch.tensor(...)` or a numpy round trip). `loss.backward()` "
            "could not train anything; compute it from `policy(s_batch)` with torch operations only."
        )
    if probe.weight.grad is not None:
        raise Incorrect(
            f"{where} your loss calls `.backward()` itself. Return the loss; the training loop calls "
            "`backward()` once per step, after clearing the old gradients."
        )
    call(loss.backward, what="`loss.backward()`")
    if probe.weight.grad is None:
        raise Incorrect(
            f"{where} no gradient reaches the policy's parameters: the loss is computed from a copy of "
            "`policy(s_batch)` that is cut from the graph. Use the prediction itself."
        )
    batch, chunk = case.d.shape
    grad_w = 2 / (batch * chunk) * case.s.double().T @ case.d  # (S, C)
    if not torch.allclose(probe.weight.grad.double(), grad_w, rtol=1e-4, atol=1e-6):
        raise Incorrect(
            f"{where} your loss has the right value but the wrong gradient with respect to the policy's "
            "weights: part of it is cut from the graph or computed from a modified prediction. Compute it "
            "from `policy(s_batch)` directly."
        )


def _compares(fn: Callable[..., Any]) -> str | None:
    """Which wrong pair ``fn`` compares, found where the state and chunk sizes happen to agree."""
    case = Case(batch=5, state_dim=3, chunk=3, seed=13)
    try:
        loss, _, _ = case.run(fn)
        value = float(torch.as_tensor(loss).detach().double())
    except Exception:
        return None
    s, a = case.s.double(), case.a.double()
    if np.isclose(value, float((s - a).pow(2).mean()), rtol=1e-4):
        return _STATES_VS_ACTIONS
    if np.isclose(value, float((case.p - s).pow(2).mean()), rtol=1e-4):
        return _PREDICTION_VS_STATES
    return None


_PREDICTION_VS_STATES = (
    "Your loss compares the policy's prediction with the states. The prediction is a chunk of targets; "
    "compare it with the expert's chunk `a_batch`."
)
_LOSS_CLASS = (
    "`nn.MSELoss` is a class: build the loss first, `nn.MSELoss()`, then call it on the prediction and the "
    "target."
)
_STATES_VS_ACTIONS = (
    "Your loss compares the states with the actions, as if the state were a prediction. They are different "
    "things (4 numbers describing the bird vs 20 targets); compare the policy's prediction `policy(s_batch)` "
    "with the expert's `a_batch`."
)


_IN_PLACE = (
    "changes the policy's prediction in place (`prediction -= a_batch`, `.sub_(...)`, `prediction[...] = "
    "...`): `BCPolicy` ends with a Sigmoid, whose gradient is computed from its output, so once that output "
    "is overwritten `loss.backward()` raises, and `fb.train` would stop at its first step. Compute a new "
    "tensor instead: `diff = policy(s_batch) - a_batch`"
)


def _check_with_the_lessons_policy(fn: Callable[..., Any]) -> None:
    """The lesson trains a ``BCPolicy``: the loss must give its MSE, and ``backward()`` must run through it."""
    generator = torch.Generator().manual_seed(15)
    s = torch.randn(6, 4, generator=generator)  # (6, 4)
    a = torch.rand(6, 20, generator=generator)  # (6, 20)
    policy = BCPolicy(hidden=16)
    where = "With the lesson's `BCPolicy` (a Sigmoid at the end) and a batch of 6 states,"
    loss = call(fn, policy, s.clone(), a.clone(), what="`mse_loss(BCPolicy(), s_batch, a_batch)`")
    with torch.no_grad():
        expected = float(torch.nn.functional.mse_loss(policy(s), a))
    if not isinstance(loss, torch.Tensor) or loss.ndim != 0:
        raise Incorrect(f"{where} your loss returned {kind(loss)} of shape {shape_of(loss)}; expected one "
                        "scalar tensor.")
    value = float(loss.detach())
    if not np.isclose(value, expected, rtol=1e-4, atol=1e-7):
        raise Incorrect(f"{where} your loss is {value:.4f}; {_MEAN} is {expected:.4f}.")
    policy.zero_grad(set_to_none=True)
    try:
        call(loss.backward, what="`loss.backward()`")
    except StudentRaised as err:
        if "inplace" in err.text or "in-place" in err.text:
            raise Incorrect(f"{where} {err.describe()} Your loss {_IN_PLACE}.") from None
        raise
    if any(p.grad is None for p in policy.parameters()):
        raise Incorrect(f"{where} `loss.backward()` leaves some of the policy's layers without a gradient: "
                        "compute the loss from `policy(s_batch)` itself.")


@checker("mse_loss", "mse_loss")
def check_mse_loss(fn: Any) -> str:
    """Check the student's ``mse_loss(policy, s_batch, a_batch) -> scalar tensor``."""
    if not callable(fn) or isinstance(fn, type):
        raise Incorrect(f"Pass your function itself, `check_mse_loss(mse_loss)`; got {kind(fn)}.")
    main = Case(batch=6, state_dim=4, chunk=20, seed=11)  # 24 state values, 20 steps, 120 errors: all apart
    try:
        loss, probe, warned = main.run(fn)
    except StudentRaised as err:
        why = _compares(fn)
        if why is None and main.probe.inputs and not _called_on_states(main.probe, main):
            why = _NOT_ON_STATES
        if why is None and "Boolean value of Tensor" in err.text:
            why = _LOSS_CLASS
        if why is None and isinstance(err.error, AttributeError) and "Probe" in err.text:
            why = (
                "Your loss reaches into an attribute of one particular policy class. Call the policy itself, "
                "`policy(s_batch)`, so that the loss works for every policy."
            )
        if why is not None:
            raise Incorrect(f"{err.describe()} {why}") from None
        raise
    if _compares(fn) == _STATES_VS_ACTIONS:
        raise Incorrect(_STATES_VS_ACTIONS)
    _check_gradient(_check_value(loss, probe, warned, main, fn), probe, main)
    direct = probe.forward_called_directly
    single = Case(batch=6, state_dim=4, chunk=1, seed=12)  # (B, 1) shapes: where a stray squeeze broadcasts
    loss, probe, warned = single.run(fn)
    _check_gradient(_check_value(loss, probe, warned, single), probe, single)
    _check_with_the_lessons_policy(fn)
    note = (
        " One thing to know: your loss calls `policy.forward(s_batch)` directly. Call the module itself, "
        "`policy(s_batch)`: the call runs PyTorch's bookkeeping (hooks) around `forward`, which calling "
        "`forward` skips (the policy network's notebook)."
        if direct or probe.forward_called_directly
        else ""
    )
    return f"It is {_MEAN}, a scalar tensor whose gradient trains the policy.{note}"
