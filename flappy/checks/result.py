"""The verdict of a check, and the safety net that runs a student's code.

Every checker is a function ``check_x(answer) -> CheckResult`` wrapped by
:func:`checker`, which fixes every random seed, silences warnings, and turns
anything the student's code raises into a verdict instead of a crash:
``NotImplementedError`` reads "not attempted", any other exception, ``SystemExit``
included, "incorrect" with its type and message. Only ``KeyboardInterrupt`` (the
student pressing stop) passes through. The student's code runs under a time limit
(:data:`TIME_LIMIT` seconds for a whole check, :func:`time_limit`): code that never
returns is stopped and the verdict says so, instead of hanging the kernel. A
checker called the wrong way (no answer, two answers) says how to call it.
"""

from __future__ import annotations

import functools
import inspect
import math
import random
import re
import signal
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

Status = Literal["correct", "incorrect", "not_attempted"]
STATUSES = ("correct", "incorrect", "not_attempted")
_LABELS = {"correct": "correct", "incorrect": "incorrect", "not_attempted": "not attempted yet"}
_ICONS = {"correct": "\u2705", "incorrect": "\u274c", "not_attempted": "\u270f\ufe0f"}
SEED = 0  # every checker draws its data and the student's parameters from this seed
# Seconds a whole check may spend in the student's code: a right answer needs well under one, even on a
# loaded 2-core machine; a loop that never ends is stopped here instead of hanging the kernel.
TIME_LIMIT = 15.0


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


class TimedOut(BaseException):  # noqa: N818  (not an error of the checker: the student's code ran too long)
    """Raised into the student's code when the check's time limit is over."""

    def __init__(self, seconds: float):
        super().__init__(f"stopped after {seconds:g} s")
        self.seconds = seconds
        self.what = "Your code"


_limited = threading.local()


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise :class:`TimedOut` into whatever runs after ``seconds`` (on the main thread, with SIGALRM).

    A Jupyter kernel runs cells on its main thread, where ``signal.setitimer`` can
    interrupt a loop that never returns. Elsewhere (a thread, or a platform without
    SIGALRM) nothing can interrupt Python code, so there is no limit: :func:`checker`
    then waits for the check in a helper thread instead. Nested limits keep the outer one.
    """
    usable = threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
    if not usable or getattr(_limited, "active", False):
        yield
        return

    def alarm(signum: int, frame: object) -> None:
        raise TimedOut(seconds)

    previous = signal.signal(signal.SIGALRM, alarm)
    _limited.active = True
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        _limited.active = False


def _timed_out_message(seconds: float, nudge: str, what: str = "Your code") -> str:
    return (
        f"{what} was stopped after {seconds:g} s: it did not return. A right answer takes well under a "
        "second, so something in it runs forever, most often a loop whose condition never changes (a "
        "`while t < len(actions):` that never increases `t`) or a function that calls itself without end. "
        f"Fix the loop and run this cell again. {nudge}"
    )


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
    except TimedOut as err:
        if err.what == "Your code":  # the innermost call is the one that never returned
            err.what = what
        raise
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


def checker(
    exercise: str, hint_name: str, usage: str | None = None
) -> Callable[[Callable[..., str]], Callable[..., CheckResult]]:
    """Wrap ``body(*answers) -> message`` into a checker that always returns a :class:`CheckResult`.

    The body raises :class:`Incorrect` or :class:`NotAttempted` to give another
    verdict. It runs with every random generator seeded (and restored after),
    warnings silenced, gradients on and a time limit of :data:`TIME_LIMIT` s, so
    that one answer gets one verdict, and an answer that never returns one too.
    ``usage`` is how the check cell calls it, for a call with the wrong arguments.
    """
    nudge = f'Stuck? `fb.checks.hint("{hint_name}")` gives a nudge.'

    def decorate(body: Callable[..., str]) -> Callable[..., CheckResult]:
        how = f"`fb.checks.{usage or f'{body.__name__}({exercise})'}`"
        signature = inspect.signature(body)

        def judge(answers: tuple[Any, ...]) -> CheckResult:
            try:
                with _seeded(), warnings.catch_warnings(), torch.enable_grad(), time_limit(TIME_LIMIT):
                    warnings.simplefilter("ignore")
                    message = body(*answers)
                return CheckResult(exercise, "correct", message)
            except NotAttempted as err:
                return CheckResult(exercise, "not_attempted", f"{err} {nudge}")
            except Incorrect as err:
                return CheckResult(exercise, "incorrect", str(err))
            except StudentRaised as err:
                return CheckResult(exercise, "incorrect", f"{err.describe()} Fix that error first. {nudge}")
            except TimedOut as err:
                what = getattr(err, "what", "Your code")
                return CheckResult(exercise, "incorrect", _timed_out_message(err.seconds, nudge, what))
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

        @functools.wraps(body)
        def check(*answers: Any, **keywords: Any) -> CheckResult:
            try:
                signature.bind(*answers)
            except TypeError:
                bound = False
            else:
                bound = bool(answers)
            if keywords or not bound:
                given = "nothing" if not answers and not keywords else (
                    f"{len(answers) + len(keywords)} argument{'s' * (len(answers) + len(keywords) != 1)}"
                )
                return CheckResult(
                    exercise, "not_attempted",
                    f"This check was called with {given}, so it has not looked at your answer yet: call it "
                    f"with your answer itself, {how}, as the check cell does.",
                )
            if threading.current_thread() is threading.main_thread() or not hasattr(signal, "setitimer"):
                return judge(answers)
            return _in_thread(lambda: judge(answers), exercise, nudge)

        return check

    return decorate


def _in_thread(run: Callable[[], CheckResult], exercise: str, nudge: str) -> CheckResult:
    """Off the main thread no signal can stop the student's code: wait for it at most :data:`TIME_LIMIT` s."""
    done: list[CheckResult] = []
    worker = threading.Thread(target=lambda: done.append(run()), daemon=True)
    worker.start()
    worker.join(TIME_LIMIT)
    if done:
        return done[0]
    return CheckResult(
        exercise, "incorrect",
        _timed_out_message(TIME_LIMIT, nudge).replace(
            "was stopped after", "was still running (in the background: restart the kernel to end it) after"
        ),
    )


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
