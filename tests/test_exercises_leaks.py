"""No answer reaches a student: near-miss markers are refused, and a complete answer its checker accepts is a leak."""

from __future__ import annotations

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from flappy.exercises.__main__ import main
from flappy.exercises.strip import strip_cell

IMPORTS = "import numpy as np\nimport torch\nfrom torch import nn\n\nimport flappy as fb"
EXERCISE = """\
class BCPolicy(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        ### BEGIN SOLUTION: build self.net
        self.net = nn.Sequential(
            nn.Linear(state_dim, hidden), nn.ReLU(),
            nn.Linear(hidden, hidden), nn.ReLU(),
            nn.Linear(hidden, action_dim), nn.Sigmoid(),
        )
        ### END SOLUTION

    def forward(self, state):
        ### BEGIN SOLUTION: map states to targets
        return self.net(state)
        ### END SOLUTION"""
NAMED = """\
class ThreeLayers(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.fc1 = nn.Linear(state_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, action_dim)
    def forward(self, state):
        return torch.sigmoid(self.fc3(torch.relu(self.fc2(torch.relu(self.fc1(state))))))"""
SMALL = """\
class TinyNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.hidden = nn.Linear(4, 64)
        self.out = nn.Linear(64, 20)
    def forward(self, x):
        return self.out(torch.relu(self.hidden(x)))"""
WINDOWS = """\
def window_chunks(actions, chunk=20):
    ### BEGIN SOLUTION: the windows
    actions = np.asarray(actions, dtype=np.float32)
    return np.array([actions[t : t + chunk] for t in range(len(actions) - chunk + 1)]).reshape(-1, chunk)
    ### END SOLUTION"""
WINDOWS_AGAIN = """\
def window_chunks(actions, chunk=20):  # the same, written out once more for the slides
    acts = np.asarray(actions, dtype=np.float32)
    return np.stack([acts[t : t + chunk] for t in range(len(acts) - chunk + 1)]).reshape(-1, chunk)"""


def lecture(*sources: str) -> nbformat.NotebookNode:
    cells = [new_markdown_cell("# A lecture")] + [new_code_cell(source) for source in sources]
    nb = new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3"}})
    for index, cell in enumerate(nb.cells):
        cell.id = f"cell-{index}"
    return nb


@pytest.mark.parametrize("line", [
    "# BEGIN SOLUTION",
    "## BEGIN SOLUTION: the task",
    "### begin solution",
    "### Begin Solution",
    "#### BEGIN SOLUTION",
    "x = 1  ### BEGIN SOLUTION",
    "### BEGIN SOLUTIONS",
    "### END SOLUTION: done",
    "#END SOLUTION",
])
def test_a_near_miss_marker_is_refused_with_its_line(line):
    source = f"def f():\n    {line}\n    return 42\n    ### END SOLUTION" if "BEGIN" in line.upper() else (
        f"def f():\n    ### BEGIN SOLUTION\n    return 42\n    {line}")
    with pytest.raises(ValueError, match=r"lecture, cell 1, line (2|4): .* looks like a solution marker"):
        strip_cell(source, "code", 3, 1, "lecture, cell 1")


@pytest.mark.parametrize("tool", ["copies", "course", "check"])
def test_a_one_hash_marker_ships_nothing(tmp_path, capsys, tool):
    src = tmp_path / "notebooks"
    src.mkdir()
    nbformat.write(lecture("def f():\n    # BEGIN SOLUTION\n    return 42\n    # END SOLUTION"), src / "03_x.ipynb")
    argv = {"copies": [], "course": ["--nbgrader", str(tmp_path / "course")], "check": ["--check"]}[tool]
    assert main(["--src", str(src), *argv]) == (1 if tool == "check" else 2)
    err = capsys.readouterr().err
    assert "Traceback" not in err and "03_x.ipynb, cell 1, line 2: '# BEGIN SOLUTION' looks like" in err, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["03_x.ipynb", "notebooks"], "nothing written"


def test_a_leftover_near_miss_in_a_copy_is_a_leak(tmp_path):
    from flappy.exercises.leaks import find_leaks

    problems = find_leaks(lecture("x = 1\n# BEGIN SOLUTION"), [], "03_x.ipynb")
    assert problems and "line 2 still has a solution marker: '# BEGIN SOLUTION'" in problems[0]


@pytest.fixture
def leaky(tmp_path):
    """Lectures whose copies keep a complete BCPolicy (ThreeLayers) and a complete window_chunks."""
    src = tmp_path / "notebooks"
    src.mkdir()
    nbformat.write(lecture(IMPORTS, EXERCISE, "fb.checks.check_bc_policy(BCPolicy)", SMALL, NAMED),
                   src / "04_net.ipynb")
    nbformat.write(lecture(IMPORTS, WINDOWS, "fb.checks.check_window_chunks(window_chunks)", WINDOWS_AGAIN),
                   src / "02_windows.ipynb")
    return src


def test_a_complete_answer_the_checker_accepts_is_a_leak(leaky, capsys):
    assert main(["--src", str(leaky)]) == 1
    capsys.readouterr()
    assert main(["--src", str(leaky), "--check"]) == 1
    err = capsys.readouterr().err
    assert "no answers leaked" not in err
    assert "04_net.ipynb: cell 5 (id cell-5) defines class ThreeLayers" in err, err
    assert "fb.checks.check_bc_policy accepts" in err and "BCPolicy" in err
    assert "02_windows.ipynb: cell 4 (id cell-4) defines function window_chunks" in err, err
    assert "TinyNet" not in err, "a network the checker rejects gives nothing away"
    assert "cell 2" not in err, "the exercise's own stub is no leak"


def test_the_course_release_is_checked_too(leaky, tmp_path, capsys):
    assert main(["--src", str(leaky), "--nbgrader", str(tmp_path / "course")]) == 1
    err = capsys.readouterr().err
    assert "04_net/04_net.ipynb: cell 6 (id cell-5) defines class ThreeLayers" in err, err  # after a test cell
    assert "source/02_windows/02_windows.ipynb" in err and "window_chunks" in err, err


def test_without_leaks_the_checkers_are_not_run(tmp_path, capsys, monkeypatch):
    import subprocess

    def no_run(*args, **kwargs):
        raise AssertionError("no complete definition to check: no checker runs")

    monkeypatch.setattr(subprocess, "run", no_run)
    src = tmp_path / "notebooks"
    src.mkdir()
    nbformat.write(lecture(IMPORTS, EXERCISE, "fb.checks.check_bc_policy(BCPolicy)"), src / "04_net.ipynb")
    assert main(["--src", str(src)]) == 0
    assert "no answers leaked" in capsys.readouterr().out


def test_a_checker_that_hangs_is_a_problem_not_a_pass(leaky, capsys, monkeypatch):
    from flappy.exercises import answers

    monkeypatch.setattr(answers, "SECONDS_PER_DEFINITION", 0.01)
    monkeypatch.setattr(answers, "SECONDS_TO_START", 0.01)
    assert main(["--src", str(leaky)]) == 1
    err = capsys.readouterr().err
    assert "could not run the checkers" in err and "timed out" in err, err
