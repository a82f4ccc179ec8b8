"""How each control of :mod:`flappy.controls` is run: one function a control, a training seed in, its rows out.

Introduced in notebook 03 with the controls. Each function trains the series' recipe
with one thing changed (:func:`bc`), evaluates it with the protocol (50 episodes from
seed 1000) and keeps what the notebooks read (:func:`summary`). The registry, the
committed file and its check are in :mod:`flappy.controls`.
"""

from __future__ import annotations

import functools
import tempfile
from pathlib import Path

import numpy as np

from flappy import classroom, crashes, measures
from flappy.chunking import ACTION_CHUNK
from flappy.dagger import dagger
from flappy.data import Demos, demos_from_episodes, run_expert
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult, evaluate
from flappy.expert import DeterministicExpert, Expert
from flappy.losses import mse_loss
from flappy.policies import BCPolicy
from flappy.recipes import DEMO_EPISODES, FLOW_DEMO_EPISODES, bc_recipe, dagger_recipe, flow_recipe
from flappy.train import DEFAULT_BATCH_SIZE, DEFAULT_EPOCHS, train

MODES = ("easy", "hard")


def summary(result: EvalResult) -> dict:
    """One evaluation as the file keeps it: mean, std, crash causes and where the crashes were."""
    where = crashes.crash_table(result.episodes) if result.episodes is not None else {}
    offsets = crashes.offset_at_commit(result.episodes) if result.episodes is not None else np.zeros(0)
    return {
        "mean": round(result.mean, 2),
        "std": round(result.std, 2),
        "crashes": result.crashes,
        "crash_causes": dict(result.crash_causes),
        "where": where,
        "offset_at_pipe0": round(float(offsets.mean()), 1) if len(offsets) else None,
    }


def bc(difficulty: str, seed: int, episodes: int = DEMO_EPISODES, epochs: int = DEFAULT_EPOCHS,
       batch_size: int = DEFAULT_BATCH_SIZE, chunk: int = ACTION_CHUNK, expert: Expert | None = None) -> BCPolicy:
    """BC with MSE as the recipe trains it, with one thing changed: a trained ``BCPolicy``."""
    expert = Expert(difficulty, seed=seed) if expert is None else expert
    demos = demos_from_episodes(run_expert(expert, episodes, seed), difficulty, chunk=chunk)
    policy = BCPolicy(action_dim=chunk)
    train(policy, mse_loss, demos, epochs=epochs, batch_size=batch_size, seed=seed, progress=False)
    return policy


def scored(policy, difficulty: str, chunk: int = ACTION_CHUNK, execute: int | None = None) -> dict:
    execute = max(chunk // 2, 1) if execute is None else execute
    return summary(evaluate(policy, difficulty, episodes=EVAL_EPISODES, seed=EVAL_SEED, chunk=chunk,
                            execute=execute, record=True))


def execute_control(seed: int) -> dict:
    rows = {}
    for mode in MODES:
        policy = bc(mode, seed)
        for k in (1, 5, 10, 20):
            rows[f"{mode}, execute {k} of 20"] = scored(policy, mode, execute=k)
    return rows


def chunk_control(seed: int) -> dict:
    rows = {}
    for mode in MODES:
        for k in (1, 4, 10, 20, 40):
            rows[f"{mode}, predict {k}, execute {max(k // 2, 1)}"] = scored(bc(mode, seed, chunk=k), mode, chunk=k)
    return rows


DATA_RECIPES = {  # label: (demo episodes, epochs, batch size)
    "5 episodes": (5, DEFAULT_EPOCHS, DEFAULT_BATCH_SIZE),
    "10 episodes (recipe)": (DEMO_EPISODES, DEFAULT_EPOCHS, DEFAULT_BATCH_SIZE),
    "50 episodes": (50, DEFAULT_EPOCHS, DEFAULT_BATCH_SIZE),
    "10 episodes, 75 epochs": (DEMO_EPISODES, 75, DEFAULT_BATCH_SIZE),  # the 50 episodes' number of steps
    "notes' recipe": (5, 30, 64),  # the lecture notes' homework: 5 episodes, 30 epochs of batch 64
}


def data_control(seed: int) -> dict:
    rows = {}
    for mode in MODES:
        for label, (episodes, epochs, batch_size) in DATA_RECIPES.items():
            policy = bc(mode, seed, episodes=episodes, epochs=epochs, batch_size=batch_size)
            rows[f"{mode}, {label}"] = scored(policy, mode)
    return rows


def unimodal_control(seed: int) -> dict:
    policy = bc("hard", seed, expert=DeterministicExpert("hard"))
    return {"hard, unimodal demos (always the upper gap)": scored(policy, "hard")}


def flow_data_control(seed: int) -> dict:
    rows = {}
    for mode in MODES:
        for episodes in (DEMO_EPISODES, FLOW_DEMO_EPISODES):
            run = flow_recipe(mode, demo_episodes=episodes, seed=seed, record=True)
            label = f"{mode}, flow, {episodes} episodes" + (" (recipe)" if episodes == FLOW_DEMO_EPISODES else "")
            rows[label] = summary(run.result)
    return rows


def dagger_control(seed: int) -> dict:
    start = bc_recipe("hard", seed=seed, eval_episodes=None)
    rows = {}
    for label, relabeler, relabel_demos in [
        ("deterministic", "deterministic", True),
        ("stochastic", "stochastic", True),
        ("demo labels kept", "deterministic", False),  # the deterministic relabeller beside the demos' own labels
    ]:
        run = dagger(start.policy, start.demos, relabeler, relabel_demos=relabel_demos, seed=seed)
        final = evaluate(run.policy, "hard", episodes=EVAL_EPISODES, seed=EVAL_SEED, record=True)
        rows[f"hard, DAgger, {label}"] = {**summary(final), "round_means": [round(m, 2) for m in run.means]}
    return rows


def methods_control(seed: int) -> dict:
    rows = {}
    for mode in MODES:
        rows[f"{mode}, BC"] = summary(bc_recipe(mode, seed=seed, record=True).result)
        rows[f"{mode}, flow matching"] = summary(flow_recipe(mode, seed=seed, record=True).result)
        for relabeler in ("deterministic", "stochastic"):
            run = dagger_recipe(mode, relabeler=relabeler, seed=seed)
            final = evaluate(run.policy, mode, episodes=EVAL_EPISODES, seed=EVAL_SEED, record=True)
            rows[f"{mode}, DAgger, {relabeler}"] = {**summary(final), "round_means": [round(m, 2) for m in run.means]}
    return rows


@functools.cache
def _example_demos() -> dict[str, Demos]:
    """The scripted classes' flights, flown, saved, read back and windowed once for every seed of the control."""
    folders = classroom.example_classes(Path(tempfile.mkdtemp(prefix="flappy-classes-")))
    return {label: classroom.to_demos(classroom.load_folder(folder)) for label, folder in folders.items()}


def classes_control(seed: int) -> dict:
    rows = {}
    for label, demos in _example_demos().items():
        run = bc_recipe("hard", demos=demos, seed=seed, eval_episodes=None)
        rows[f"hard, class {label.replace(' flights', '')}"] = scored(run.policy, "hard")
    return rows


def trap_anatomy_control(seed: int) -> dict:
    """Notebook 06's seed-0 facts on one seed (:func:`flappy.measures.trap_anatomy`), from the policies of the
    ``execute`` control's "hard, execute 10 of 20" and the ``data`` control's "hard, 50 episodes" (kept to show it)."""
    hard = bc_recipe("hard", seed=seed, record=True)
    more = bc_recipe("hard", demo_episodes=50, seed=seed, record=True)
    one_answer = bc("hard", seed, expert=DeterministicExpert("hard"))
    easy = bc_recipe("easy", seed=seed, eval_episodes=None)
    return {"hard, BC recipe": summary(hard.result), "hard, 50 episodes": summary(more.result),
            **measures.trap_anatomy(hard, easy, more, one_answer)}


def course_recipe_control(seed: int) -> dict:
    policy = bc("hard", seed, episodes=500, epochs=100, batch_size=2048)  # the lecture course's main.py
    return {"hard, course recipe (500 episodes, 100 epochs of batch 2048)": scored(policy, "hard")}
