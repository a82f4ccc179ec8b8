"""The lesson of the series, as measured on training seeds 0-4: every band the README and the notebooks quote.

The numbers come from ``measurements/controls.json`` (``make controls``); ``--check`` retrains the
cheapest control on seed 0 and compares it with the file, so the file cannot drift from the code.
"""

import numpy as np
import pytest

import flappy as fb
from flappy import controls


def means(name: str, row: str) -> np.ndarray:
    return np.array([run["mean"] for run in controls.rows(name)[row]])


def test_the_file_holds_every_control_on_every_seed():
    data = controls.load()
    assert data["seeds"] == list(controls.SEEDS) and data["eval"] == {"episodes": 50, "seed": 1000}
    assert sorted(data["controls"]) == sorted(controls.CONTROLS)
    for name, rows in data["controls"].items():
        for row, runs in rows.items():
            assert len(runs) == len(controls.SEEDS), (name, row)


def test_bc_easy_is_in_the_notes_band_and_hard_is_trapped_on_every_seed():
    easy, hard = means("methods", "easy, BC"), means("methods", "hard, BC")
    assert 900 <= easy.mean() <= 1000, easy
    assert (hard <= 500).all(), hard
    runs = controls.rows("methods")["hard, BC"]
    wall = sum(r["crash_causes"]["between_gaps"] for r in runs)
    assert wall >= 0.9 * sum(r["crashes"] for r in runs), "most hard crashes are in the wall"
    assert sum(r["crash_causes"]["between_gaps"] for r in controls.rows("methods")["easy, BC"]) == 0


def test_the_fixes_hold_on_every_seed_and_the_control_stays_trapped():
    assert (means("methods", "hard, flow matching") >= 800).all()
    assert (means("methods", "hard, DAgger, deterministic") >= 900).all()
    assert (means("methods", "hard, DAgger, stochastic") <= 400).all()


def test_the_methods_rows_are_the_recipes_that_the_controls_measure_again():
    """Two controls train the same recipe: their per-seed results are the same numbers."""
    assert controls.rows("methods")["hard, BC"] == controls.rows("execute")["hard, execute 10 of 20"]
    assert controls.rows("methods")["hard, flow matching"] == controls.rows("flow_data")[
        "hard, flow, 50 episodes (recipe)"]


def test_both_failure_modes_are_in_the_runs():
    recipe = controls.sites("execute", "hard, execute 10 of 20")
    assert recipe.get("later double wall", 0) > recipe.get("pipe 0 wall", 0) > 0
    for row in ("hard, 50 episodes", "hard, notes' recipe"):
        drift = controls.sites("data", row)
        assert drift.get("pipe 0 above", 0) + drift.get("pipe 0 below", 0) > 0.6 * sum(
            n for site, n in drift.items() if site != "cap"), (row, drift)
    assert (means("unimodal", "hard, unimodal demos (always the upper gap)") >= 950).all()


@pytest.mark.slow  # every control: tests/test_controls.py
def test_the_committed_controls_are_current(capsys):
    assert controls.main(["--check", "execute"]) == 0, capsys.readouterr().out


@pytest.mark.slow  # trains the BC recipe twice
def test_the_same_seed_gives_the_same_lengths_run_after_run():
    runs = []
    for _ in range(2):
        policy = fb.BCPolicy()
        fb.train(policy, fb.mse_loss, fb.collect_demos("hard", episodes=10, seed=0), seed=0, progress=False)
        runs.append(fb.evaluate(policy, "hard", episodes=50, seed=1000).lengths)
    np.testing.assert_array_equal(*runs)
