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


def test_from_notebook_prefers_the_notebook_the_series_names_over_jupyters_duplicate(tmp_path):
    write_notebook(tmp_path, "04_the_policy_network-Copy1.ipynb", "class BCPolicy:\n    size = 'copy'\n")
    write_notebook(tmp_path, "04_the_policy_network.ipynb", "class BCPolicy:\n    size = 'lecture'\n")
    assert from_notebook(4, "BCPolicy", tmp_path).size == "lecture"
    (tmp_path / "04_the_policy_network.ipynb").unlink()
    assert from_notebook(4, "BCPolicy", tmp_path).size == "copy", "a duplicate is still better than nothing"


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
    printed = capsys.readouterr().out
    assert "no notebook 03_*.ipynb beside this one" in printed and str(tmp_path) not in printed


F_POLICY = '''class BCPolicy(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=HIDDEN):
        super().__init__()
        self.fc1, self.fc2 = nn.Linear(state_dim, hidden), nn.Linear(hidden, hidden)
        self.out = nn.Linear(hidden, action_dim)

    def forward(self, state):
        return squash(self.out(F.relu(self.fc2(F.relu(self.fc1(state))))))
'''


def test_from_notebook_brings_the_imports_and_definitions_the_cell_needs(tmp_path, capsys):
    write_notebook(tmp_path, "03_chunking.ipynb", "import torch.nn.functional as F\nimport flappy as fb",
                   "HIDDEN = 256", "def squash(x):\n    return torch.sigmoid(x)",
                   "demos = fb.collect_demos('no such mode')",  # computes: never re-run
                   F_POLICY, "fb.checks.check_bc_policy(BCPolicy)")
    brought = from_notebook(3, "BCPolicy", tmp_path)
    assert fb.checks.check_bc_policy(brought).correct
    chosen = yours_or_reference(brought, fb.checks.check_bc_policy, fb.BCPolicy)
    assert chosen is brought and "Using your BCPolicy" in capsys.readouterr().out


def test_a_name_the_notebook_does_not_define_is_the_reason_in_the_banner(tmp_path, capsys):
    write_notebook(tmp_path, "03_chunking.ipynb", "HIDDEN = 256", F_POLICY.replace("squash(", "torch.sigmoid("))
    brought = from_notebook(3, "BCPolicy", tmp_path)
    assert not isinstance(brought, NotFound)  # F is only needed when forward runs
    chosen = yours_or_reference(brought, fb.checks.check_bc_policy, fb.BCPolicy)
    printed = capsys.readouterr().out
    assert chosen is fb.BCPolicy and "03_chunking.ipynb" in printed and "name 'F' is not defined" in printed
    assert "not correct" not in printed, printed


def test_under_nbgrader_the_banner_names_grading_and_no_path(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    chosen = yours_or_reference(from_notebook(3, "BCPolicy", tmp_path), fb.checks.check_bc_policy, fb.BCPolicy)
    printed = capsys.readouterr().out
    assert chosen is fb.BCPolicy and "Grading uses the reference BCPolicy" in printed
    assert str(tmp_path) not in printed and "/" not in printed
