"""Run All on every shipped student copy, exercises untouched, completes without an error.

Each unattempted exercise falls back to the reference with a one-line banner,
so a student who opens a copy and presses Run All sees the whole lesson.
"""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

CELL_TIMEOUT = 900  # seconds a cell; the longest (a training cell of the last notebook) took 90 s on a busy machine
STARTS = 3  # kernel starts tried before a start that dies is a failure


def run_all(path: Path) -> nbformat.NotebookNode:
    """The copy executed top to bottom in a fresh kernel, as Run All does.

    A kernel that dies before it answers ``kernel_info`` lost jupyter_client's port race:
    the ports are picked free, released, then bound by the kernel, and on a busy machine
    running kernels in parallel another process can take one in between ("Address already in
    use", jupyter/jupyter_client#487, nteract/papermill#511). No cell has run then, so the
    start is tried again, up to :data:`STARTS` times; an error in a cell is never retried.
    """
    for start in range(1, STARTS + 1):
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(nb, timeout=CELL_TIMEOUT, startup_timeout=120, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}})
        try:
            client.execute()  # raises CellExecutionError, naming the cell, on the first error
            return nb
        except RuntimeError as error:
            started = any(c.get("execution_count") for c in nb.cells if c.cell_type == "code")
            if started or "before replying to kernel_info" not in str(error) or start == STARTS:
                raise
    raise AssertionError("unreachable")
COPIES = sorted((Path(__file__).resolve().parents[1] / "notebooks" / "exercises").glob("[0-9][0-9]_*.ipynb"))


@pytest.mark.slow
@pytest.mark.parametrize("path", COPIES, ids=lambda p: p.name)
def test_run_all_on_an_untouched_student_copy_completes(path, monkeypatch):
    monkeypatch.setenv("TQDM_DISABLE", "1")
    nb = run_all(path)
    banners = [o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
               if o.get("output_type") == "stream"]
    if any("yours_or_reference" in c.source for c in nb.cells):
        assert any("Using the reference" in text for text in banners), "an unattempted exercise names its fallback"


def test_there_is_a_student_copy_of_every_lecture_notebook():
    lectures = sorted(p.name for p in COPIES[0].parents[1].glob("[0-9][0-9]_*.ipynb"))
    assert [p.name for p in COPIES] == lectures and os.path.isdir(COPIES[0].parent)
