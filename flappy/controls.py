"""The controls behind the series' claims, each over training seeds 0-4, in one committed file.

Introduced in notebook 03. A claim such as "more data would not change it" or
"executing fewer targets helps" is an experiment: the same recipe with one
thing changed, trained on every seed of :data:`SEEDS` and evaluated with the
protocol (50 episodes from seed 1000). Computing them all takes minutes, so
``python -m flappy.controls`` (``make controls``) writes them once into
``measurements/controls.json``, the notebooks read that file
(:func:`load`, :func:`table`); ``python -m flappy.controls --check [NAME ...]`` recomputes seed 0 of every
control (or those named), failing where the file differs: 6.5 min here, 4 of them ``course_recipe``.

| control | what changes | read in notebook |
|---|---|---|
| ``execute`` | executing 1, 5, 10 or 20 of the 20 predicted targets | 03 |
| ``chunk`` | predicting k targets and executing k / 2 (k = 1: single-step BC) | 03 |
| ``data`` | 5, 10 or 50 demo episodes, 10 trained as long as 50, the notes' recipe (5 episodes, 30 of 64) | 05, 06 |
| ``unimodal`` | demos from the expert that always takes the upper gap | 06 |
| ``flow_data`` | flow matching on 10 or 50 demo episodes | 07 |
| ``dagger`` | DAgger's relabeller, and whether the demos' own labels are kept | 07 |
| ``methods`` | every method's recipe on both modes (the README's results table) | 07 |
| ``classes`` | BC on scripted classes' flights: agreed on one gap, split between them, each with bad flights | 06 |
| ``trap_anatomy`` | nothing: the recipe's trap measured (:mod:`flappy.measures`, :func:`trap_anatomy_table`) | 06 |
| ``course_recipe`` | the lecture course's ``main.py``: 500 demo episodes, 100 epochs of batch 2048 | 06 |
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flappy import classroom, crashes, files, measures
from flappy.chunking import ACTION_CHUNK
from flappy.dagger import dagger
from flappy.data import Demos, demos_from_episodes, run_expert
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult, evaluate
from flappy.expert import DeterministicExpert, Expert
from flappy.losses import mse_loss
from flappy.policies import BCPolicy
from flappy.recipes import DEMO_EPISODES, FLOW_DEMO_EPISODES, bc_recipe, dagger_recipe, flow_recipe
from flappy.train import DEFAULT_BATCH_SIZE, DEFAULT_EPOCHS, train

SEEDS = (0, 1, 2, 3, 4)
MODES = ("easy", "hard")
PATH = Path(__file__).resolve().parent.parent / "measurements" / "controls.json"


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
    for episodes in (DEMO_EPISODES, FLOW_DEMO_EPISODES):
        run = flow_recipe("hard", demo_episodes=episodes, seed=seed, record=True)
        label = f"hard, flow, {episodes} episodes" + (" (recipe)" if episodes == FLOW_DEMO_EPISODES else "")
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


CONTROLS: dict[str, Callable[[int], dict]] = {
    "execute": execute_control,
    "chunk": chunk_control,
    "data": data_control,
    "unimodal": unimodal_control,
    "flow_data": flow_data_control,
    "dagger": dagger_control,
    "methods": methods_control,
    "classes": classes_control,
    "trap_anatomy": trap_anatomy_control,
    "course_recipe": course_recipe_control,
}


def measure(name: str, seeds: tuple[int, ...] = SEEDS) -> dict:
    """Run control ``name`` on every seed: ``{row: [summary of seed 0, of seed 1, ...]}``."""
    per_seed = [CONTROLS[name](seed) for seed in seeds]
    return {row: [runs[row] for runs in per_seed] for row in per_seed[0]}


@functools.cache
def load(path: Path = PATH) -> dict:
    """The committed measurements: ``{"seeds": [...], "controls": {name: {row: [per-seed summaries]}}}``."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def rows(name: str) -> dict[str, list[dict]]:
    """Control ``name``'s rows, each a list of per-seed summaries (seeds as in :data:`SEEDS`)."""
    return load()["controls"][name]


def spread(runs: list[dict], key: str = "mean") -> tuple[float, float]:
    """Mean and (population) std over seeds of one value of the per-seed summaries."""
    values = np.array([run[key] for run in runs], dtype=np.float64)
    return float(values.mean()), float(values.std())


def where_share(runs: list[dict], where: str) -> tuple[int, int]:
    """How many of the crashes over all seeds were at ``where`` (a key of :func:`crashes.crash_table`
    or a prefix such as ``"pipe 0"``), and the crashes in all."""
    total = sum(run["crashes"] for run in runs)
    hits = sum(n for run in runs for key, n in run["where"].items() if key.startswith(where))
    return hits, total


def table(name: str, only: str = "") -> str:
    """Control ``name`` as a small text table, one line per row whose label contains ``only``: the mean
    over seeds ± their std, each seed's mean, and the crashes over all seeds, in the wall and elsewhere."""
    picked = {row: runs for row, runs in rows(name).items() if only in row and isinstance(runs[0], dict)}
    width = max(len(row) for row in picked)
    lines = [f"{'seeds ' + ', '.join(map(str, SEEDS)):<{width}}  {'mean ± std':<10}   {'each seed':<24}   "
             "crashes (wall)"]
    for row, runs in picked.items():
        mean, std = spread(runs)
        seeds = " ".join(f"{run['mean']:4.0f}" for run in runs)
        total = sum(run["crashes"] for run in runs)
        wall = sum(run["crash_causes"]["between_gaps"] for run in runs)
        lines.append(f"{row:<{width}}  {mean:4.0f} ± {std:3.0f}   {seeds}   {total:3d} ({wall:3d})")
    return "\n".join(lines)


def sites(name: str, row: str) -> dict[str, int]:
    """Where the crashes of one row happened, summed over seeds (keys of :func:`flappy.crashes.crash_table`)."""
    total: dict[str, int] = {}
    for run in rows(name)[row]:
        for key, n in run["where"].items():
            total[key] = total.get(key, 0) + n
    return dict(sorted(total.items()))


def sites_text(name: str, row: str, width: int = 86) -> str:
    """:func:`sites` as wrapped text: ``"pipe 0 wall 45, later double wall 191, ..."``."""
    words = ", ".join(f"{site} {count}" for site, count in sites(name, row).items())
    return textwrap.fill(f"{row}: {words}", width, subsequent_indent="    ")


def trap_anatomy_table(only: str = "") -> str:
    """The ``trap_anatomy`` control as a text table: one line per seed, then the mean, min and max over seeds,
    one column per :data:`flappy.measures.TRAP_COLUMNS` entry whose name contains ``only`` (``"BC"``, ``"loss"``)."""
    return measures.seeds_table({short: rows("trap_anatomy")[row] for short, row in measures.TRAP_COLUMNS.items()
                                 if only in short}, SEEDS)


def check(names: list[str]) -> int:
    """Recompute seed 0 of each named control, print its verdict and seconds, return 1 if any differs from the file.
    Exact, as the file was computed on this machine with torch on one thread (:mod:`flappy.cpu`): the same bits."""
    stored = json.loads(PATH.read_text(encoding="utf-8"))["controls"] if PATH.exists() else {}
    stale = []
    for name in names:
        start = time.perf_counter()
        fresh = json.loads(json.dumps(measure(name, seeds=SEEDS[:1])))  # as the file holds it: lists, str keys
        kept = {row: runs[:1] for row, runs in stored.get(name, {}).items()}
        bad = [row for row in [*fresh, *(r for r in kept if r not in fresh)] if fresh.get(row) != kept.get(row)]
        verdict = "matches" if not bad else f"differs at rows {bad}" if name in stored else "is not in the file"
        print(f"{name}: {verdict} ({time.perf_counter() - start:.0f} s)", flush=True)
        stale += [name] if bad else []
    if stale:
        print(f"{PATH} is stale for {', '.join(stale)}: run `make controls` "
              f"(or `python -m flappy.controls {' '.join(stale)}`)", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flappy.controls", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"controls to recompute (default all): {', '.join(CONTROLS)}")
    parser.add_argument("--check", action="store_true", help="recompute seed 0 of the named controls (default "
                        "all) and fail if the committed file disagrees")
    args = parser.parse_args(argv)
    unknown = [name for name in args.names if name not in CONTROLS]
    if unknown:
        parser.error(f"unknown control {unknown[0]!r}; choose from {', '.join(CONTROLS)}")
    if args.check:
        return check(args.names or list(CONTROLS))
    data = json.loads(PATH.read_text(encoding="utf-8")) if PATH.exists() else {"controls": {}}
    data.update(seeds=list(SEEDS), eval={"episodes": EVAL_EPISODES, "seed": EVAL_SEED},
                command="python -m flappy.controls")
    for name in args.names or CONTROLS:
        start = time.perf_counter()
        data["controls"][name] = measure(name)
        print(f"{name}: {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
        PATH.parent.mkdir(parents=True, exist_ok=True)
        files.write_text(PATH, json.dumps(data, indent=1) + "\n")  # each control lands whole, as it finishes
    return 0


if __name__ == "__main__":
    sys.exit(files.run_tool("python -m flappy.controls", main))
