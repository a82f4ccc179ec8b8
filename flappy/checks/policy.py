"""Checker of the BC policy exercise, 4.1-4.2 (notebook 04): ``BCPolicy.__init__`` and ``forward``.

The right network maps ``(B, state_dim)`` states to ``(B, action_dim)`` chunks in
(0, 1): ``Linear(state_dim, hidden) -> ReLU -> Linear(hidden, hidden) -> ReLU ->
Linear(hidden, action_dim) -> Sigmoid``. The stages, in order: it builds, with
the stub's defaults; its output has the right shape; its layers have the right
sizes (the weight layers ``forward`` computes with, whether ``nn.Linear``,
``nn.LazyLinear`` or the student's own ``nn.Parameter``); it honours its
constructor arguments. Then, on weights the checker redraws from a fixed seed
(the student's initialisation does not matter, as ``fb.train`` redraws them
too): a finite chunk for every state, the same each call once in eval mode; the
activation at every junction; the contract ``fb.train`` and ``fb.evaluate``
rely on, every output a Sigmoid's, in [0, 1], on states across and beyond the
observation space; a per-state nonlinear function; gradients to every parameter.
"""

from __future__ import annotations

from typing import Any

from torch import nn

from flappy.checks.policy_behaviour import (
    check_behaviour,
    check_contract,
    check_finite_and_fixed,
    check_gradients,
    check_range,
    check_structure,
)
from flappy.checks.policy_build import (
    HIDDEN,
    STATE_DIM,
    build,
    check_arguments,
    check_defaults,
    check_layers,
    check_shape,
    forward,
    join,
    states,
)
from flappy.checks.policy_trace import redraw
from flappy.checks.result import Incorrect, NotAttempted, call, checker, kind
from flappy.chunking import ACTION_CHUNK


def _notes(policy: nn.Module, hidden: list[str]) -> str:
    """The "One thing to know" notes on a right network unlike the notes': its hidden activation, Dropout."""
    notes = []
    other = sorted({name for name in hidden if name and name not in ("ReLU", "ReLU6")})
    if other:
        named = join([f"`{n}`" for n in other])
        notes.append(
            f"your hidden layers use {named}; that works, but the notes (and `fb.BCPolicy`) use ReLU, so your "
            "numbers will differ a little from theirs."
        )
    if any(isinstance(m, nn.Dropout | nn.AlphaDropout) for m in policy.modules()):
        notes.append(
            "your network has Dropout, so in train mode (the default, and while training) two calls on the same "
            "state give different chunks; `policy.eval()` turns it off. The notes use no Dropout."
        )
    return "".join(f" One thing to know: {note}" for note in notes)


@checker("BCPolicy", "bc_policy")
def check_bc_policy(cls: Any) -> str:
    """Check the student's ``BCPolicy`` class: builds, shapes, layers, arguments, range, gradients."""
    if isinstance(cls, nn.Module):
        raise Incorrect("Pass the class itself, `check_bc_policy(BCPolicy)`, not an instance `BCPolicy()`.")
    if not isinstance(cls, type):
        raise Incorrect(f"Pass your class itself, `check_bc_policy(BCPolicy)`; got {kind(cls)}.")
    if not issubclass(cls, nn.Module):
        raise Incorrect("`BCPolicy` must be a subclass of `nn.Module`: `class BCPolicy(nn.Module):`.")
    policy = build(cls, "`BCPolicy()`")
    if not list(policy.parameters()):
        in_list = [
            k
            for k, v in vars(policy).items()
            if isinstance(v, (list, tuple)) and v and isinstance(v[0], nn.Module)
        ]
        where = (
            f" Your layers sit in a plain Python list `self.{in_list[0]}`; use `nn.ModuleList` or "
            "`nn.Sequential`."
            if in_list
            else ""
        )
        raise Incorrect(
            "`BCPolicy()` has no parameters, so there is nothing to train: assign the layers to attributes "
            f"of `self` in `__init__`.{where}"
        )
    check_defaults(cls)
    call(policy.eval, what="`policy.eval()`")  # nothing random (dropout) while judging; gradients still flow
    out = forward(policy, states(3, 0), "`forward`")
    check_shape(out, 3, ACTION_CHUNK, "For a batch of 3 states")
    check_layers(policy, STATE_DIM, HIDDEN, ACTION_CHUNK, "`BCPolicy()`")
    try:
        check_arguments(cls)
    except NotAttempted:
        raise Incorrect(
            "`BCPolicy(state_dim=6, action_dim=5, hidden=32)` raises `NotImplementedError` though "
            "`BCPolicy()` works: build the layers from the arguments."
        ) from None
    redraw(policy)  # judge the architecture, not the initialisation: fb.train redraws the weights too
    check_finite_and_fixed(policy)
    hidden = check_structure(policy)
    if hidden is None:
        check_range(policy)
    check_contract(policy)
    check_behaviour(policy)
    check_gradients(policy)
    return (
        "It maps a batch of states to one chunk of targets in (0, 1) each, honours `state_dim`, `action_dim` "
        f"and `hidden`, has an activation between its layers and a Sigmoid at the end, and gradients reach "
        f"every layer.{_notes(policy, hidden or [])}"
    )
