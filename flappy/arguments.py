"""Checks of the public arguments: one rule and one message for each kind.

Every public function of the package checks what it is given once, at its
edge, with these, so that a slip gets the same clear error wherever it is made.
"""

from __future__ import annotations

import argparse
import math
from numbers import Integral, Real
from pathlib import Path

MAX_SEED = 2**32 - 1  # numpy and torch both accept seeds in [0, 2**32)


def positive_int(name: str, value: object) -> int:
    """``value`` as an int if it is a whole number >= 1, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def seed(name: str, value: object, room: int = 0) -> int:
    """``value`` as an int if it is a whole number in [0, 2**32 - room), else a ValueError naming ``name``.

    ``room`` is how far the function counts up from it (``seed + i`` for
    episode ``i``, ``seed + k`` for round ``k``): every derived seed must be a seed too.
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or not 0 <= value <= MAX_SEED:
        raise ValueError(f"{name} must be an integer in [0, 2**32), got {value!r}")
    if value + room > MAX_SEED:
        raise ValueError(f"{name} must be an integer in [0, 2**32 - {room}) here, since {name} + {room} seeds part "
                         f"of the run too, got {value!r}")
    return int(value)


def positive_float(name: str, value: object) -> float:
    """``value`` as a float if it is a finite number > 0, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def instance(name: str, value: object) -> object:
    """``value`` unless it is a class (``BCPolicy`` where ``BCPolicy()`` was meant): then a ValueError saying so."""
    if isinstance(value, type):
        raise ValueError(f"pass a {name} object, not the class: {value.__name__}() with parentheses")
    return value


def path_type(text: str) -> Path:
    """argparse type of a path: an empty one (``--dst ''``, which would mean the current folder) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a path, got an empty one ''")
    return Path(text)
