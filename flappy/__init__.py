"""flappy: behavior cloning on a small physics-based Flappy Bird task.

The support package of the notebook series: ``import flappy as fb``.
Importing it registers the environment id ``flappy/FlappyBird-v0``.
"""

import importlib

import gymnasium as gym

from flappy import recipes
from flappy.dagger import dagger
from flappy.data import ACTION_CHUNK, EXECUTE_STEPS, Demos, collect_demos, window_chunks
from flappy.env import MAX_STEPS, FlappyBirdEnv
from flappy.evaluate import EvalResult, evaluate, evaluate_expert, predict
from flappy.expert import DeterministicExpert, Expert
from flappy.flow import FlowMatchingPolicy, flow_matching_loss
from flappy.losses import mse_loss
from flappy.policies import BCPolicy
from flappy.rollout import Episode
from flappy.train import History, train
from flappy.vector_env import FlappyBirdVectorEnv

__version__ = "0.1.0"

ENV_ID = "flappy/FlappyBird-v0"

if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="flappy.env:FlappyBirdEnv",
        vector_entry_point="flappy.vector_env:FlappyBirdVectorEnv",
        max_episode_steps=MAX_STEPS,
    )

# Imported on first use, so that `python -m flappy` and the tests of the core do
# not pay for matplotlib and ipywidgets: fb.plots, fb.widgets, fb.checks, fb.exercises, fb.figures,
# and fb.controls (the committed measurements), fb.crashes (where an episode crashed).
_LAZY_MODULES = {"checks", "controls", "crashes", "exercises", "figures", "plots", "widgets"}


def __getattr__(name: str):
    if name in _LAZY_MODULES:
        return importlib.import_module(f"flappy.{name}")
    raise AttributeError(f"module 'flappy' has no attribute {name!r}")


__all__ = [
    "ACTION_CHUNK",
    "BCPolicy",
    "ENV_ID",
    "EXECUTE_STEPS",
    "MAX_STEPS",
    "Demos",
    "Episode",
    "EvalResult",
    "History",
    "DeterministicExpert",
    "Expert",
    "FlappyBirdEnv",
    "FlappyBirdVectorEnv",
    "FlowMatchingPolicy",
    "collect_demos",
    "dagger",
    "evaluate",
    "evaluate_expert",
    "flow_matching_loss",
    "mse_loss",
    "predict",
    "recipes",
    "train",
    "window_chunks",
]
