"""Checker of the MSE-minimiser exercise, 5.2 (notebook 05): the best constant prediction.

``best_constant(targets)`` returns the ``p`` that minimises ``mean((p - a)^2)``
over a 1-D array of targets: their mean. On the bimodal targets below the
mean, the median, the most frequent value and the midpoint all differ, so each
of those classic mistakes gets its own message.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from flappy.checks.result import Incorrect, call, checker, fmt, kind

# Two clusters of unequal size, like the expert's two gaps: mean 0.4167, median 0.25, mode 0.2, midpoint 0.5.
TARGETS = np.array([0.2, 0.2, 0.8, 0.2, 0.25, 0.8, 0.2, 0.3, 0.8])
# A second set, so that a number that fits the first by chance does not pass: mean 0.58.
OTHER = np.array([0.9, 0.1, 0.9, 0.85, 0.9, 0.15, 0.95, 0.1, 0.85, 0.1])
# Heights in px, as the lesson then calls it on (fb.plots.losses.bimodal_targets): mean 209.
PIXELS = np.array([149.0, 151.0, 148.0, 299.0, 150.0, 301.0, 152.0, 298.0, 149.0, 290.0])
_TOLERANCE = 2e-3  # a numerical search on a grid of 0.001 lands within this of the mean


def _mse(p: float, targets: np.ndarray) -> float:
    return float(np.mean((p - targets) ** 2))


def _as_number(result: Any, where: str) -> float:
    if result is None:
        raise Incorrect(f"{where} your function returned `None`: did you forget the `return`?")
    if isinstance(result, (str, bytes)):
        raise Incorrect(
            f"{where} your function returned the text {str(result)[:6]!r}..., a `{type(result).__name__}`, not a "
            "number: formatting (`f\"{...:.4f}\"`, `str(...)`) is for printing. Return the number itself; the "
            "next cells compute with it."
        )
    if isinstance(result, bool):
        raise Incorrect(f"{where} your function returned `{result}`, a truth value, not a number.")
    if isinstance(result, torch.Tensor):
        result = result.detach().cpu().numpy()
    if isinstance(result, (list, tuple)) or (isinstance(result, np.ndarray) and result.ndim > 0):
        what = (
            f"an array of shape {result.shape}"
            if isinstance(result, np.ndarray)
            else f"{kind(result)} of {len(result)} item{'' if len(result) == 1 else 's'}"
        )
        raise Incorrect(
            f"{where} your function returned {what}; the best constant is one number, the same prediction "
            "for every target."
        )
    try:
        value = float(result)
    except (TypeError, ValueError):
        raise Incorrect(f"{where} your function returned {kind(result)}, not a number.") from None
    if not np.isfinite(value):
        raise Incorrect(f"{where} your function returned {value}, not a finite number.")
    return value


def _diagnose(value: float, targets: np.ndarray, where: str) -> None:
    mean = float(np.mean(targets))
    if abs(value - mean) <= _TOLERANCE * max(1.0, float(np.ptp(targets))):
        return
    if targets.max() > 1 and 0 <= value <= 1:
        raise Incorrect(
            f"{where} your function returned {value:.4f}, while the mean of these targets is {mean:.2f}: it "
            "only looks between 0 and 1 (a grid such as `np.linspace(0, 1, ...)`), which holds for targets "
            "that are fractions of the screen but not for heights in px. The lesson calls it on px targets "
            "next; solve for the minimiser instead of searching a fixed range."
        )
    said = (
        f"{where} your function returned {value:.4f}, with mean squared error {_mse(value, targets):.4f}; "
        f"the best constant gets {_mse(mean, targets):.4f}"
    )
    values, counts = np.unique(targets, return_counts=True)
    mistakes = [
        (
            float(np.median(targets)),
            "That is the median, the minimiser of the mean *absolute* error (L1). A squared error punishes "
            "the far cluster more, which pulls the best constant towards it",
        ),
        (
            float(values[np.argmax(counts)]),
            "That is the most frequent target (the mode). MSE does not pick the biggest cluster; it balances "
            "the squared distances to all targets",
        ),
        (
            (float(targets.min()) + float(targets.max())) / 2,
            "That is the midpoint of the smallest and largest target: it ignores how many targets sit in "
            "each cluster",
        ),
    ]
    for wrong, why in mistakes:
        if abs(value - wrong) <= 1e-6:
            raise Incorrect(
                f"{said}. {why}. Set the derivative of `mean((p - a)^2)` with respect to `p` to zero."
            )
    for decimals in range(1, 4):  # rounded to 1-3 decimals: close to the mean, yet not it
        if abs(value - round(mean, decimals)) <= 1e-9:
            raise Incorrect(
                f"{said}. That is close, but do not round: {value:g} is the minimiser rounded to {decimals} "
                f"decimal{'' if decimals == 1 else 's'}, and any distance from the minimum adds squared error. "
                "Return the unrounded value."
            )
    raise Incorrect(
        f"{said}. Set the derivative of `mean((p - a)^2)` with respect to `p` to zero and solve for `p`."
    )


@checker("best_constant", "mse_minimiser")
def check_mse_minimiser(fn: Any) -> str:
    """Check the student's ``best_constant(targets) -> float``, the minimiser of the mean squared error."""
    if not callable(fn) or isinstance(fn, type):
        raise Incorrect(f"Pass your function itself, `check_mse_minimiser(best_constant)`; got {kind(fn)}.")
    for targets in (TARGETS, OTHER, PIXELS):
        where = {id(TARGETS): f"For the targets {fmt(targets)}", id(OTHER): "For a second set of 10 targets",
                 id(PIXELS): f"For targets in px, {fmt(PIXELS, 0)}, as the lesson calls it next"}[id(targets)]
        where += ","
        given = targets.copy()
        value = _as_number(call(fn, given, what="`best_constant(targets)`"), where)
        if given.shape != targets.shape or not np.array_equal(given, targets):
            raise Incorrect(
                f"{where} your function changes the `targets` array it is given, in place (`targets.sort()`, "
                "`targets[:] = ...`, `targets -= ...`): the caller's data is damaged. Read the targets without "
                "modifying them (`np.sort(targets)` returns a sorted copy)."
            )
        _diagnose(value, targets, where)
    return (
        "The constant that minimises the mean squared error is the mean of the targets. On two clusters it "
        "lies between them, where no target is: exactly what MSE-trained BC does at a double gap."
    )
