"""Checks of the public arguments: one rule and one message for each kind.

Every public function of the package checks what it is given once, at its
edge, with these, so that a slip gets the same clear error wherever it is made.
"""

from __future__ import annotations

import argparse
import math
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from flappy.chunking import ACTION_CHUNK

MAX_SEED = 2**32 - 1  # numpy and torch both accept seeds in [0, 2**32)
RENDER_MODES = (None, "rgb_array")  # the envs draw frames with numpy, or not at all


def positive_int(name: str, value: object, *, or_none: bool = False) -> int:
    """``value`` as an int if it is a whole number >= 1 (a bool is not), else a ValueError naming ``name``.

    With ``or_none``, None is allowed too (and returned).
    """
    if or_none and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise ValueError(f"{name} must be a positive integer{', or None' if or_none else ''}, got {value!r}")
    return int(value)


def count(name: str, value: object) -> int:
    """``value`` as an int if it is a whole number >= 0 (a bool is not), else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 0:
        raise ValueError(f"{name} must be a whole number >= 0, got {value!r}")
    return int(value)


def seed(name: str, value: object, room: int = 0, *, or_none: bool = False) -> int:
    """``value`` as an int if it is a whole number in [0, 2**32 - room), else a ValueError naming ``name``.

    ``room`` is how far the function counts up from it (``seed + i`` for
    episode ``i``, ``seed + k`` for round ``k``): every derived seed must be a
    seed too. With ``or_none``, None is allowed too (and returned).
    """
    if or_none and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, Integral) or not 0 <= value <= MAX_SEED:
        raise ValueError(f"{name} must be an integer in [0, 2**32){', or None' if or_none else ''}, got {value!r}")
    if value + room > MAX_SEED:
        raise ValueError(f"{name} must be an integer in [0, 2**32 - {room}) here, since {name} + {room} seeds part "
                         f"of the run too, got {value!r}")
    return int(value)


def seeds_text(seeds: list[int]) -> str:
    """Training seeds as the command line spells them: ``"3"``, a range ``"0-4"``, or a list ``"0,2,5"``."""
    seeds = list(seeds)
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def positive_float(name: str, value: object) -> float:
    """``value`` as a float if it is a finite number > 0, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def actions(name: str, value: object) -> np.ndarray:
    """``value`` as a float64 array if it is a real number or an array of them, all finite; else a ValueError.

    Bools, strings, complex numbers, dicts and None are refused (``np.asarray``
    would turn ``"0.5"`` or ``True`` into a number silently); a torch tensor is
    read without its gradient.
    """
    if callable(getattr(value, "detach", None)):  # a torch tensor, perhaps one with requires_grad
        value = value.detach().cpu().numpy()
    allowed = f"{name} must be a real number in [0, 1] or an array of them (not a bool, string or complex)"
    if isinstance(value, (str, bytes, dict, set)) or value is None:
        raise ValueError(f"{allowed}, got {value!r}")
    try:
        array = np.asarray(value)
    except (ValueError, TypeError):
        raise ValueError(f"{allowed}, got {value!r}") from None
    if array.dtype.kind not in "iuf":
        raise ValueError(f"{allowed}, got {value!r}")
    array = array.astype(np.float64)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite numbers in [0, 1], got {array[~np.isfinite(array)][:3]}")
    return array


def step_targets(name: str, value: object, num_envs: int | None) -> np.ndarray:
    """An env step's action as ``(n,)`` float64 targets clamped to [0, 1], else a ValueError saying what to pass.

    One target for the single env (``num_envs`` None: a float or shape ``(1,)``),
    one per sub-env for the vector env (``(num_envs,)`` or ``(num_envs, 1)``);
    a whole chunk is refused with how to execute it one step at a time.
    """
    a = actions(name, value)
    if num_envs is None:
        if a.size != 1:
            raise ValueError(
                f"step takes one target y in [0, 1] (a float, or shape (1,)), got shape "
                f"{a.shape}; to execute an action chunk, pass its targets to step one at a time"
            )
        a = a.reshape(1)
    elif a.shape not in ((num_envs,), (num_envs, 1)):
        raise ValueError(
            f"step takes one target per sub-env, shape ({num_envs},) or ({num_envs}, 1), got "
            f"shape {a.shape}; to execute action chunks, pass column k of the (num_envs, {ACTION_CHUNK}) "
            "chunks at the k-th step"
        )
    return np.clip(a.reshape(-1), 0.0, 1.0)


def render_mode(name: str, value: object) -> str | None:
    """``value`` if it is a render mode of the envs (None or ``"rgb_array"``), else a ValueError naming ``name``."""
    if value not in RENDER_MODES:
        raise ValueError(f"{name} must be None or 'rgb_array', got {value!r}")
    return value


def policy_module(name: str, value: object) -> object:
    """``value`` if it is a float32 torch module (its parameters are), else a ValueError saying what to pass.

    The series' states and chunks are float32; a float64 module (``.double()``)
    would fail deep inside torch with a dtype mismatch.
    """
    import torch
    from torch import nn

    instance(name, value)
    if not isinstance(value, nn.Module):
        raise ValueError(f"{name} must be a torch nn.Module mapping states (B, 4) to chunks (B, T), "
                         f"got {type(value).__name__}")
    dtypes = {p.dtype for p in value.parameters()} - {torch.float32}
    if dtypes:
        raise ValueError(f"{name} has {', '.join(sorted(str(d) for d in dtypes))} parameters, but the series works "
                         f"in float32: pass {name}.float()")
    return value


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
