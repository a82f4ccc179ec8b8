"""One experiment a student runs: one knob of a recipe, a few values, training seeds 0-4.

Introduced at the end of notebook 07, in the spirit of CS285's first homework: choose
what to change, run it over the seeds, and say what the figure shows and why.
:func:`run` trains and evaluates every (value, seed) cell with the series' own recipes
(:func:`flappy.recipes.bc_recipe`, :func:`flappy.recipes.dagger_recipe`), so each
cell's numbers are the command line's to the last digit:

| knob | what changes (the recipe's value) | the command line's option |
|---|---|---|
| ``"episodes"`` | BC's expert demo episodes (10) | ``python -m flappy bc --env hard --seeds 0-4 --episodes N`` |
| ``"epochs"`` | BC's passes over the demos (15) | ``python -m flappy bc --env hard --seeds 0-4 --epochs N`` |
| ``"execute"`` | targets BC executes of each 20 it predicts (10) | none; 10 is ``python -m flappy bc ...`` |
| ``"relabeler"`` | DAgger's relabeller: deterministic, stochastic | ``python -m flappy dagger ... --relabeler R`` |

Every cell is scored by the protocol: 50 evaluation episodes from seed 1000. The
spread over seeds is the population std (``ddof=0``) of the per-seed means, as the
command line prints it. On a 2-core laptop the default, ``run("episodes", [5, 10, 20])``,
takes about a minute and a half; an ``"execute"`` sweep trains once per seed and is
the quickest; ``"relabeler"`` runs DAgger's four rounds per cell, about 30 s each.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from flappy import arguments, checks
from flappy.chunking import ACTION_CHUNK, EXECUTE_STEPS
from flappy.controls import SEEDS
from flappy.dagger import RELABELERS
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult, evaluate
from flappy.physics import check_difficulty
from flappy.recipes import bc_recipe, dagger_recipe

DEFAULT = ("episodes", (5, 10, 20))  # notebook 07's run: about 90 s on a 2-core laptop, and it teaches the trap
STD_DDOF = 0  # the spread over seeds: the population std of the per-seed means, as `python -m flappy` prints it
ESCAPED = 800  # steps: a mean over seeds this long has got past the trap (notebook 07: both fixes > 800, BC <= 500)


@dataclass(frozen=True)
class Knob:
    """What one knob changes, in the words a table, a figure and an error message use."""

    method: str  # the recipe it changes: "BC" or "DAgger"
    axis: str  # the figure's x label
    noun: str  # "No <noun> tried gets BC past the trap"
    unit: str  # one value in words: "{} demo episodes"
    allowed: str  # the values it takes, for the error message
    flag: str | None  # the command line's option, if it has one


KNOBS = {
    "episodes": Knob("BC", "expert demo episodes BC learns from", "number of demo episodes", "{} demo episodes",
                     "positive integers (expert demo episodes; the recipe takes 10), e.g. [5, 10, 20]", "--episodes"),
    "epochs": Knob("BC", "training epochs (passes over the demos)", "number of epochs", "{} epochs",
                   "positive integers (passes over the demos; the recipe trains 15), e.g. [5, 15, 45]", "--epochs"),
    "execute": Knob("BC", f"targets executed of the {ACTION_CHUNK} predicted", "number of executed targets",
                    "{} executed targets", f"integers from 1 to {ACTION_CHUNK} (targets executed of each "
                    f"{ACTION_CHUNK}-target chunk; the recipe executes {EXECUTE_STEPS}), e.g. [1, 5, 10, 20]", None),
    "relabeler": Knob("DAgger", "DAgger's relabeller", "relabeller", "the {} relabeller",
                      f"relabellers out of {', '.join(map(repr, RELABELERS))} (always the upper gap, or a coin "
                      "flip per state)", "--relabeler"),
}


def _value(knob: str, value: object, seeds: tuple[int, ...]) -> object:
    """``value`` if knob ``knob``'s recipe takes it, checked as that recipe checks it; else None."""
    try:
        if knob == "relabeler":
            return value if isinstance(value, str) and value in RELABELERS else None
        value = arguments.positive_int(knob, value)
        if knob == "execute" and value > ACTION_CHUNK:
            return None
        if knob == "episodes":
            for seed in seeds:
                arguments.seed("seed", seed, room=value - 1)  # demo episode i is seeded seed + i
        return value
    except ValueError:
        return None


def check_experiment(knob: object, values: object, difficulty: str, seeds: object) -> tuple[tuple, tuple[int, ...]]:
    """The experiment's values and seeds if every one is something the recipe takes; else one ValueError.

    Raises:
        ValueError: naming the knobs, or what knob ``knob`` takes, before any training.
    """
    if not isinstance(knob, str) or knob not in KNOBS:
        raise ValueError(f"knob must be one of {', '.join(map(repr, KNOBS))}, got {knob!r}")
    check_difficulty(difficulty)
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or not seeds:
        raise ValueError(f"seeds must be a non-empty list of training seeds such as [0, 1, 2, 3, 4], got {seeds!r}")
    seeds = tuple(arguments.seed("seed", s) for s in seeds)
    allowed = f"the values of knob {knob!r} must be a non-empty list of {KNOBS[knob].allowed}"
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or not values:
        raise ValueError(f"{allowed}; got {values!r}")
    checked = tuple(_value(knob, v, seeds) for v in values)
    for given, value in zip(values, checked):
        if value is None:
            raise ValueError(f"{allowed}; got {given!r} in {list(values)!r}")
    for name, group in (("values", checked), ("seeds", seeds)):
        twice = sorted({v for v in group if group.count(v) > 1}, key=str)
        if twice:
            raise ValueError(f"{name} names {twice[0]!r} twice: each is run once, got {list(group)!r}")
    return checked, seeds


@dataclass
class Experiment:
    """What :func:`run` measured: one evaluation per (value, seed) cell.

    Attributes:
        knob, values, difficulty, seeds: what was run.
        results: ``results[value][j]`` is the evaluation of training seed ``seeds[j]``.
        seconds: the wall time of the run.
    """

    knob: str
    values: tuple
    difficulty: str
    seeds: tuple[int, ...]
    results: dict[object, list[EvalResult]]
    seconds: float = 0.0

    @property
    def per_seed(self) -> np.ndarray:
        """``(values, seeds)`` float64: each cell's mean episode length over the evaluation episodes."""
        return np.array([[r.mean for r in self.results[v]] for v in self.values], dtype=np.float64)

    @property
    def mean(self) -> np.ndarray:
        """``(values,)``: the mean over seeds of the per-seed means."""
        return self.per_seed.mean(axis=1)

    @property
    def std(self) -> np.ndarray:
        """``(values,)``: the population std (``ddof=0``) over seeds of the per-seed means."""
        return self.per_seed.std(axis=1, ddof=STD_DDOF)

    def crashes(self, cause: str | None = None) -> list[int]:
        """``(values,)``: crashes over all seeds' evaluation episodes (only of ``cause``, e.g. ``"between_gaps"``)."""
        return [sum(r.crashes if cause is None else r.crash_causes[cause] for r in self.results[v])
                for v in self.values]

    def label(self, value: object) -> str:
        """One value in words: ``"20 demo episodes"``, ``"the stochastic relabeller"``."""
        return KNOBS[self.knob].unit.format(value)

    def command(self, value: object) -> str | None:
        """The command line that prints this value's numbers over the same seeds, or None if it has no flag."""
        knob = KNOBS[self.knob]
        seeds = list(self.seeds)
        spelled = f"--seed{'s' if len(seeds) > 1 else ''} {arguments.seeds_text(seeds)}"
        base = f"python -m flappy {'dagger' if knob.method == 'DAgger' else 'bc'} --env {self.difficulty} {spelled}"
        if knob.flag is None:
            return base if value == EXECUTE_STEPS else None
        return f"{base} {knob.flag} {value}"

    def takeaway(self) -> str:
        """What the run shows, in one sentence: the figure's title."""
        knob, means = KNOBS[self.knob], self.mean
        if self.difficulty == "hard":
            escaped = [self.label(v) for v, m in zip(self.values, means) if m >= ESCAPED]
            if not escaped:
                return f"No {knob.noun} tried gets {knob.method} past the trap"
            if len(escaped) == len(self.values):
                return f"Every {knob.noun} tried gets {knob.method} past the trap"
            return f"{knob.method} gets past the trap only with {' or '.join(escaped)}"
        if means.max() - means.min() <= self.std.max():
            return f"On {self.difficulty}, the {knob.noun} barely matters: every mean is within the seeds' spread"
        best = self.values[int(np.argmax(means))]
        return f"On {self.difficulty}, {knob.method} flies longest with {self.label(best)}"

    def table(self) -> str:
        """Each value's per-seed means, their mean ± std and the wall crashes, and the command line for them."""
        width = max(len(self.knob), *(len(str(v)) for v in self.values))
        n = len(self.results[self.values[0]][0].lengths)
        lines = [f"{KNOBS[self.knob].method} on {self.difficulty}: mean episode length over {n} evaluation episodes",
                 f"{self.knob:>{width}}  " + "".join(f"{'seed ' + str(s):>8}" for s in self.seeds)
                 + f"  {'mean ± std':>14}  wall crashes"]
        for value, row, mean, std, wall, crashes in zip(self.values, self.per_seed, self.mean, self.std,
                                                        self.crashes("between_gaps"), self.crashes()):
            cells = "".join(f"{m:8.1f}" for m in row)
            lines.append(f"{value!s:>{width}}  {cells}  {mean:6.1f} ± {std:5.1f}  {wall:4d} of {crashes}")
        lines.append(f"std: the population std (ddof={STD_DDOF}) of the {len(self.seeds)} per-seed means; "
                     f"crashes of all {len(self.seeds)} x {n} episodes")
        commands = [c for c in map(self.command, self.values) if c is not None]
        if commands:
            lines.append(f"the same numbers: {commands[-1]}" + ("" if len(commands) == 1 else " (and so on)"))
        return "\n".join(lines)

    def __repr__(self) -> str:
        cells = ", ".join(f"{v}: {m:.0f} ± {s:.0f}" for v, m, s in zip(self.values, self.mean, self.std))
        return f"Experiment({self.knob} on {self.difficulty}, seeds {list(self.seeds)}: {cells})"


def _cell(knob: str, value: object, difficulty: str, seed: int, trained: dict) -> EvalResult:
    """One (value, seed) cell, trained and evaluated by the recipe exactly as the command line runs it."""
    if knob == "episodes":
        return bc_recipe(difficulty, demo_episodes=value, seed=seed).result
    if knob == "epochs":
        return bc_recipe(difficulty, epochs=value, seed=seed).result
    if knob == "relabeler":
        return dagger_recipe(difficulty, relabeler=value, seed=seed).result
    if seed not in trained:  # "execute": how the policy is flown, not trained, so one policy per seed
        trained.clear()
        trained[seed] = bc_recipe(difficulty, seed=seed, eval_episodes=None).policy
    return evaluate(trained[seed], difficulty, episodes=EVAL_EPISODES, seed=EVAL_SEED, execute=value)


def run(knob: str, values: Sequence, difficulty: str = "hard", seeds: Sequence[int] = SEEDS,
        progress: bool = True) -> Experiment:
    """Train and evaluate the recipe with knob ``knob`` at every value, on every training seed.

    Every value is checked before any training. Cell ``(value, seed)`` is the
    command line's run with that option and seed (:meth:`Experiment.command`).

    Args:
        knob: ``"episodes"``, ``"epochs"``, ``"execute"`` or ``"relabeler"`` (:data:`KNOBS`).
        values: the knob's values, e.g. ``[5, 10, 20]`` demo episodes.
        difficulty: ``"hard"`` (the trap) or ``"easy"``.
        seeds: the training seeds, 0-4 by default.
        progress: one progress bar over the cells (``TQDM_DISABLE=1`` hides it).

    Returns:
        :class:`Experiment`: ``.per_seed (values, seeds)``, ``.mean``, ``.std``, ``.table()``.

    Raises:
        ValueError: for an unknown knob, no values, or a value the recipe refuses, naming what is allowed.
    """
    values, seeds = check_experiment(knob, values, difficulty, seeds)
    # TQDM_DISABLE (set by nbval and `make execute`) is read here: tqdm.notebook's bar ignores it.
    quiet = not progress or os.environ.get("TQDM_DISABLE", "").lower() in ("1", "true", "yes")
    results: dict[object, list[EvalResult]] = {v: [] for v in values}
    trained: dict[int, object] = {}
    start = time.perf_counter()
    with tqdm(total=len(values) * len(seeds), desc=f"{knob} x seeds", disable=quiet) as bar:
        for seed in seeds:
            for value in values:
                bar.set_postfix_str(f"{knob} {value}, seed {seed}")
                results[value].append(_cell(knob, value, difficulty, seed, trained))
                bar.update()
    return Experiment(knob, values, difficulty, seeds, results, time.perf_counter() - start)



# Exercise 7.2: the student's 2-3 sentences, shown next to the run and a model answer, with no verdict (as 6.2).
MODEL_ANSWER = (
    "More demos do not get BC past the trap: at 5, 10 and 20 episodes the mean over seeds stays below 450 steps, "
    "and 20 is worse than 10 by more than the spread. The demos stay bimodal at every double pipe, so MSE still "
    "fits the wall; with 20 episodes most crashes leave it: the tighter fit drifts off the midpoint in the long "
    "hover and misses both openings."
)
REFLECTION_IDEAS = (
    "what the figure shows, against the spread",
    "why (a mechanism: MSE's mean, drift, the relabeller)",
    "a number as evidence",
)


@dataclass(frozen=True, repr=False)
class Reflection:
    """The student's reflection on their run, the run in numbers and a model answer; no verdict."""

    text: str
    experiment: Experiment

    def _parts(self) -> tuple[str, str, str]:
        run = self.experiment
        measured = "; ".join(f"{v}: {m:.0f} ± {s:.0f}, {w}/{c} in the wall" for v, m, s, w, c in zip(
            run.values, run.mean, run.std, run.crashes("between_gaps"), run.crashes()))
        default = (run.knob, run.values) == DEFAULT and run.difficulty == "hard"
        model = "A model answer" + ("" if default else f" for the default run ({DEFAULT[0]} {list(DEFAULT[1])})")
        ideas = ", ".join(f"({i}) {idea}" for i, idea in enumerate(REFLECTION_IDEAS, 1))
        return f"Your run ({run.knob}, {run.difficulty}): {measured}.", model, ideas

    def __str__(self) -> str:
        measured, model, ideas = self._parts()
        return (f"reflection (not graded). Yours: \"{self.text}\" {measured} {model}: \"{MODEL_ANSWER}\" "
                f"Does yours say {ideas}? Add what is missing, in your own words.")

    def __repr__(self) -> str:
        return str(self)

    def _repr_markdown_(self) -> str:
        measured, model, ideas = self._parts()
        quoted = "\n".join(f"> {line}" if line else ">" for line in self.text.splitlines())
        return (f"\U0001f4dd **reflection (not graded).** Yours:\n\n{quoted}\n\n{measured}\n\n{model}:\n\n"
                f"> {MODEL_ANSWER}\n\nDoes yours say {ideas}? Add what is missing, in your own words.")


def reflect(text: object, experiment: Experiment) -> Reflection | checks.CheckResult:
    """Show the student's reflection on ``experiment`` next to its numbers and a model answer (Exercise 7.2).

    Free text gets no verdict (see :mod:`flappy.checks.reflection`, whose reading of the
    text this reuses): an empty or placeholder text is "not attempted yet". It never raises.
    """
    shown = checks.reflection(text)
    if isinstance(shown, checks.CheckResult):
        return shown
    if not isinstance(experiment, Experiment):
        return checks.CheckResult("reflection", "not_attempted", "Run the experiment cell first: it makes "
                                  "`experiment`, which this cell shows next to your reflection.")
    return Reflection(shown.text, experiment)
