"""Hints: a nudge per exercise, one call away, never the answer itself.

``hint("bc_policy_init")`` gives the first hint; called again, the next, more
specific one, and so on up to the last; ``hint("bc_policy_init", 2)`` asks for a
level directly (and the next call without a level goes on from there). Every hint points at an idea or a tool; none
contains the solution's code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

HINTS: dict[str, tuple[str, ...]] = {
    "window_chunks": (
        "Write out a tiny case by hand: an episode of 5 actions and `chunk=3`. Which windows of 3 "
        "consecutive actions fit entirely inside it, and where does each one start?",
        "The window that starts at step `t` ends just before step `t + chunk`. The last full window ends at "
        "the last action; count the valid start steps from there.",
        "Collect one slice per valid start step and stack them into a 2-D array, one row per window "
        "(`np.stack` or `np.array` of a list both work). A list comprehension is plenty.",
    ),
    "bc_policy_init": (
        "In `__init__`, keep the line the stub starts with (it sets up the module) and replace the `raise` "
        "below it with one assignment: `self.net`, an `nn.Sequential` that holds the layers in the order a "
        "state goes through them.",
        "Inside it, three `nn.Linear` layers: from the state to the hidden width, hidden to hidden, hidden to "
        "the chunk. Their sizes come from the arguments `state_dim`, `hidden` and `action_dim`, never from "
        "fixed numbers such as 4, 256 or 20.",
        "Between the Linear layers goes an activation, so that the network is not one big linear map: the "
        "notes use ReLU. After the last Linear goes the activation that maps any real number into (0, 1), "
        "where the targets live.",
    ),
    "bc_policy_forward": (
        "`forward` receives a batch of states of shape `(B, state_dim)` and returns `(B, action_dim)`: pass "
        "the batch through the layers you built, in order.",
        "Keep everything in torch, with no `torch.no_grad()`, `.detach()` or numpy inside `forward`: the "
        "training loop needs the gradient to flow from the output back to every layer.",
    ),
    "mse_loss": (
        "A loss compares a prediction with a target. Which of the three arguments makes the prediction, and "
        "from which input?",
        "Square the difference between the predicted chunk and the expert's chunk, target by target, then "
        "reduce everything to one number. Which reduction keeps the loss the same size whatever the batch "
        "size?",
        "Return the tensor itself: no `.item()`, no `float()`. `torch.nn.functional` has a ready-made "
        "version of this loss; writing it by hand is just as good.",
    ),
    "mse_minimiser": (
        "Write `L(p) = mean((p - a)^2)` for a few numbers `a` and picture it as a function of `p`: a "
        "parabola. Where is a parabola lowest?",
        "Differentiate `L(p)` with respect to `p`, set the derivative to zero and solve. Which familiar "
        "statistic of the targets comes out?",
    ),
    "trap_answers": (
        "(a): scroll back to 'One state, three chunks'. From that one state, where do the expert's chunks end, "
        "over many episodes?",
        "(b): the `best_constant` exercise found the constant that minimises the mean squared error to a set "
        "of targets. Apply it to targets of which half are at 150 px and half at 300 px.",
        "(c): each opening spans 37.5 px above and below its centre. Is your answer to (b) inside either one? "
        "And does an MSE-trained policy ever predict two different chunks for one state?",
    ),
    "flow_pair": (
        "The path is a straight line from the noise `x0` (at t = 0) to the data `x1` (at t = 1). What is the "
        "point a fraction `t` of the way along it?",
        "The velocity target is the derivative of `x_t` with respect to `t`. On a straight line it does not "
        "depend on `t` at all.",
        "`t` has shape `(B, 1)`: it broadcasts over the 20 steps of each chunk as it is, so do not reshape "
        "it.",
    ),
}
HINTS["bc_policy"] = HINTS["bc_policy_init"] + HINTS["bc_policy_forward"]  # both regions, in order
_ALIASES = {"best_constant": "mse_minimiser", "bcpolicy": "bc_policy"}
_SHOWN: dict[str, int] = {}  # exercise -> the last level shown in this session (kernel)


@dataclass(frozen=True, repr=False)
class Hint:
    """One hint, shown as one line of text or Markdown."""

    exercise: str
    level: int
    total: int
    text: str

    def __str__(self) -> str:
        more = (
            f' More: `fb.checks.hint("{self.exercise}", {self.level + 1})`.'
            if self.level < self.total
            else ""
        )
        return f"Hint {self.level}/{self.total} for {self.exercise}: {self.text}{more}"

    def __repr__(self) -> str:
        return str(self)

    def _repr_markdown_(self) -> str:
        return f"\U0001f4a1 {self}"


def hint(name: Any, level: int | None = None) -> Hint:
    """A nudge for an exercise, one level more specific at each call (from 1, up to the last).

    Args:
        name: the exercise, one of ``HINTS`` (``"window_chunks"``, ``"bc_policy_init"``, ...),
            or its checker (``hint(check_mse_loss)``).
        level: a level to show (1 for the gentlest); by default one more than this exercise's last hint,
            starting at 1. Past the last one: the last one, which then says how many there are.

    Returns:
        a :class:`Hint` that displays itself.
    """
    key = getattr(name, "__name__", name)
    if not isinstance(key, str):
        raise ValueError(f"hint needs an exercise name, one of {sorted(HINTS)}; got {type(name).__name__}")
    key = key.lower().removeprefix("check_")
    key = _ALIASES.get(key, key)
    if key not in HINTS:
        raise ValueError(f"no hints for {name!r}; the exercises are {', '.join(sorted(HINTS))}")
    if level is None:
        level = min(_SHOWN.get(key, 0) + 1, len(HINTS[key]))
    if isinstance(level, bool) or not isinstance(level, int) or level < 1:
        raise ValueError(f"level counts from 1, got {level!r}")
    texts = HINTS[key]
    _SHOWN[key] = min(level, len(texts))
    if level > len(texts):
        only = f"(There {'is' if len(texts) == 1 else 'are'} only {len(texts)} hint{'s' * (len(texts) != 1)} for " \
            f"{key}, not {level}; this is the last one.) "
        return Hint(key, len(texts), len(texts), only + texts[-1])
    return Hint(key, level, len(texts), texts[level - 1])
