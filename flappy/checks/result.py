"""The verdict of a check, and the safety net that runs a student's code.

Every checker is a function ``check_x(answer) -> CheckResult`` wrapped by
:func:`checker`, which fixes every random seed, silences warnings, and turns
anything the student's code raises into a verdict instead of a crash:
``NotImplementedError`` reads "not attempted", any other exception, ``SystemExit``
included, "incorrect" with its type and message. Only ``KeyboardInterrupt`` (the
student pressing stop) passes through.
"""

from __future__ import annotations

import functools
import inspect
import math
import random
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

Status = Literal["correct", "incorrect", "not_attempted"]
STATUSES = ("correct", "incorrect", "not_attempted")
_LABELS = {"correct": "correct", "incorrect": "incorrect", "not_attempted": "not attempted yet"}
_ICONS = {"correct": "\u2705", "incorrect": "\u274c", "not_attempted": "\u270f\ufe0f"}
SEED = 0  # every checker draws its data and the student's parameters from this seed


@dataclass(frozen=True, repr=False)
class CheckResult:
    """One deterministic verdict: ``status`` in ``STATUSES`` and a ``message`` that explains it.

    It shows as one line of plain text (``repr``/``str``) and of Markdown in
    Jupyter, with no timings, memory addresses or float noise, so that nbval can
    compare it.
    """

    exercise: str
    status: Status
    message: str

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    @property
    def correct(self) -> bool:
        return self.status == "correct"

    def __str__(self) -> str:
        return f"{self.exercise}: {_LABELS[self.status]}. {self.message}"

    def __repr__(self) -> str:
        return str(self)

    def _repr_markdown_(self) -> str:
        return f"{_ICONS[self.status]} **{self.exercise}: {_LABELS[self.status]}.** {self.message}"


class Incorrect(Exception):
    """Raised inside a checker body: the answer is wrong, and the message says how."""


class NotAttempted(Exception):
    """Raised inside a checker body: the answer is still a stub."""


class StudentRaised(Exception):
    """The student's code raised ``error`` while the checker did ``what``."""

    def __init__(self, error: BaseException, what: str):
        super().__init__(what)
        self.error = error
        self.what = what

    @property
    def text(self) -> str:
        return error_text(self.error)

    def describe(self) -> str:
        text = self.text
        return f"{self.what} raised {text}{'' if text.endswith(('.', '!', '?')) else '.'}"


def error_text(error: BaseException) -> str:
    """``"TypeError: message"``, first lines only, with memory addresses removed (they change every run)."""
    message = str(error).strip()
    message = re.sub(r" at 0x[0-9a-fA-F]+", "", message)
    message = re.sub(r"0x[0-9a-fA-F]{6,}", "0x...", message)
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    message = " ".join(lines[:2])
    if len(message) > 240:
        message = message[:237] + "..."
    return f"{type(error).__name__}: {message}" if message else type(error).__name__


def call(fn: Callable[..., Any], *args: Any, what: str, **kwargs: Any) -> Any:
    """Run the student's ``fn``; NotImplementedError -> :class:`NotAttempted`, others -> StudentRaised."""
    try:
        return fn(*args, **kwargs)
    except NotImplementedError as err:
        detail = f" ({error_text(err).removeprefix('NotImplementedError: ')})" if str(err) else ""
        raise NotAttempted(
            f"{what} still raises `NotImplementedError`{detail}. Replace the `raise "
            "NotImplementedError(...)` line with your answer, then run this cell again."
        ) from None
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # SystemExit from a stray sys.exit() too: a verdict, never an escape
        raise StudentRaised(err, what) from None


def fmt(values: Any, decimals: int = 2) -> str:
    """A short fixed-precision rendering of a number or a 1-D sequence: ``[0, 1, 2]``, ``0.25``."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 0:
        return _number(float(array), decimals)
    items = [_number(float(v), decimals) for v in array.ravel()[:12]]
    return "[" + ", ".join(items) + (", ...]" if array.size > 12 else "]")


def _number(value: float, decimals: int) -> str:
    if not math.isfinite(value):
        return str(value)
    if value == int(value) and abs(value) < 1e9:
        return str(int(value))
    return f"{value:.{decimals}f}"


def kind(value: Any) -> str:
    """What ``value`` is, for a message: ``None``, ``the class `Foo```, ``a `str```, without any repr."""
    if value is None:
        return "`None`"
    if isinstance(value, type):
        return f"the class `{value.__name__}`"
    if inspect.isfunction(value) or inspect.isbuiltin(value):
        return f"the function `{value.__name__}`"
    return f"a `{type(value).__name__}`"


def shape_of(value: Any) -> str:
    """``(3, 20)`` for arrays and tensors, else the type's name."""
    shape = getattr(value, "shape", None)
    if shape is None:
        return type(value).__name__
    return str(tuple(int(n) for n in shape))


def checker(exercise: str, hint_name: str) -> Callable[[Callable[..., str]], Callable[..., CheckResult]]:
    """Wrap ``body(*answers) -> message`` into a checker that always returns a :class:`CheckResult`.

    The body raises :class:`Incorrect` or :class:`NotAttempted` to give another
    verdict. It runs with every random generator seeded (and restored after),
    warnings silenced and gradients on, so that one answer gets one verdict.
    """
    nudge = f'Stuck? `fb.checks.hint("{hint_name}")` gives a nudge.'

    def decorate(body: Callable[..., str]) -> Callable[..., CheckResult]:
        @functools.wraps(body)
        def check(*answers: Any) -> CheckResult:
            try:
                with _seeded(), warnings.catch_warnings(), torch.enable_grad():
                    warnings.simplefilter("ignore")
                    message = body(*answers)
                return CheckResult(exercise, "correct", message)
            except NotAttempted as err:
                return CheckResult(exercise, "not_attempted", f"{err} {nudge}")
            except Incorrect as err:
                return CheckResult(exercise, "incorrect", str(err))
            except StudentRaised as err:
                return CheckResult(exercise, "incorrect", f"{err.describe()} Fix that error first. {nudge}")
            except NotImplementedError as err:
                return CheckResult(
                    exercise, "not_attempted", f"Your answer raises {error_text(err)}. {nudge}"
                )
            except KeyboardInterrupt:
                raise
            except BaseException as err:  # a checker must never crash on an answer, however odd
                return CheckResult(
                    exercise, "incorrect", f"Checking your answer failed with {error_text(err)}. {nudge}"
                )

        return check

    return decorate


class _seeded:
    """Seed torch, numpy's and Python's global generators; restore the caller's state afterwards."""

    def __enter__(self) -> None:
        self.torch_rng = torch.random.fork_rng(devices=[])
        self.torch_rng.__enter__()
        self.numpy_state = np.random.get_state()
        self.python_state = random.getstate()
        torch.manual_seed(SEED)
        np.random.seed(SEED)
        random.seed(SEED)

    def __exit__(self, *exc: object) -> None:
        np.random.set_state(self.numpy_state)
        random.setstate(self.python_state)
        self.torch_rng.__exit__(None, None, None)
