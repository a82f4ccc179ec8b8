"""Checker of the flow-matching pair exercise: a point on the straight path and its velocity.

``flow_pair(x0, x1, t) -> (x_t, v_target)`` with ``x_t = (1 - t) * x0 + t * x1``
and ``v_target = x1 - x0``: ``x0`` is noise, ``x1`` an expert chunk, both
``(B, 20)``, and ``t`` is ``(B, 1)`` so that it scales each row.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from flappy.checks.result import Incorrect, StudentRaised, call, checker, kind, shape_of
from flappy.chunking import ACTION_CHUNK

_T = torch.tensor([[0.0], [0.25], [0.5], [1.0]])  # (4, 1): the ends of the path and two points on it


def _inputs() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    generator = torch.Generator().manual_seed(21)
    x0 = torch.randn(4, ACTION_CHUNK, generator=generator)  # (4, 20) noise
    x1 = torch.rand(4, ACTION_CHUNK, generator=generator)  # (4, 20) targets in (0, 1), like expert chunks
    return x0, x1, _T.clone()


def _same(a: torch.Tensor, b: torch.Tensor) -> bool:
    return a.shape == b.shape and torch.allclose(a.double(), b.double(), rtol=1e-4, atol=1e-5)


def _as_pair(result: Any) -> tuple[torch.Tensor, torch.Tensor]:
    if result is None:
        raise Incorrect("`flow_pair` returned `None`: did you forget the `return`?")
    if isinstance(result, torch.Tensor):
        raise Incorrect(
            f"`flow_pair` returned one tensor of shape {shape_of(result)}; return the pair `(x_t, v_target)`."
        )
    if not isinstance(result, (tuple, list)) or len(result) != 2:
        size = f" of {len(result)} items" if isinstance(result, (tuple, list)) else ""
        raise Incorrect(f"`flow_pair` returned {kind(result)}{size}; return the pair `(x_t, v_target)`.")
    pair = []
    for name, value in zip(("x_t", "v_target"), result):
        if isinstance(value, np.ndarray):
            raise Incorrect(
                f"Your `{name}` is a numpy array; keep it a torch tensor, computed from the inputs."
            )
        if not isinstance(value, torch.Tensor):
            raise Incorrect(f"Your `{name}` is {kind(value)}, not a tensor.")
        pair.append(value.detach())
    return pair[0], pair[1]


_BROADCAST = (
    "`t` has shape `(B, 1)` so that it multiplies every step of a row's chunk: leave it that shape (no "
    "`squeeze`, `flatten` or `unsqueeze`) and multiply it directly with `x0` and `x1`."
)


@checker("flow_pair", "flow_pair")
def check_flow_pair(fn: Any) -> str:
    """Check the student's ``flow_pair(x0, x1, t) -> (x_t, v_target)`` of conditional flow matching."""
    if not callable(fn) or isinstance(fn, type):
        raise Incorrect(f"Pass your function itself, `check_flow_pair(flow_pair)`; got {kind(fn)}.")
    x0, x1, t = _inputs()
    given = [x0.clone(), x1.clone(), t.clone()]
    try:
        result = call(fn, *given, what="`flow_pair(x0, x1, t)` with `x0, x1` of shape (4, 20) and `t` (4, 1)")
    except StudentRaised as err:
        if isinstance(err.error, RuntimeError) and "size of tensor" in str(err.error):
            raise Incorrect(f"{err.describe()} {_BROADCAST}") from None
        raise
    if not all(torch.equal(a, b) for a, b in zip(given, (x0, x1, t))):
        raise Incorrect(
            "`flow_pair` changes its inputs in place; compute new tensors and leave `x0`, `x1`, `t` as they "
            "are."
        )
    x_t, v = _as_pair(result)
    right_x, right_v = (1 - t) * x0 + t * x1, x1 - x0  # (4, 20) each
    if _same(x_t, right_v) and _same(v, right_x):
        raise Incorrect(
            "`flow_pair` returns `(v_target, x_t)`, the wrong order: return `x_t` first, then `v_target`."
        )
    for name, value in (("x_t", x_t), ("v_target", v)):
        if value.shape != right_x.shape:
            raise Incorrect(f"Your `{name}` has shape {shape_of(value)}; expected (4, 20). {_BROADCAST}")
    if not _same(x_t, right_x):
        if not bool(torch.isfinite(x_t).all()):
            raise Incorrect(
                "Your `x_t` is infinite or NaN for some t in [0, 1]: it divides by something that is 0 there. "
                "The point on the path is `(1 - t) x0 + t x1`, with no division."
            )
        row = "At t = 0 your `x_t` should be the noise `x0`"
        if _same(x_t, t * x0 + (1 - t) * x1):
            raise Incorrect(
                f"{row}, but it is the data `x1`: the roles of `x0` and `x1` are swapped. The path starts at "
                "the noise (t = 0) and ends at the expert's chunk (t = 1): `x_t = (1 - t) x0 + t x1`."
            )
        if _same(x_t, (x0 + x1).expand_as(x_t) / 2):
            raise Incorrect("Your `x_t` is the midpoint `(x0 + x1) / 2` for every `t`: it ignores `t`.")
        bad = int(np.argmax([not _same(x_t[i], right_x[i]) for i in range(len(t))]))
        raise Incorrect(
            f"For t = {float(t[bad]):g} your `x_t` differs from `(1 - t) * x0 + t * x1`; it must be the "
            "point a fraction t of the way along the straight line from `x0` (t = 0) to `x1` (t = 1)."
        )
    if not _same(v, right_v):
        finite = torch.isfinite(v).all(dim=1)  # (4,)
        if not bool(finite.all()):
            bad = ", ".join(f"{float(t[i]):g}" for i in range(len(t)) if not finite[i])
            ok = all(_same(v[i], right_v[i]) for i in range(len(t)) if finite[i])
            same = (
                " For every other t it equals `x1 - x0`: rewrite it without the division, as that constant."
                if ok and bool(finite.any())
                else ""
            )
            raise Incorrect(
                f"Your `v_target` is infinite or NaN at t = {bad}: it divides by something that is 0 there, "
                f"such as `1 - t` at t = 1 (t is drawn from [0, 1], so that end does occur).{same} The velocity "
                "is the derivative of `x_t` with respect to `t`, finite everywhere."
            )
        if _same(v, x0 - x1):
            raise Incorrect(
                "Your `v_target` is `x0 - x1`, the wrong sign: the velocity points from the noise towards "
                "the data, `x1 - x0`, the derivative of `x_t` with respect to `t`."
            )
        if _same(v, x1):
            raise Incorrect(
                "Your `v_target` is the data `x1` itself, not a velocity. The network learns the direction "
                "of the path: the derivative of `x_t` with respect to `t`."
            )
        if _same(v, x0):
            raise Incorrect(
                "Your `v_target` is the noise `x0`; it must be the derivative of `x_t` with respect to `t`."
            )
        if _same(v, x1 - right_x):
            raise Incorrect(
                "Your `v_target` is `x1 - x_t`, which shrinks to 0 as t goes to 1. On a straight path the "
                "velocity is the same at every t: the derivative of `x_t` with respect to `t`."
            )
        if _same(v, t * (x1 - x0)):
            raise Incorrect(
                "Your `v_target` is scaled by `t`, so it changes along the path. A straight path is "
                "travelled at one constant velocity: the derivative of `x_t` with respect to `t` does not "
                "contain `t`."
            )
        raise Incorrect(
            "Your `v_target` is not the derivative of `x_t = (1 - t) x0 + t x1` with respect to `t`; on this "
            "straight path it is the same for every t."
        )
    return (
        "`x_t` moves in a straight line from the noise `x0` at t = 0 to the data `x1` at t = 1, at velocity "
        "`x1 - x0`."
    )
