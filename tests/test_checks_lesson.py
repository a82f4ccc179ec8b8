"""runs_in_lesson: the lesson's own smallest use of each answer, what nbgrader's tests assert besides the check."""

from __future__ import annotations

import numpy as np
import pytest
from test_checks_loss import loss_subtracts_in_place
from test_checks_windows import windows_keyword_only, windows_stub

import flappy
from flappy import checks
from flappy.checks.lesson import USES


@pytest.mark.parametrize("check, answer", [
    (checks.check_window_chunks, flappy.window_chunks),
    (checks.check_bc_policy, flappy.BCPolicy),
    (checks.check_mse_loss, flappy.mse_loss),
    (checks.check_mse_minimiser, lambda targets: float(np.mean(targets))),
    (checks.check_flow_pair, flappy.flow.flow_pair),
])
def test_the_reference_answers_run_in_the_lesson(check, answer):
    result = checks.runs_in_lesson(check, answer)
    assert result.status == "correct", result


@pytest.mark.parametrize("check, answer, words", [
    (checks.check_window_chunks, windows_keyword_only, "positional"),
    (checks.check_mse_loss, loss_subtracts_in_place, "inplace operation"),
    (checks.check_mse_minimiser, lambda targets: 0.5, "their mean is"),
    (checks.check_bc_policy, lambda: flappy.BCPolicy(action_dim=1), "`fb.train(BCPolicy(), fb.mse_loss, demos)`"),
])
def test_answers_that_crash_the_lesson_do_not_run_in_it(check, answer, words):
    result = checks.runs_in_lesson(check, answer)
    assert result.status == "incorrect" and words in result.message, result


def test_a_stub_is_not_attempted_and_every_exercise_with_a_lesson_use_has_a_checker():
    assert checks.runs_in_lesson(checks.check_window_chunks, windows_stub).status == "not_attempted"
    assert all(hasattr(checks, name) for name in USES)
    with pytest.raises(ValueError, match="no lesson use"):
        checks.runs_in_lesson(checks.check_trap_answers, None)
