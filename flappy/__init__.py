"""flappy: behavior cloning on a small physics-based Flappy Bird task.

The support package of the notebook series: ``import flappy as fb``.

Every name below is imported on first use (``fb.train`` loads :mod:`flappy.train`,
``fb.plots`` the plots), so that the tools that need neither torch nor Gymnasium
(``python -m flappy.exercises``, ``python -m flappy.slides``) load neither.
The environment id ``flappy/FlappyBird-v0`` (``fb.ENV_ID``) is registered with
Gymnasium by :mod:`flappy.env`: at ``import flappy`` when Gymnasium is loaded
already (``import gymnasium`` first, as notebook 01 does), else on the first use
of ``fb.ENV_ID``, an env, or anything that steps one.
"""

import importlib
import importlib.util
import sys
import types

__version__ = "0.1.0"

# name -> the module that holds it (one home per name; this table only points there)
_HOMES = {
    "ACTION_CHUNK": "chunking",
    "EXECUTE_STEPS": "chunking",
    "BCPolicy": "policies",
    "Demos": "data",
    "collect_demos": "data",
    "window_chunks": "data",
    "DeterministicExpert": "expert",
    "Expert": "expert",
    "ENV_ID": "env",
    "MAX_STEPS": "env",
    "FlappyBirdEnv": "env",
    "FlappyBirdVectorEnv": "vector_env",
    "Episode": "rollout",
    "EvalResult": "evaluate",
    "evaluate": "evaluate",
    "evaluate_expert": "evaluate",
    "predict": "evaluate",
    "FlowMatchingPolicy": "flow",
    "flow_matching_loss": "flow",
    "History": "train",
    "train": "train",
    "dagger": "dagger",
    "mse_loss": "losses",
}

if "gymnasium" in sys.modules:  # registering then costs nothing, and gym.make("flappy/FlappyBird-v0") works at once
    importlib.import_module("flappy.env")


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(importlib.import_module(f"flappy.{_HOMES[name]}"), name)
    if not name.startswith("_") and importlib.util.find_spec(f"flappy.{name}") is not None:
        return importlib.import_module(f"flappy.{name}")  # a module: fb.recipes, fb.plots, fb.checks, fb.env, ...
    raise AttributeError(f"module 'flappy' has no attribute {name!r}")


class _Package(types.ModuleType):
    """This package, where ``fb.train``, ``fb.evaluate`` and ``fb.dagger`` stay the functions.

    Importing a submodule binds it to its name on the package, which would hide
    the function of that name; those three names are looked up in their homes instead.
    """

    def __setattr__(self, name: str, value: object) -> None:
        if not (name in _HOMES and isinstance(value, types.ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])


__all__ = sorted(_HOMES) + ["recipes"]
