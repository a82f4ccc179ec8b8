"""yours_or_reference and from_notebook: the student's code drives the lesson when its check says correct."""

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_notebook

import flappy as fb
from flappy.checks.yours import NotFound, from_notebook, yours_or_reference


def unfinished_window_chunks(actions, chunk=20):
    raise NotImplementedError("Exercise 2.1: ...")


def off_by_one(actions, chunk=20):
    import numpy as np

    return np.array([actions[t : t + chunk] for t in range(len(actions) - chunk)])


@pytest.mark.parametrize("yours, used, words", [
    (fb.window_chunks, "yours", "Using your window_chunks: its check says correct."),
    (unfinished_window_chunks, "reference", "not attempted yet"),
    (off_by_one, "reference", "not correct yet"),
])
def test_the_students_function_is_used_only_when_its_check_says_correct(capsys, yours, used, words):
    chosen = yours_or_reference(yours, fb.checks.check_window_chunks, fb.window_chunks)
    assert chosen is (yours if used == "yours" else fb.window_chunks)
    printed = capsys.readouterr().out
    assert words in printed and printed.count("\n") == 1


def write_notebook(folder, name, *sources):
    nb = new_notebook(cells=[new_code_cell(s) for s in sources])
    nbformat.write(nb, folder / name)


def test_from_notebook_runs_the_last_cell_that_defines_the_name(tmp_path):
    write_notebook(tmp_path, "03_chunking.ipynb", "class BCPolicy:\n    size = 1\n", "x = 1",
                   "class BCPolicy(nn.Module):\n    size = 2\n")
    policy_class = from_notebook(3, "BCPolicy", tmp_path)
    assert policy_class.size == 2 and issubclass(policy_class, fb.BCPolicy.__mro__[1])


@pytest.mark.parametrize("sources, reason", [
    ((), "no cell that defines BCPolicy"),
    (("class BCPolicy:\n    raise SystemExit\n",), "raised SystemExit"),
    (("def BCPolicy(:\n",), "no cell that defines BCPolicy"),
])
def test_from_notebook_says_why_it_cannot_bring_the_object(tmp_path, sources, reason):
    write_notebook(tmp_path, "03_chunking.ipynb", *sources)
    found = from_notebook(3, "BCPolicy", tmp_path)
    assert isinstance(found, NotFound) and reason in found.reason


def test_a_missing_notebook_falls_back_to_the_reference_with_the_reason(tmp_path, capsys):
    chosen = yours_or_reference(from_notebook(3, "BCPolicy", tmp_path), fb.checks.check_bc_policy, fb.BCPolicy)
    assert chosen is fb.BCPolicy
    assert "no notebook 03_*.ipynb" in capsys.readouterr().out
