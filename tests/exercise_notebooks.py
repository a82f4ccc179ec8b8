"""Small lecture notebooks for the tests of flappy.exercises: every kind of region, outputs, widget state."""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output

POLICY_CELL = """\
class TinyPolicy(nn.Module):
    def __init__(self, hidden=8):
        super().__init__()
        ### BEGIN SOLUTION: build the "two" layers
        self.net = nn.Sequential(nn.Linear(4, hidden), nn.ReLU(), nn.Linear(hidden, 20))
        ### END SOLUTION

    def forward(self, state):
        ### BEGIN SOLUTION
        return self.net(state)  # (B, 20)
        ### END SOLUTION"""

WRITEUP_CELL = '''\
writeup = """
### BEGIN SOLUTION: explain the crash
The mean of the two gaps is the wall.
### END SOLUTION
"""
check_writeup(writeup)'''


def lecture_notebook() -> nbformat.NotebookNode:
    """A small lecture notebook with every kind of region, outputs and widget state."""
    cells = [
        new_markdown_cell("# Tiny\nWhat you will learn.", metadata={"slideshow": {"slide_type": "slide"}}),
        new_code_cell(
            POLICY_CELL,
            execution_count=3,
            outputs=[new_output("stream", name="stdout", text="built\n")],
            metadata={"tags": ["exercise"], "slideshow": {"slide_type": "fragment"}},
        ),
        new_code_cell(
            "check_bc_policy(TinyPolicy)",
            execution_count=4,
            outputs=[
                new_output("execute_result", data={"text/plain": "BCPolicy: correct."}, execution_count=4)
            ],
        ),
        new_markdown_cell(
            "Why does it crash?\n\n### BEGIN SOLUTION\nBecause the average lies at the wall.\n### END "
            "SOLUTION"
        ),
        new_code_cell(WRITEUP_CELL),
    ]
    nb = new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3"}})
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    for index, cell in enumerate(nb.cells):
        cell.id = f"tiny-{index}"
    return nb


def write_lecture_folder(tmp_path: Path) -> tuple[Path, Path]:
    """``notebooks/`` with ``03_tiny.ipynb`` and a plain ``01_intro.ipynb``; and where their copies go."""
    src, dst = tmp_path / "notebooks", tmp_path / "notebooks" / "exercises"
    src.mkdir()
    nbformat.write(lecture_notebook(), src / "03_tiny.ipynb")
    plain = new_notebook(
        cells=[new_code_cell("1 + 1", execution_count=1, outputs=[new_output("stream", text="2")])]
    )
    plain.cells[0].id = "plain-0"
    nbformat.write(plain, src / "01_intro.ipynb")
    return src, dst
