"""The grading-size budget: under nbgrader the lecture's long calls run small; the points' calls do not change."""

from __future__ import annotations

import numpy as np
import pytest

import flappy as fb
from flappy import checks
from flappy.grading import CAPS, grading, grading_size


def test_without_nbgrader_nothing_changes(monkeypatch):
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    assert not grading() and grading_size("epochs", 15) == 15
    assert len(np.unique(fb.collect_demos("easy", episodes=3, seed=0).episode_ids)) == 3


def test_under_nbgrader_the_long_calls_are_capped(monkeypatch):
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    assert grading() and grading_size("epochs", 15) == CAPS["epochs"] and grading_size("epochs", 1) == 1
    demos = fb.collect_demos("easy", episodes=10, seed=0)
    assert len(np.unique(demos.episode_ids)) == CAPS["demo_episodes"]
    history = fb.train(fb.BCPolicy(hidden=8), fb.mse_loss, demos, epochs=15, progress=False)
    assert len(history.losses) == CAPS["epochs"]
    assert len(fb.evaluate(fb.BCPolicy(hidden=8), "easy", episodes=50).lengths) == CAPS["eval_episodes"]
    with pytest.raises(ValueError, match="no grading budget"):
        grading_size("steps", 5)
    with pytest.raises(ValueError, match="epochs"):
        fb.train(fb.BCPolicy(), fb.mse_loss, demos, epochs=0), "the arguments are still checked"


def test_what_the_points_run_is_the_same_under_nbgrader(monkeypatch):
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    answers = [(checks.check_mse_loss, fb.mse_loss), (checks.check_window_chunks, fb.window_chunks)]
    outside = [(str(check(a)), str(checks.runs_in_lesson(check, a))) for check, a in answers]
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    assert [(str(check(a)), str(checks.runs_in_lesson(check, a))) for check, a in answers] == outside
