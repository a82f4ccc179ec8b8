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
    "Softplus": "are a `Softplus` of the last Linear: never negative, but unbounded above (above 1 for large "
    "inputs, before any training). The targets are in (0, 1): " + _SMOOTH,
    "shifted Sigmoid": "are a Sigmoid minus 0.5, in (-0.5, 0.5): below 0 for about half the states, heights "
    "above the screen. `fb.train` fits targets in (0, 1) and `fb.evaluate` flies the bird to them: end with the "
    "Sigmoid itself, nothing added",
    "nothing": "are the last Linear's output itself, unbounded (below 0 and above 1): no Sigmoid at the end. "
    "A target outside (0, 1) is an impossible action; end `forward` with a Sigmoid",
}


def observation_states(num: int = 256, seed: int = 8) -> torch.Tensor:
    """States across the observation space and beyond it: ``(num, 4)``, a quarter of them far outside."""
    from flappy.env import observation_space

    space = observation_space()
    low, high = torch.as_tensor(space.low, dtype=torch.float32), torch.as_tensor(space.high, dtype=torch.float32)
    generator = torch.Generator().manual_seed(seed)
    inside = low + (high - low) * torch.rand(num // 2, 4, generator=generator)
    near = low + (high - low) * (3 * torch.rand(num // 4, 4, generator=generator) - 1)  # up to a width beyond
    far = 20 * torch.randn(num - num // 2 - num // 4, 4, generator=generator)
    return torch.cat([inside, near, far])  # (num, 4)


def check_finite_and_fixed(policy: nn.Module) -> None:
    """A chunk for every state, and the same one each time: no NaN, nothing random once in eval mode."""
    batch = observation_states(64)
    first = forward(policy, batch, "`forward`").detach().double()
    bad = ~torch.isfinite(first).all(dim=1)  # (64,)
    if bool(bad.any()):
        state = [round(float(v), 2) for v in batch[int(torch.nonzero(bad)[0])]]
        raise Incorrect(
            f"On {int(bad.sum())} of 64 states your policy's outputs are NaN or infinite, for example for the "
            f"state {state}: something in `forward` is undefined there (a `log` or `sqrt` of a number <= 0, a "
            "division by 0, an overflowing `exp`). Training on NaN turns every weight into NaN; the notes' "
            f"network is {LAYERS}, with no such step."
        )
    again = forward(policy, batch, "`forward`").detach().double()
    if first.shape == again.shape and not torch.allclose(first, again, atol=1e-6):
        raise Incorrect(
            "After `policy.eval()`, two calls of your policy on the same 64 states give different chunks: "
            "something in `forward` is random whatever the mode. `F.dropout(h, 0.2)` is one such step: its "
            "`training` argument is True unless you pass it, so it drops units in evaluation too. Use an "
            "`nn.Dropout(0.2)` layer (which `policy.eval()` turns off) or `F.dropout(h, 0.2, "
            "training=self.training)`, or leave dropout out as the notes do."
        )


def _unknown_output(z: torch.Tensor, out: torch.Tensor) -> None:
    """The output is no function the checker names: judge it against the contract, a Sigmoid's (0, 1)."""
    sig = torch.sigmoid(z)
    low, high = float(out.min()), float(out.max())
    ratio = out / sig.clamp_min(1e-12)
    if high > 1 + 1e-6 and torch.allclose(ratio, ratio.mean().expand_as(ratio), rtol=1e-4):
        k = float(ratio.mean())
        px = " (the screen height): heights in px" if abs(k - 448) < 0.5 else ""
        raise Incorrect(
            f"Your policy's outputs are its Sigmoid multiplied by {k:g}{px}, up to {high:.0f}. The lesson's "
            "targets are fractions of the screen height in [0, 1]: `fb.train` compares your outputs with the "
            "expert's fractions and `fb.evaluate` flies the bird to them, converting to px itself. Return the "
            "Sigmoid's output as it is."
        )
    shift = out - sig
    if torch.allclose(shift, shift.mean().expand_as(shift), atol=1e-5):
        c = float(shift.mean())
        raise Incorrect(
            f"Your policy's outputs are its Sigmoid {'plus' if c > 0 else 'minus'} {abs(c):g}, in ({c:g}, "
            f"{1 + c:g}): outside (0, 1) for many states, heights off the screen. `fb.train` fits targets in "
            "(0, 1) and `fb.evaluate` flies the bird to them: end with the Sigmoid itself, nothing added."
        )
    inside = (out > 1e-3) & (out < 1 - 1e-3)  # where a float32 Sigmoid keeps its logit precise
    if bool(inside.sum() >= 8):
        logit, zs = torch.logit(out[inside]), z[inside]
        zc, lc = zs - zs.mean(), logit - logit.mean()
        slope = float((zc * lc).mean() / zc.pow(2).mean().clamp_min(1e-12))
        if slope > 0 and float((lc - slope * zc).abs().max()) <= 1e-3 * (1 + float(logit.abs().max())):
            return  # a Sigmoid of a rescaled last layer: still a Sigmoid of a linear map
    if bool(((out == 0) | (out == 1)).any()):
        raise Incorrect(
            "On 64 states some of your policy's outputs are exactly 0 or 1: the last layer's output is "
            "clamped (`clamp`, `Hardtanh`, a slope of your own). Where it is clamped the gradient is zero, so "
            f"training can never move those targets back; {_SMOOTH}."
        )
    narrow = (
        f" Even on states far outside the observation space they stay inside ({low:.2f}, {high:.2f}), so a "
        "target near the top or the bottom of the screen can never be predicted."
        if low > 0.05 and high < 0.95 else ""
    )
    raise Incorrect(
        f"On 64 states your policy's outputs range from {low:.2f} to {high:.2f}, and they are not a Sigmoid "
        f"of the last layer's output.{narrow} `fb.train` and `fb.evaluate` read each output as a height in "
        f"(0, 1), as a Sigmoid gives it: {_SMOOTH}."
    )


def check_contract(policy: nn.Module) -> None:
    """Every output in [0, 1], on states across the observation space and far beyond it."""
    batch = observation_states()
    out = forward(policy, batch, "`forward`").detach().double()  # (256, action_dim)
    bad = ((out < 0) | (out > 1)).any(dim=1)
    if bool(bad.any()):
        row = int(torch.nonzero(bad)[0])
        state = [round(float(v), 2) for v in batch[row]]
        value = float(out[row][(out[row] < 0) | (out[row] > 1)][0])
        raise Incorrect(
            f"For the state {state} your policy outputs {value:.2f}, outside [0, 1] ({int(bad.sum())} of "
            f"{len(batch)} states across and beyond the observation space do so). `fb.train` fits targets in "
            f"[0, 1] and `fb.evaluate` flies the bird to them: {_SMOOTH}."
        )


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
    if output is None:
        _unknown_output(calls[-1][1], result[0].detach().double())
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


