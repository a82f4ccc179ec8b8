"""flappy.experiment: the student's one-knob experiment is the command line's numbers, and refuses bad input first."""

import json
import shlex

import numpy as np
import pytest

from flappy import experiment
from flappy.cli import main as cli_main
from flappy.evaluate import EvalResult, evaluate
from flappy.experiment import ESCAPED, Experiment


def fake(mean: float, wall: int = 3, pipe: int = 1, episodes: int = 50) -> EvalResult:
    causes = {"ceiling": 0, "floor": 0, "pipe": pipe, "between_gaps": wall}
    return EvalResult("hard", float(mean), 10.0, np.full(episodes, int(mean)), 0.0, causes)


def made(knob: str, table: dict, difficulty: str = "hard") -> Experiment:
    """An Experiment of fake evaluations: ``{value: [per-seed mean, ...]}``."""
    seeds = tuple(range(len(next(iter(table.values())))))
    return Experiment(knob, tuple(table), difficulty, seeds, {v: [fake(m) for m in ms] for v, ms in table.items()})


@pytest.mark.slow  # 16 s: the recipe twice on two seeds (measured with --durations on a busy 2-core machine)
def test_one_cell_is_the_command_lines_run_to_the_last_digit(tmp_path, capsys):
    run = experiment.run("episodes", [1], seeds=[0, 1], progress=False)
    command = run.command(1)
    assert command == "python -m flappy bc --env hard --seeds 0-1 --episodes 1"
    argv = shlex.split(command)[3:] + ["--json", "--results-dir", str(tmp_path)]
    assert cli_main(argv) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for result, row in zip(run.results[1], printed["per_seed"], strict=True):
        assert (result.mean, result.std, result.crash_causes) == (row["mean"], row["std"], row["crash_causes"])
        assert result.lengths.tolist() == row["lengths"]
    assert (run.mean[0], run.std[0]) == (printed["mean_over_seeds"], printed["std_over_seeds"])
    assert printed["std_over_seeds_ddof"] == experiment.STD_DDOF == 0


@pytest.mark.slow  # 6 s: two tiny trainings, five evaluations
def test_executed_steps_fly_one_trained_policy_per_seed(monkeypatch):
    trained = []

    def tiny_recipe(difficulty, **kwargs):  # the recipe's own code, one demo episode and one epoch
        run = experiment_bc(difficulty, **{**kwargs, "demo_episodes": 1, "epochs": 1})
        trained.append((kwargs["seed"], run.policy))
        return run

    experiment_bc = experiment.bc_recipe
    monkeypatch.setattr(experiment, "bc_recipe", tiny_recipe)
    run = experiment.run("execute", [5, 10], seeds=[0, 3], progress=False)
    assert [seed for seed, _ in trained] == [0, 3], "one training per seed, flown at every value"
    np.testing.assert_array_equal(run.results[10][1].lengths, evaluate(trained[1][1], "hard", execute=10).lengths)
    assert run.command(10) == "python -m flappy bc --env hard --seeds 0,3" and run.command(5) is None


@pytest.mark.parametrize(("knob", "values", "words"), [
    ("lr", [1e-3], "knob must be one of 'episodes', 'epochs', 'execute', 'relabeler', got 'lr'"),
    ("episodes", [], "non-empty list of positive integers (expert demo episodes"),
    ("episodes", 10, "got 10"),
    ("relabeler", "deterministic", "got 'deterministic'"),
    ("episodes", [5, 0], "got 0 in [5, 0]"),
    ("epochs", [2.5], "positive integers (passes over the demos"),
    ("epochs", [True], "got True"),
    ("execute", [10, 21], "integers from 1 to 20"),
    ("relabeler", ["deterministic", "coin"], "'deterministic', 'stochastic'"),
    ("episodes", [5, 10, 5], "names 5 twice"),
])
def test_bad_input_is_one_value_error_saying_what_is_allowed_before_any_training(monkeypatch, knob, values, words):
    def no_training(*args, **kwargs):
        raise AssertionError("trained before the arguments were checked")

    for name in ("bc_recipe", "dagger_recipe", "evaluate"):
        monkeypatch.setattr(experiment, name, no_training)
    with pytest.raises(ValueError) as error:
        experiment.run(knob, values, progress=False)
    assert words in str(error.value)


@pytest.mark.parametrize(("difficulty", "seeds", "words"), [
    ("medium", [0], "'easy' or 'hard'"), ("hard", [], "non-empty list of training seeds"),
    ("hard", [0, -1], "[0, 2**32)"), ("hard", [0, 0], "names 0 twice"),
])
def test_bad_difficulty_or_seeds_are_refused_before_any_training(difficulty, seeds, words):
    with pytest.raises(ValueError) as error:
        experiment.check_experiment("episodes", [5], difficulty, seeds)
    assert words in str(error.value)


def test_mean_and_population_std_over_seeds_and_the_crashes_of_every_seed():
    run = made("episodes", {5: [300, 500, 400], 10: [420, 440, 430]})
    np.testing.assert_array_equal(run.per_seed, [[300, 500, 400], [420, 440, 430]])
    np.testing.assert_allclose(run.mean, [400, 430])
    np.testing.assert_allclose(run.std, [np.std([300, 500, 400], ddof=0), np.std([420, 440, 430], ddof=0)])
    assert run.crashes("between_gaps") == [9, 9] and run.crashes() == [12, 12]
    table = run.table().splitlines()
    assert table[1].split() == ["episodes", "seed", "0", "seed", "1", "seed", "2", "mean", "±", "std", "wall",
                                "crashes"]
    assert table[2].split() == ["5", "300.0", "500.0", "400.0", "400.0", "±", "81.6", "9", "of", "12"]
    assert "ddof=0" in table[4] and table[5] == (
        "the same numbers: python -m flappy bc --env hard --seeds 0-2 --episodes 10 (and so on)")


@pytest.mark.parametrize(("knob", "table", "difficulty", "title"), [
    ("episodes", {5: [388] * 2, 10: [432] * 2, 20: [315] * 2}, "hard",
     "No number of demo episodes tried gets BC past the trap"),
    ("relabeler", {"deterministic": [997] * 2, "stochastic": [252] * 2}, "hard",
     "DAgger gets past the trap only with the deterministic relabeller"),
    ("epochs", {5: [ESCAPED] * 2, 15: [900] * 2}, "hard", "Every number of epochs tried gets BC past the trap"),
    ("execute", {1: [900, 920], 10: [905, 925]}, "easy",
     "On easy, the number of executed targets barely matters: every mean is within the seeds' spread"),
    ("execute", {5: [934] * 2, 20: [808] * 2}, "easy", "On easy, BC flies longest with 5 executed targets"),
])
def test_the_takeaway_says_what_the_run_shows(knob, table, difficulty, title):
    assert made(knob, table, difficulty).takeaway() == title


def test_the_reflection_is_shown_beside_the_run_and_a_model_answer_with_no_verdict():
    run = made("episodes", {5: [388] * 2, 10: [432] * 2, 40: [315] * 2})  # not the default's values
    shown = experiment.reflect("More episodes do not help: the wall stays.", run)
    text = str(shown)
    assert text.startswith("reflection (not graded). Yours: \"More episodes do not help: the wall stays.\"")
    assert "5: 388 ± 0, 6/8 in the wall" in text and "A model answer for the default run" in text
    assert experiment.MODEL_ANSWER in shown._repr_markdown_()
    default = made("episodes", {v: [400] * 2 for v in experiment.DEFAULT[1]})
    assert "A model answer:" in str(experiment.reflect("More episodes do not help at all.", default))


STUB = "\nYour answer here. (Exercise 7.2: what your figure shows and why, in 2-3 sentences of your own)\n"


@pytest.mark.parametrize("text", [STUB, "", None, 42])
def test_an_empty_reflection_or_no_run_is_not_attempted_and_never_raises(text):
    run = made("episodes", {5: [388] * 2})
    assert experiment.reflect(text, run).status == "not_attempted"
    missing = experiment.reflect("The wall stays where it was.", None)
    assert missing.status == "not_attempted" and "Run the experiment cell first" in missing.message
