"""The lesson's own use of each exercise, small: what an autograded test runs besides the checker.

A checker judges an answer by probes; the lesson then uses it in a call of its
own (``fb.collect_demos(..., window=window_chunks)``, ``fb.train(BCPolicy(),
mse_loss, demos)``). :func:`runs_in_lesson` makes that call, at its smallest
(one expert episode, one epoch), with the student's object, and gives a verdict
like a checker's: an answer that passes its check and still crashes the lesson
gets no points under nbgrader. Each call runs in about a second.

    fb.checks.runs_in_lesson(fb.checks.check_mse_loss, mse_loss)
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from flappy.checks.result import CheckResult, Incorrect, call, checker, fmt


@functools.lru_cache(maxsize=1)
def _demos():  # one easy expert episode, about 1,000 pairs: the smallest demos the lesson makes
    from flappy.data import collect_demos

    return collect_demos("easy", episodes=1, seed=0)


def _window(fn: Any) -> str:
    from flappy.data import collect_demos

    demos = call(collect_demos, "easy", episodes=1, seed=0, window=fn,
                 what="`fb.collect_demos('easy', episodes=1, seed=0, window=window_chunks)`")
    reference = _demos()
    if len(demos) != len(reference) or not np.allclose(demos.actions, reference.actions, atol=1e-6):
        raise Incorrect(
            f"`fb.collect_demos(..., window=window_chunks)` made {len(demos)} pairs with your function and "
            f"{len(reference)} with the library's: the lesson's demos would differ."
        )
    return f"`fb.collect_demos(..., window=window_chunks)` runs with yours: {len(demos)} pairs, as expected."


def _train(policy: Any, loss_fn: Any, what: str) -> str:
    from flappy.train import train

    history = call(train, policy, loss_fn, _demos(), epochs=1, seed=0, progress=False, what=what)
    loss = history.losses[-1]
    if not np.isfinite(loss):
        raise Incorrect(f"{what} ran, but its loss is {loss}: the lesson's training would not learn.")
    return f"{what} runs with yours: one epoch, loss {fmt(loss, 3)}."


def _policy(cls: Any) -> str:
    from flappy.losses import mse_loss

    policy = call(cls, what="`BCPolicy()`")
    return _train(policy, mse_loss, "`fb.train(BCPolicy(), fb.mse_loss, demos)`")


def _loss(fn: Any) -> str:
    from flappy.policies import BCPolicy

    return _train(BCPolicy(), fn, "`fb.train(fb.BCPolicy(), mse_loss, demos)`")


def _constant(fn: Any) -> str:
    from flappy.plots.losses import bimodal_targets

    targets = bimodal_targets()  # (400,) px, as the lesson calls it
    value = float(call(fn, targets.copy(), what="`best_constant(targets)` on the lesson's px targets"))
    if abs(value - float(np.mean(targets))) > 0.01 * float(np.ptp(targets)):
        raise Incorrect(
            f"On the lesson's px targets your `best_constant` returns {value:.2f}; their mean is "
            f"{np.mean(targets):.2f}."
        )
    return f"`best_constant` on the lesson's px targets gives {value:.1f} px, their mean."


def _flow(fn: Any) -> str:
    import torch

    from flappy.flow import FlowMatchingPolicy, flow_matching_loss

    loss = functools.partial(flow_matching_loss, pair=fn)
    with torch.random.fork_rng():
        return _train(FlowMatchingPolicy(hidden=16, blocks=1), loss,
                      "`fb.train(FlowMatchingPolicy(), flow_matching_loss with pair=flow_pair, demos)`")


USES: dict[str, tuple[str, str, Callable[[Any], str]]] = {  # checker -> (exercise, hint, the lesson's call)
    "check_window_chunks": ("window_chunks", "window_chunks", _window),
    "check_bc_policy": ("BCPolicy", "bc_policy", _policy),
    "check_mse_loss": ("mse_loss", "mse_loss", _loss),
    "check_mse_minimiser": ("best_constant", "mse_minimiser", _constant),
    "check_flow_pair": ("flow_pair", "flow_pair", _flow),
}
_RUNS = {
    name: checker(exercise, hint, usage=f"runs_in_lesson(fb.checks.{name}, {exercise})")(body)
    for name, (exercise, hint, body) in USES.items()
}


def runs_in_lesson(check: Callable[..., CheckResult], answer: Any) -> CheckResult:
    """Run the lesson's own, smallest use of ``answer``, the exercise that ``check`` checks.

    Args:
        check: the exercise's checker, e.g. ``fb.checks.check_mse_loss``.
        answer: the student's object, e.g. ``mse_loss``.

    Returns:
        a :class:`CheckResult`: correct when the lesson's call runs with it.
    """
    name = getattr(check, "__name__", str(check))
    if name not in _RUNS:
        raise ValueError(f"no lesson use for {name}; there is one for {', '.join(sorted(_RUNS))}")
    return _RUNS[name](answer)
