"""The architecture probes of the BC policy checker: building it, calling it, its shapes and sizes.

Everything here reads what the student's class builds and returns: that it
constructs, that ``forward`` returns one tensor of shape ``(B, action_dim)``,
that its Linear layers have the notes' sizes, and that the constructor honours
its arguments and keeps the stub's defaults.
"""

from __future__ import annotations

import inspect
import re
from typing import Any

import numpy as np
import torch
from torch import nn

from flappy.checks.policy_trace import layer_sizes
from flappy.checks.result import Incorrect, StudentRaised, call, kind, shape_of
from flappy.chunking import ACTION_CHUNK

STATE_DIM, HIDDEN = 4, 256
LAYERS = (
    "`Linear(state_dim, hidden) -> ReLU -> Linear(hidden, hidden) -> ReLU -> Linear(hidden, action_dim) -> "
    "Sigmoid`"
)


def states(num: int, seed: int, scale: float = 1.0, dim: int = STATE_DIM) -> torch.Tensor:
    generator = torch.Generator().manual_seed(seed)
    return scale * torch.randn(num, dim, generator=generator)  # (num, dim)


def build(cls: type, what: str, **kwargs: Any) -> nn.Module:
    try:
        policy = call(cls, what=what, **kwargs)
    except StudentRaised as err:
        text = str(err.error)
        if "Module.__init__()" in text or "_modules" in text or "_parameters" in text:
            raise Incorrect(
                f"{err.describe()} The first line of `__init__` must be `super().__init__()`: it sets up the "
                "bookkeeping that lets `nn.Module` register your layers and their parameters."
            ) from None
        signature = f"`__init__(self, state_dim=4, action_dim={ACTION_CHUNK}, hidden=256)`"
        own = f"{getattr(cls, '__name__', '')}.__init__()"
        if isinstance(err.error, TypeError) and own in text and "argument" in text:
            raise Incorrect(
                f"{err.describe()} The constructor must be {signature}: these argument names, with these "
                "defaults."
            ) from None
        raise
    if not isinstance(policy, nn.Module):
        raise Incorrect(f"{what} gave {kind(policy)}, not an `nn.Module`.")
    return policy


def forward(policy: nn.Module, batch: torch.Tensor, what: str) -> torch.Tensor:
    """``policy(batch)`` as one tensor, or :class:`Incorrect` naming what ``forward`` did instead."""
    given = batch.clone()
    try:
        out = call(policy, given, what=what)
    except StudentRaised as err:
        text = str(err.error)
        if "numpy" in text.lower():
            raise Incorrect(
                f"{err.describe()} `forward` hands a tensor to numpy; numpy cannot track gradients. Use "
                "torch's own functions (`torch.relu`, `torch.sigmoid`, the layers) all the way through."
            ) from None
        if "shapes cannot be multiplied" in text or "size mismatch" in text:
            raise Incorrect(
                f"{err.describe()} One layer's input size does not match what the layer before it outputs. "
                f"The layers are {LAYERS}."
            ) from None
        layer = re.search(r"not (\w+)$", text.strip())  # "must be Tensor, not ReLU"
        made_layer = "positional argument" in text or bool(layer and _is_layer(layer[1]))
        if isinstance(err.error, TypeError) and made_layer:
            raise Incorrect(f"{err.describe()} {_LAYER_CLASS}") from None
        raise
    if given.shape != batch.shape or not torch.equal(given, batch):
        raise Incorrect(
            f"{what} changes the `state` tensor it is given, in place (`state.sub_(...)`, `state -= ...`, "
            "`state[...] = ...`): the caller's batch of states is modified behind its back, and the training "
            "loop reuses it. Compute a new tensor instead, `state - 0.5` rather than `state.sub_(0.5)`."
        )
    if isinstance(out, np.ndarray):
        raise Incorrect(
            f"{what} returned a numpy array; it must return a torch tensor so that gradients can flow back "
            "into the layers. Stay in torch: no `.numpy()` and no `np.` functions inside `forward`."
        )
    if out is None:
        raise Incorrect(f"{what} returned `None`: did you forget the `return` at the end of `forward`?")
    if isinstance(out, nn.Module):
        raise Incorrect(f"{what} returned a layer, `{type(out).__name__}`, not a tensor. {_LAYER_CLASS}")
    if not isinstance(out, torch.Tensor):
        raise Incorrect(f"{what} returned {kind(out)}; `forward` must return one tensor.")
    return out


_LAYER_CLASS = (
    "Calling a layer class makes a new layer instead of applying one: did you store `nn.ReLU` where you "
    "meant `nn.ReLU()`?"
)


def _is_layer(name: str) -> bool:
    return isinstance(getattr(nn, name, None), type) and issubclass(getattr(nn, name), nn.Module)


def linears(policy: nn.Module) -> list[tuple[int, int]]:
    """The sizes of the ``nn.Linear`` layers built (a lazy one once it has seen a batch)."""
    return [(m.in_features, m.out_features) for m in policy.modules() if isinstance(m, nn.Linear)]


def computed(policy: nn.Module, state_dim: int) -> list[tuple[int, int]]:
    """The sizes of the weight layers ``forward`` computes with, whatever they are built from."""
    batch = states(3, 0, dim=state_dim)
    return layer_sizes(policy, batch, lambda: forward(policy, batch, "`forward`"))


_NUMBERS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def count(n: int, noun: str) -> str:
    """``two Linear layers``, ``one Linear layer``: small numbers in words."""
    return f"{_NUMBERS[n] if n < len(_NUMBERS) else n} {noun}{'' if n == 1 else 's'}"


def join(items: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"


def sizes(layers: list[tuple[int, int]]) -> str:
    return ", ".join(f"{a}->{b}" for a, b in layers) or "none"


def check_shape(out: torch.Tensor, batch: int, action_dim: int, where: str) -> None:
    got = tuple(out.shape)
    said = f"{where} your policy returned shape {shape_of(out)}; expected ({batch}, {action_dim})"
    if got == (batch, action_dim):
        return
    if got == (batch, 1):
        raise Incorrect(
            f"{said}. It predicts a single action, but BC with action chunking predicts the next "
            f"{action_dim} targets at once: the last Linear must output `action_dim` values."
        )
    if len(got) == 2 and got[0] == batch and got[1] == HIDDEN:
        raise Incorrect(
            f"{said}: {HIDDEN} hidden features. The output layer `Linear(hidden, action_dim)` (and its "
            "Sigmoid) is missing at the end."
        )
    if len(got) == 2 and got[0] == batch:
        raise Incorrect(
            f"{said}: the last Linear must output `action_dim` = {action_dim} values, one per step of the "
            "chunk."
        )
    if got in ((action_dim,), (1, action_dim)):
        raise Incorrect(
            f"{said}. It mixes the states of the batch into one answer; each state needs its own chunk."
        )
    raise Incorrect(f"{said}: one chunk of {action_dim} targets per state. The layers are {LAYERS}.")


def check_layers(policy: nn.Module, state_dim: int, hidden: int, action_dim: int, what: str) -> None:
    """The notes' three layers: the ``nn.Linear`` built, or else the weight layers ``forward`` computes with."""
    layers = linears(policy)
    expected = [(state_dim, hidden), (hidden, hidden), (hidden, action_dim)]
    if layers and sorted(layers) == sorted(expected):
        return  # all built; whether forward uses each one, the gradient check says
    noun = "Linear layer"
    if not layers or any(a == 0 for a, _ in layers):  # own nn.Parameters, or lazy layers not yet run
        layers, noun = computed(policy, state_dim), "weight layer"
        if not layers or sorted(layers) == sorted(expected):
            return
    said = f"{what} has {noun}s {sizes(layers)}; expected {sizes(expected)}"
    if len(layers) != len(expected):
        raise Incorrect(f"{said}: {count(len(layers), noun)} instead of three. The layers are {LAYERS}.")
    raise Incorrect(f"{said}. Check the width of each layer: every hidden layer has `hidden` units.")


DEFAULTS = {"state_dim": STATE_DIM, "action_dim": ACTION_CHUNK, "hidden": HIDDEN}


def check_defaults(cls: type) -> None:
    """The stub's signature is ``__init__(self, state_dim=4, action_dim=20, hidden=256)``: keep its defaults."""
    try:
        parameters = inspect.signature(cls.__init__).parameters
    except (TypeError, ValueError):
        return
    changed = [
        f"`{name}={parameters[name].default!r}`"
        for name, value in DEFAULTS.items()
        if name in parameters
        and parameters[name].default is not inspect.Parameter.empty
        and parameters[name].default != value
    ]
    if changed:
        raise Incorrect(
            f"Your constructor's defaults are {join(changed)}; the stub's are `state_dim=4, action_dim="
            f"{ACTION_CHUNK}, hidden={HIDDEN}`, the notes' network that `BCPolicy()` must build. Keep the "
            "stub's signature and its defaults."
        )


def check_arguments(cls: type) -> None:
    what = "`BCPolicy(state_dim=6, action_dim=5, hidden=32)`"
    policy = build(cls, what, state_dim=6, action_dim=5, hidden=32)
    built = linears(policy)
    if built and any(a == 0 for a, _ in built):  # lazy layers learn their sizes from the first batch
        try:
            forward(policy, states(3, 1, dim=6), f"{what} on a batch of 3 states of size 6")
        except Incorrect:
            pass
        built = linears(policy)
    if not built:
        try:
            built = computed(policy, 6)
        except Incorrect:
            built = []
    layers = [layer for layer in built if layer[0] != 0]
    ignored = []
    if layers and all(a != 6 for a, _ in layers):
        ignored.append("`state_dim`")
    if layers and all(32 not in layer for layer in layers):
        ignored.append("`hidden`")
    if layers and all(b != 5 for _, b in layers):
        ignored.append("`action_dim`")
    if ignored:
        raise Incorrect(
            f"{what} has layers {sizes(layers)}; expected 6->32, 32->32, 32->5. Your `__init__` "
            f"ignores {join(ignored)}: build the layers from the arguments instead of fixed numbers."
        )
    try:
        out = forward(policy, states(3, 1, dim=6), f"{what} on a batch of 3 states of size 6")
    except Incorrect as err:
        raise Incorrect(
            f"{err} Does `__init__` use its arguments instead of fixed numbers 4, 256, 20?"
        ) from None
    if tuple(out.shape) != (3, 5):
        raise Incorrect(
            f"{what} returned shape {shape_of(out)} for 3 states; expected (3, 5). Your `__init__` ignores "
            "its arguments: build the layers from `state_dim`, `hidden` and `action_dim`."
        )
    check_layers(policy, 6, 32, 5, what)
