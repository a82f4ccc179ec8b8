"""A kernel that dies at start-up (jupyter_client's port race) is started again; any other error is not."""

import importlib.util
from pathlib import Path

import pytest

# the repository root's conftest.py (tests/conftest.py shadows the name)
_spec = importlib.util.spec_from_file_location("root_conftest", Path(__file__).resolve().parents[1] / "conftest.py")
root_conftest = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(root_conftest)
KERNEL_STARTS, _retrying_kernel_start = root_conftest.KERNEL_STARTS, root_conftest._retrying_kernel_start


class Notebook:
    def __init__(self, errors):
        self.errors, self.starts = list(errors), 0


def setup(nb: Notebook):
    nb.starts += 1
    if nb.errors:
        raise nb.errors.pop(0)
    return "started"


def test_a_kernel_that_died_before_kernel_info_is_started_again():
    nb = Notebook([RuntimeError("Kernel died before replying to kernel_info")] * (KERNEL_STARTS - 1))
    assert _retrying_kernel_start(setup)(nb) == "started" and nb.starts == KERNEL_STARTS


def test_it_gives_up_after_the_last_start():
    nb = Notebook([RuntimeError("Kernel died before replying to kernel_info")] * KERNEL_STARTS)
    with pytest.raises(RuntimeError, match="kernel_info"):
        _retrying_kernel_start(setup)(nb)
    assert nb.starts == KERNEL_STARTS


def test_any_other_error_is_raised_at_once():
    nb = Notebook([RuntimeError("No such kernel named python4")])
    with pytest.raises(RuntimeError, match="python4"):
        _retrying_kernel_start(setup)(nb)
    assert nb.starts == 1


def test_nbval_runs_its_notebooks_through_the_retry():
    from nbval.plugin import IPyNbFile

    assert getattr(IPyNbFile.setup, "retries_kernel_start", False)
