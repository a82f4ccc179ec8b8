"""Fixtures shared by the tests, and the benchmarks folder on the path for its tutorial loops."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def no_files_no_show(tmp_path, monkeypatch):
    """Run a test in an empty folder, forbid plt.show, and close what the test leaves open."""
    monkeypatch.chdir(tmp_path)

    def refuse(*args, **kwargs):
        raise AssertionError("plot functions must not call plt.show()")

    monkeypatch.setattr(plt, "show", refuse)
    yield
    assert list(tmp_path.iterdir()) == [], "plot functions must not write files"
    plt.close("all")


# The tutorial-style loops that fb.evaluate is tested against live with the benchmarks.
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.fixture(autouse=True)
def fresh_hint_levels():
    """Each test starts as a new kernel does: `fb.checks.hint(name)` at level 1 for every exercise."""
    from flappy.checks import hints

    hints._SHOWN.clear()
    yield
    hints._SHOWN.clear()
