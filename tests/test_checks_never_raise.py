"""No checker ever raises, on any input: garbage, SystemExit, NaN, classes for instances and back, wrong
signatures. And hints nudge without giving the answer."""

from __future__ import annotations

import inspect
import re
import sys
import time

import numpy as np
import pytest
import torch
from test_checks_flow import flow_ref, flow_stub
from test_checks_loss import loss_stub
from test_checks_minimiser import constant_stub
from test_checks_policy import PolicyStub
from test_checks_trap import trap_stub
from test_checks_windows import windows_stub
from torch import nn

import flappy
from flappy import checks
from flappy.checks import STATUSES, CheckResult

STUBS = {
    checks.check_window_chunks: windows_stub,
    checks.check_bc_policy: PolicyStub,
    checks.check_mse_loss: loss_stub,
    checks.check_mse_minimiser: constant_stub,
    checks.check_trap_answers: trap_stub,
    checks.check_flow_pair: flow_stub,
}
CHECKERS = {check.__name__: check for check in STUBS}


class ExitOnCall:
    def __init__(self, *args, **kwargs):
        raise SystemExit("bye")


class ExitsInForward(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.net = nn.Linear(state_dim, action_dim)

    def forward(self, state):
        sys.exit()


class InitRaises:
    def __init__(self, *args, **kwargs):
        raise ValueError("broken on purpose")


class ModuleInitRaises(nn.Module):
    def __init__(self, *args, **kwargs):
        super().__init__()
        raise ValueError("broken on purpose")


GARBAGE = {
    "none": None,
    "int": 42,
    "string": "my answer",
    "object": object(),
    "lambda_string": lambda *args, **kwargs: "a string",
    "lambda_none": lambda *args, **kwargs: None,
    "lambda_tuple": lambda *args, **kwargs: (1, "two", None),
    "lambda_raises": lambda *args, **kwargs: 1 / 0,
    "lambda_huge": lambda *args, **kwargs: np.full((3, 3), np.inf),
    "no_arguments": lambda: 0,
    "class_init_raises": InitRaises,
    "module_init_raises": ModuleInitRaises,
    "module_class": nn.Linear,
    "recursion": lambda *args, **kwargs: GARBAGE["recursion"](*args),
    "sys_exit": lambda *args, **kwargs: sys.exit(1),
    "raises_system_exit": ExitOnCall,
    "nan_tensor": lambda *args, **kwargs: torch.full((5, 20), float("nan")),
    "nan_float": lambda *args, **kwargs: float("nan"),
    "nan_pair": lambda *args, **kwargs: (torch.full((4, 20), float("nan")),) * 2,
    "module_instance": flappy.BCPolicy(),
    "policy_class_elsewhere": flappy.BCPolicy,
    "three_arguments": lambda a, b, c: a,
    "keyword_only": lambda *, x: x,
    "generator_function": lambda *args, **kwargs: (i for i in range(3)),
    "exits_in_forward": ExitsInForward,
    "dict": {"a": 1},
    "nan_dict": {"a": float("nan"), "b": float("nan"), "c": float("nan")},
}




@pytest.mark.parametrize("name", CHECKERS)
@pytest.mark.parametrize("garbage", GARBAGE.values(), ids=GARBAGE.keys())
def test_no_checker_raises_on_garbage(name, garbage):
    result = CHECKERS[name](garbage)
    assert isinstance(result, CheckResult)
    assert result.status in STATUSES
    assert result.message
    assert not re.search(r"0x[0-9a-f]{6,}", str(result)), result


@pytest.mark.parametrize("name", CHECKERS)
def test_no_checker_raises_on_no_or_too_many_arguments(name):
    for args in ((), (1, 2, 3, 4)):
        assert isinstance(CHECKERS[name](*args), CheckResult)


@pytest.mark.parametrize("garbage", GARBAGE.values(), ids=GARBAGE.keys())
def test_reflection_never_raises(garbage):
    shown = checks.reflection(garbage)
    assert isinstance(shown, (CheckResult, checks.reflection.__globals__["Reflection"]))
    assert str(shown)


def test_keyboard_interrupt_still_stops_a_check():
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        checks.check_mse_minimiser(interrupted)


def test_checkers_leave_the_callers_random_state_alone():
    torch.manual_seed(123)
    np.random.seed(123)
    expected_torch, expected_numpy = torch.rand(1), np.random.rand()
    torch.manual_seed(123)
    np.random.seed(123)
    for check in CHECKERS.values():
        check(GARBAGE["lambda_none"])
    checks.check_bc_policy(flappy.BCPolicy)
    assert torch.rand(1) == expected_torch
    assert np.random.rand() == expected_numpy


def test_result_status_is_validated():
    with pytest.raises(ValueError, match="status"):
        CheckResult("x", "maybe", "")


# ---------------------------------------------------------------- hints


@pytest.mark.parametrize("name", sorted(checks.HINTS))
def test_hints_nudge_without_the_answer(name):
    solution_lines = set()
    for source in (flappy.BCPolicy, flappy.mse_loss, flappy.window_chunks, flow_ref):
        for line in inspect.getsource(source).splitlines():
            line = line.strip()
            if (
                len(line) >= 8
                and not line.startswith(("#", '"', "def ", "class "))
                and re.search(r"\w", line)
            ):
                solution_lines.add(line)
    total = len(checks.HINTS[name])
    for level in range(1, total + 1):
        text = str(checks.hint(name, level))
        assert f"{level}/{total}" in text
        assert not any(line in text for line in solution_lines), text
        for code in (
            "super().__init__()",
            "nn.Sigmoid()",
            "(1 - t) * x0",
            "x1 - x0",
            "F.mse_loss(",
            ".mean()",
        ):
            assert code not in text, (code, text)


def test_hint_lookup():
    assert checks.hint(checks.check_mse_loss).exercise == "mse_loss"
    assert checks.hint("check_bc_policy").exercise == "bc_policy"
    assert checks.hint("bc_policy", 5).text == checks.hint("bc_policy_forward", 2).text
    assert checks.hint("flow_pair", 99).level == len(checks.HINTS["flow_pair"])
    past = str(checks.hint("mse_minimiser", 3))
    assert "only 2 hints for mse_minimiser, not 3" in past and "Hint 2/2" in past
    assert "hint(" in checks.hint("window_chunks")._repr_markdown_()
    with pytest.raises(ValueError, match="exercises are"):
        checks.hint("no_such_exercise")
    with pytest.raises(ValueError, match="level"):
        checks.hint("mse_loss", 0)


def test_every_checker_names_an_existing_hint():
    for check, stub in STUBS.items():
        message = check(stub).message
        name = re.search(r'hint\("(\w+)"\)', message)[1]
        assert checks.hint(name).text


def test_each_call_of_hint_steps_up_one_level_and_stays_at_the_last():
    levels = [checks.hint("mse_loss").level for _ in range(4)]
    assert levels == [1, 2, 3, 3]
    assert checks.hint("window_chunks").level == 1, "each exercise counts on its own"
    assert checks.hint("window_chunks", 3).level == 3
    assert checks.hint("flow_pair", 1).level == 1 and checks.hint("flow_pair").level == 2


def test_a_wrong_call_of_a_checker_says_how_to_call_it():
    for check, usage in [(checks.check_window_chunks, "check_window_chunks(window_chunks)"),
                         (checks.check_trap_answers, "check_trap_answers(trap_answers)"),
                         (checks.check_bc_policy, "check_bc_policy(BCPolicy)")]:
        result = check()
        assert result.status == "not_attempted" and f"`fb.checks.{usage}`" in result.message, result
        assert "called with nothing" in result.message
    two = checks.check_mse_loss(flappy.mse_loss, flappy.mse_loss)
    assert two.status == "not_attempted" and "called with 2 arguments" in two.message, two


def test_code_that_never_returns_is_stopped_after_the_time_limit(monkeypatch):
    from flappy.checks import result as verdict

    monkeypatch.setattr(verdict, "TIME_LIMIT", 0.5)

    def forever(targets):
        while True:
            pass

    started = time.perf_counter()
    stopped = checks.check_mse_minimiser(forever)
    # it returned at all (the loop never does); the bound is 60x the limit so that a busy machine cannot fail it
    assert time.perf_counter() - started < 30
    assert stopped.status == "incorrect" and "was stopped after 0.5 s" in stopped.message, stopped
    assert "`best_constant(targets)`" in stopped.message and "loop" in stopped.message
    assert checks.check_mse_minimiser(lambda targets: float(np.mean(targets))).correct, "the alarm is gone"


def test_off_the_main_thread_a_check_waits_at_most_the_time_limit(monkeypatch):
    import threading

    from flappy.checks import result as verdict

    monkeypatch.setattr(verdict, "TIME_LIMIT", 0.5)
    got = []

    def slow(targets):
        time.sleep(3)
        return float(np.mean(targets))

    worker = threading.Thread(target=lambda: got.extend([checks.check_mse_minimiser(slow),
                                                         checks.check_mse_minimiser(np.mean)]))
    worker.start()
    worker.join(60)  # not to hang the suite: the verdicts come after about 0.5 s, "still running" says how
    assert not worker.is_alive() and len(got) == 2, f"the checks did not return: {got}"
    assert got[0].status == "incorrect" and "still running" in got[0].message, got[0]
    assert got[1].correct
