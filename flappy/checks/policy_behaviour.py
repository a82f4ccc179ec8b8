"""The behaviour probes of the BC policy checker: what the network computes, on weights the checker drew.

The output layer and every hidden junction are named from the values flowing
through the Linear layers (:mod:`flappy.checks.policy_trace`). Where that trace
is not a plain chain (layers built by hand with ``F.linear``, a layer used
twice), the range of the outputs on far-apart states says what the last
activation is. Then: the chunk depends on the state and on that state alone,
the network is not linear, and gradients reach every parameter.
"""

from __future__ import annotations

import torch
from torch import nn

from flappy.checks.policy_build import LAYERS, forward, states
from flappy.checks.policy_trace import SATURATING, junctions, trace
from flappy.checks.result import Incorrect, call, shape_of

_ORDINAL = ("first", "second", "third", "fourth", "fifth", "sixth")
_SMOOTH = "end with a Sigmoid, which maps any number into (0, 1) and has a gradient everywhere"
_OUTPUT = {
    "ReLU": "are never negative but unbounded above: a ReLU at the end instead of a Sigmoid. The targets are "
    "in (0, 1): the last activation must be a Sigmoid",
    "Tanh": "go below 0 (between -1 and 1): a Tanh at the end. The targets are in (0, 1): " + _SMOOTH,
    "Softmax": "sum to 1 over each chunk: a Softmax. It makes the 20 targets compete, so they cannot all be "
    "high; use a Sigmoid, which squashes each target on its own",
    "Softmax over the batch": "sum to 1 over the batch: a Softmax across states. Use a Sigmoid per target",
    "Hardsigmoid": "are a `Hardsigmoid` of the last Linear: it is clamped to exactly 0 and 1 outside (-3, 3), "
    "where its gradient is zero, so training can never move those targets back; " + _SMOOTH,
    "clamp": "are the last Linear clamped to [0, 1]: where it is clamped the gradient is zero, so training "
    "can never move those targets back; " + _SMOOTH,
    "Hardtanh": "are a `Hardtanh` of the last Linear: clamped to [-1, 1], below 0 for some states and with "
    "zero gradient where clamped; " + _SMOOTH,
    "Sigmoid twice": "never leave (0.5, 0.73): a Sigmoid applied twice. Apply it once, at the end",
    "ReLU then Sigmoid": "never go below 0.5: a ReLU right before the Sigmoid clips its input at 0. Put the "
    "Sigmoid directly after the last Linear",
    "nothing": "are the last Linear's output itself, unbounded (below 0 and above 1): no Sigmoid at the end. "
    "A target outside (0, 1) is an impossible action; end `forward` with a Sigmoid",
}


def check_structure(policy: nn.Module) -> list[str] | None:
    """Judge each junction between layers; return the hidden activations' names, or None if untraceable."""
    batch = torch.cat([states(48, 6, scale=2.0), states(16, 7, scale=50.0)])  # small and large activations
    result: list[torch.Tensor] = []
    calls, layers = trace(policy, lambda: result.append(forward(policy, batch, "`forward`")))
    found = junctions(calls, layers, result[0]) if result else None
    if found is None:
        return None
    *hidden, output = found
    output = "nothing" if output == "scaling" else output
    if output in _OUTPUT:
        raise Incorrect(f"On 64 states your policy's outputs {_OUTPUT[output]}.")
    for k, name in enumerate(hidden):
        where = f"between your {_ORDINAL[k]} and {_ORDINAL[k + 1]} Linear layers"
        if name in ("nothing", "scaling"):
            how = "unchanged" if name == "nothing" else "only scaled and shifted per feature (no activation)"
            raise Incorrect(
                f"There is no activation {where}: the input of the {_ORDINAL[k + 1]} is the output of the "
                f"{_ORDINAL[k]}, {how}. Two Linears in a row collapse into one, so your "
                f"network has one hidden layer fewer than it looks. Put a ReLU after each hidden Linear: {LAYERS}."
            )
        if name in SATURATING:
            raise Incorrect(
                f"{where[0].upper()}{where[1:]} sits a {name}, which saturates: for large inputs its slope is "
                "close to 0, so the gradient fades on its way to the first layers and training stalls. The "
                f"hidden layers use ReLU; keep the Sigmoid for the output: {LAYERS}."
            )
    return [name or "" for name in hidden]


def check_range(policy: nn.Module) -> None:
    out = forward(policy, states(64, 2, scale=100.0), "`forward`").detach().double()  # (64, 20), saturating
    low, high = float(out.min()), float(out.max())
    where = "On 64 far-apart states your policy's outputs"
    tanh_like = low >= -1 - 1e-6 and high <= 1 + 1e-6 and float((out.abs() > 0.99).double().mean()) > 0.2
    if low < 0 and tanh_like:
        raise Incorrect(
            f"{where} go below 0 (between -1 and 1, like a Tanh). The targets are in (0, 1): end with a "
            "Sigmoid, which maps any number into (0, 1)."
        )
    if low >= 0 and high > 1 + 1e-6 and float((out == 0).double().mean()) > 0.05:
        raise Incorrect(
            f"{where} are never negative but go above 1, with many exact zeros: a ReLU at the end instead of "
            "a Sigmoid. The targets are in (0, 1): the last activation must be a Sigmoid."
        )
    if low < 0 or high > 1 + 1e-6:
        raise Incorrect(
            f"{where} are unbounded (some below 0 or above 1): no Sigmoid at the end. A target outside (0, "
            "1) is an impossible action; end `forward` with a Sigmoid."
        )
    if torch.allclose(out.sum(dim=1), torch.ones(len(out), dtype=out.dtype), atol=1e-4):
        raise Incorrect(
            f"{where} sum to 1 over each chunk: a Softmax. It makes the {out.shape[1]} targets compete, so "
            "they cannot all be high; use a Sigmoid, which squashes each target on its own."
        )
    if torch.allclose(out.sum(dim=0), torch.ones(out.shape[1], dtype=out.dtype), atol=1e-4):
        raise Incorrect(
            f"{where} sum to 1 over the batch: a Softmax across states. Use a Sigmoid per target."
        )
    if low >= 0.5 - 1e-6 and high <= 0.7311 + 1e-4:
        raise Incorrect(
            f"{where} never leave (0.5, 0.73): a Sigmoid applied twice. Apply it once, at the end."
        )
    if low >= 0.5 - 1e-6:
        raise Incorrect(
            f"{where} never go below 0.5: a ReLU right before the Sigmoid clips its input at 0. Put the "
            "Sigmoid directly after the last Linear."
        )


def check_behaviour(policy: nn.Module) -> None:
    x, y = states(16, 3), states(16, 4)
    out = forward(policy, torch.cat([x, y]), "`forward`").detach().double()  # (32, 20)
    if torch.allclose(out[:16], out[16:], atol=1e-6):
        raise Incorrect(
            "Your policy returns the same chunk for every state: `forward` ignores its `state` argument. "
            "Pass the state through the layers."
        )
    if bool(((out == 0) | (out == 1)).any()):
        raise Incorrect(
            "On ordinary states some of your policy's outputs are exactly 0 or 1: the output is clamped "
            "(`clamp`, `Hardsigmoid`, `Hardtanh`). Where it is clamped the gradient is zero, so training can "
            "never move those targets back; end with a Sigmoid, which is smooth everywhere."
        )
    alone = forward(policy, x[:1], "`forward`").detach().double()
    if alone.shape != out[:1].shape:
        raise Incorrect(
            f"For a batch of 1 state your policy returned shape {shape_of(alone)}; expected "
            f"{shape_of(out[:1])}. Something in `forward` (a `squeeze`, a `view`, a `flatten`) drops the "
            "batch dimension when the batch holds one state; keep the shape `(B, action_dim)` for every `B`."
        )
    if not torch.allclose(alone, out[:1], atol=1e-5):
        raise Incorrect(
            "Your policy's chunk for a state depends on the other states in the batch (the first state alone "
            "gets a different answer than inside a batch of 32). Each row must go through the layers on its "
            "own."
        )
    mid = forward(policy, (x + y) / 2, "`forward`").detach().double()
    logit = [torch.logit(v.clamp(1e-7, 1 - 1e-7)) for v in (out[:16], out[16:], mid)]
    if torch.allclose(logit[2], (logit[0] + logit[1]) / 2, rtol=1e-3, atol=1e-4):
        raise Incorrect(
            "Before its final Sigmoid your network is linear: for states x and y, the state (x + y) / 2 gets "
            "exactly the average of their pre-Sigmoid outputs. Stacked Linears without a ReLU between them "
            "collapse into one Linear layer; put a ReLU after each hidden Linear."
        )


def check_gradients(policy: nn.Module) -> None:
    out = forward(policy, states(8, 5), "`forward`")
    if out.grad_fn is None or not out.requires_grad:
        raise Incorrect(
            "Your policy's output has no gradient (`grad_fn` is None): `forward` breaks the graph, with "
            "`torch.no_grad()`, `.detach()`, `.item()`, a numpy round trip or `torch.tensor(...)`. Training "
            "could not change any weight; return the layers' output directly."
        )
    policy.zero_grad(set_to_none=True)
    call(out.double().pow(2).sum().backward, what="`.backward()` through your policy")
    missing = [name for name, p in policy.named_parameters() if p.requires_grad and p.grad is None]
    if missing:
        raise Incorrect(
            f"The parameters {', '.join(f'`{n}`' for n in missing[:3])} get no gradient: either `forward` "
            "never uses that layer, or it cuts the graph after it (`.detach()`, `torch.no_grad()`, numpy). "
            "Every layer built in `__init__` must be used in `forward`, and gradients must flow through all "
            "of them."
        )


