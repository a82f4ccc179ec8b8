"""The controls behind the series' claims, each over training seeds 0-4, in one committed file.

Introduced in notebook 03. A claim such as "more data would not change it" or
"executing fewer targets helps" is an experiment: the same recipe with one
thing changed, trained on every seed of :data:`SEEDS` and evaluated with the
protocol (50 episodes from seed 1000). Computing them all takes minutes, so
``python -m flappy.controls`` (``make controls``) writes them once into
``measurements/controls.json``, the notebooks read that file
(:func:`load`, :func:`table`, :func:`compare`); each control is run by
:mod:`flappy.control_runs`. ``python -m flappy.controls --check [NAME ...]`` recomputes seed 0 of every
control (or those named), failing where the file differs: 6.5 min here, 4 of them ``course_recipe``.

| control | what changes | read in notebook |
|---|---|---|
| ``execute`` | executing 1, 5, 10 or 20 of the 20 predicted targets | 03 |
| ``chunk`` | predicting k targets and executing k / 2 (k = 1: single-step BC) | 03 |
| ``data`` | 5, 10 or 50 demo episodes, 10 trained as long as 50, the notes' recipe (5 episodes, 30 of 64) | 05, 06 |
| ``unimodal`` | demos from the expert that always takes the upper gap | 06 |
| ``flow_data`` | flow matching on 10 or 50 demo episodes, both modes | 07, README |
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
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flappy import control_runs, files, measures
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED

SEEDS = (0, 1, 2, 3, 4)
PATH = Path(__file__).resolve().parent.parent / "measurements" / "controls.json"


CONTROLS: dict[str, Callable[[int], dict]] = {
    "execute": control_runs.execute_control,
    "chunk": control_runs.chunk_control,
    "data": control_runs.data_control,
    "unimodal": control_runs.unimodal_control,
    "flow_data": control_runs.flow_data_control,
    "dagger": control_runs.dagger_control,
    "methods": control_runs.methods_control,
    "classes": control_runs.classes_control,
    "trap_anatomy": control_runs.trap_anatomy_control,
    "course_recipe": control_runs.course_recipe_control,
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
    """Control ``name`` as a :func:`compare` table, one line per summary row whose label contains ``only``."""
    return compare({row: (name, row) for row, runs in rows(name).items() if only in row and isinstance(runs[0], dict)})


def compare(picked: dict[str, tuple[str, str]]) -> str:
    """Rows of any controls side by side, ``{label: (control, row)}`` (notebook 07: methods at equal data): the
    mean over seeds ± their std, each seed's mean, and the crashes over all seeds, in the wall and elsewhere."""
    controls = load()["controls"]
    for name, row in picked.values():
        if row not in controls.get(name, {}):
            raise ValueError(f"no row {row!r} in control {name!r}; its rows: {'; '.join(controls.get(name, {}))}"
                             if name in controls else f"no control {name!r}; the controls: {', '.join(controls)}")
    header = "seeds " + ", ".join(map(str, SEEDS))
    width = max(len(header), *(len(label) for label in picked))
    lines = [f"{header:<{width}}  {'mean ± std':<10}   {'each seed':<24}   "
             "crashes (wall)"]
    for label, (name, row) in picked.items():
        runs = controls[name][row]
        mean, std = spread(runs)
        seeds = " ".join(f"{run['mean']:4.0f}" for run in runs)
        total, wall = sum(run["crashes"] for run in runs), sum(run["crash_causes"]["between_gaps"] for run in runs)
        lines.append(f"{label:<{width}}  {mean:4.0f} ± {std:3.0f}   {seeds}   {total:3d} ({wall:3d})")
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


CROSS_CPU = 0.05  # relative: how far another CPU's rounding moved seed 0's numbers, measured (see check)


def fingerprint() -> str:
    """What this machine's torch computes, hashed: a few Adam steps of the recipe's network at the controls' shapes.

    Two machines with the same fingerprint give the controls' numbers to the last digit. Another CPU's SIMD
    kernels (or ``ATEN_CPU_CAPABILITY``) round some shapes differently, and a training of thousands of steps
    carries the difference into the scores: a few steps in a hundred (measured in :func:`check`)."""
    import hashlib

    import torch

    from flappy.cpu import small_net_cpu
    from flappy.policies import BCPolicy

    digest = hashlib.sha256()
    with small_net_cpu():
        for chunk, batch in ((1, 64), (20, 256), (40, 2048)):
            torch.manual_seed(0)
            policy, data = BCPolicy(action_dim=chunk), torch.Generator().manual_seed(1)
            states, targets = torch.rand(batch, 4, generator=data), torch.rand(batch, chunk, generator=data)
            optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
            for _ in range(5):
                optimizer.zero_grad()
                loss = ((policy(states) - targets) ** 2).mean()
                loss.backward()
                optimizer.step()
            digest.update(b"".join(p.detach().numpy().tobytes() for p in policy.parameters()))
    return digest.hexdigest()[:16]


def _mean(value) -> float | None:
    """The number a row stands for: a summary's ``"mean"``, or the value itself."""
    value = value.get("mean") if isinstance(value, dict) else value
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None


def _moved(fresh, runs: list) -> float | None:
    """How far seed 0's fresh row moved, in units of what another CPU may move it (above 1: too far), or None if
    the row holds no numbers. It may stay within :data:`CROSS_CPU` of the file's seed-0 value, or, for a row whose
    seeds scatter (DAgger with the demos' labels is chaotic: rounding moves it as a new seed would), within two of
    the other seeds' spreads of their mean: whichever allows more."""
    means = [_mean(run) for run in runs]
    now = _mean(fresh)
    if now is None or None in means:
        return None
    near_seed = abs(now - means[0]) / (CROSS_CPU * abs(means[0])) if means[0] else np.inf * (now != means[0])
    others = means[1:]  # seed 0 itself left out: a tampered seed 0 must not widen its own allowance
    spread = 2 * float(np.std(others)) if others else 0.0
    near_seeds = abs(now - float(np.mean(others))) / spread if spread else np.inf
    return float(min(near_seed, near_seeds))


def check(names: list[str]) -> int:
    """Recompute seed 0 of each named control, print its verdict and seconds, return 1 if any differs from the file.

    On the machine that computed a control (the same :func:`fingerprint`) every number must match to the last
    digit. On another, each row's mean may move by :data:`CROSS_CPU`, or stay within two spreads over seeds
    (:func:`_moved`): a change of code that matters moves more; another CPU's rounding moved less (measured with
    ``ATEN_CPU_CAPABILITY=default``: at most 0.56 of the allowance, DAgger with the demos' labels)."""
    data = json.loads(PATH.read_text(encoding="utf-8")) if PATH.exists() else {}
    stored, here = data.get("controls", {}), fingerprint()
    stale = []
    for name in names:
        start = time.perf_counter()
        fresh = json.loads(json.dumps(measure(name, seeds=SEEDS[:1])))  # as the file holds it: lists, str keys
        kept = stored.get(name, {})
        same = data.get("fingerprints", {}).get(name) == here
        moved = {row: None if same or row not in kept else _moved(fresh[row][0], kept[row]) for row in fresh}
        bad = [row for row in [*fresh, *(r for r in kept if r not in fresh)] if row not in fresh or row not in kept
               or (fresh[row] != kept[row][:1] if moved[row] is None else moved[row] > 1)]
        worst = max((m for m in moved.values() if m is not None), default=0.0)
        verdict = ("matches" if same else f"matches on another CPU than the file's (moved {worst:.2f} of what "
                   "it may)") if not bad else f"differs at rows {bad}" if name in stored else "is not in the file"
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
        data.setdefault("fingerprints", {})[name] = fingerprint()  # the machine's rounding, for --check
        print(f"{name}: {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
        PATH.parent.mkdir(parents=True, exist_ok=True)
        files.write_text(PATH, json.dumps(data, indent=1) + "\n")  # each control lands whole, as it finishes
    return 0


if __name__ == "__main__":
    sys.exit(files.run_tool("python -m flappy.controls", main))
