"""The student copy of one lecture notebook: solutions stripped, lecturer-only cells and outputs dropped.

An answer sits between two marker lines (nbgrader's, at any indentation)::

    ### BEGIN SOLUTION: build the three Linear layers
    self.net = ...
    ### END SOLUTION

The text after ``BEGIN SOLUTION`` (an optional ``:`` first) describes the task.
A line that only looks like a marker (``# BEGIN SOLUTION``, ``### begin
solution``, ``### END SOLUTION: done``) is refused with its line number: its
answer would otherwise reach the students.
In the student copy the region becomes, at the marker's indentation:

- in a code cell: ``raise NotImplementedError("Exercise N.k: <description>")``;
- in a Markdown cell: ``**Your answer here.** (Exercise N.k: <description>)``;
- inside a triple-quoted string of a code cell (a prose answer that a checker
  reads, such as ``writeup = \"\"\"...\"\"\"``): ``Your answer here. (Exercise N.k: ...)``.

``N`` is the notebook's number (``03_bc_policy.ipynb`` -> 3) and ``k`` counts the
regions of that notebook from 1, in cell order (lecturer-only cells not counted).

**Lecturer-only cells** are left out of the student copy altogether. A cell is
lecturer-only when any of these holds:

- it is a speaker note: ``metadata.slideshow.slide_type == "notes"``;
- it carries the tag ``lecturer`` (:data:`LECTURER_TAG`; in JupyterLab: the
  property inspector, "Cell Tags"), for anything else a student must not see;
- it is a Markdown cell whose text begins with ``**Presenter`` or ``Presenter:``;
- it carries the tag ``harness`` (:data:`HARNESS_TAG`): a cell that exists only
  so that nbval compares a conclusion (it prints ``True``/``False``), skipped on
  the slides too; a student reads the numbers, not the test suite's checks.

Outputs, execution counts, run timestamps and widget state are cleared;
everything else (cell ids, tags, slideshow metadata) is kept. The same lecture
notebook always gives a byte-identical copy.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from pathlib import Path

from nbformat import NotebookNode

from flappy.exercises.notebooks import dumps, ensure_ids, notebook_number, read_notebook

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
BEGIN_RE = re.compile(r"^(?P<indent>[ \t]*)### BEGIN SOLUTION(?P<rest>(?:[\s:-].*)?)$")
END_RE = re.compile(r"^[ \t]*### END SOLUTION\s*$")
MARKER_RE = re.compile(r"^[ \t]*### (BEGIN|END) SOLUTION")
# Anything a reader (or nbgrader, which matches "BEGIN SOLUTION" anywhere in a line) could take for a marker.
NEAR_MARKER_RE = re.compile(r"\b(BEGIN|END)[ \t_-]*SOLUTION", re.IGNORECASE)
LECTURER_TAG = "lecturer"
HARNESS_TAG = "harness"
PRESENTER_PREFIXES = ("**Presenter", "Presenter:")


@dataclass(frozen=True)
class Region:
    """One marked answer: its label ``"N.k"`` and the lines between its markers."""

    exercise: str
    lines: tuple[str, ...]


def lecturer_only(cell: NotebookNode) -> str | None:
    """Why ``cell`` is for the lecturer only (a short reason), or None when students see it."""
    metadata = cell.get("metadata", {})
    if metadata.get("slideshow", {}).get("slide_type") == "notes":
        return "a speaker note (slide_type 'notes')"
    if LECTURER_TAG in metadata.get("tags", []):
        return f"tagged {LECTURER_TAG!r}"
    if HARNESS_TAG in metadata.get("tags", []):
        return f"a check for the test suite (tagged {HARNESS_TAG!r})"
    if cell.get("cell_type") == "markdown" and cell.get("source", "").lstrip().startswith(PRESENTER_PREFIXES):
        return "a Markdown presenter note"
    return None


def near_miss(line: str) -> bool:
    """Whether ``line`` looks like a solution marker (one ``#``, lower case, text after END) but is none."""
    return bool(NEAR_MARKER_RE.search(line)) and not (BEGIN_RE.match(line) or END_RE.match(line))


def _refuse_near_miss(line: str, where: str, number: int) -> None:
    if near_miss(line):
        raise ValueError(
            f"{where}, line {number}: {line.strip()!r} looks like a solution marker but is not one, so its answer "
            f"would reach the students; write the markers on lines of their own, exactly {BEGIN!r} (a description "
            f"may follow) and {END!r}"
        )


def _description(rest: str) -> str:
    return rest.strip().lstrip(":-").strip()


def _inside_string(lines_before: list[str]) -> bool:
    """Whether a triple-quoted string is open at this point of a code cell (a good-enough count)."""
    text = "\n".join(lines_before)
    return text.count('"""') % 2 == 1 or text.count("'''") % 2 == 1


def _stub(cell_type: str, indent: str, exercise: str, description: str, in_string: bool) -> str:
    label = f"Exercise {exercise}: {description}" if description else f"Exercise {exercise}"
    if cell_type == "markdown":
        return f"{indent}**Your answer here.** ({label})"
    if in_string:
        return f"{indent}Your answer here. ({label})"
    text = f"Exercise {exercise}: {description or 'write your code here'}"
    return f'{indent}raise NotImplementedError("{_escape(text)}")'


def _escape(text: str) -> str:
    """``text`` as the inside of a double-quoted Python string literal."""
    return text.replace("\\", "\\\\").replace('"', '\\"')


def strip_cell(source: str, cell_type: str, number: int, first_k: int, where: str) -> tuple[str, list[Region]]:
    """Replace every marked region of one cell's source by its stub; return the new source and the regions.

    Raises:
        ValueError: for unbalanced or nested markers, naming ``where`` and the line.
    """
    out: list[str] = []
    regions: list[Region] = []
    lines = source.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        _refuse_near_miss(line, where, i + 1)
        if END_RE.match(line):
            raise ValueError(f"{where}, line {i + 1}: {END!r} without a {BEGIN!r} above it")
        begin = BEGIN_RE.match(line)
        if begin is None:
            out.append(line)
            i += 1
            continue
        start = i
        body: list[str] = []
        i += 1
        while i < len(lines) and not END_RE.match(lines[i]):
            _refuse_near_miss(lines[i], where, i + 1)
            if BEGIN_RE.match(lines[i]):
                raise ValueError(
                    f"{where}, line {i + 1}: a new {BEGIN!r} before the {END!r} of line {start + 1}"
                )
            body.append(lines[i])
            i += 1
        if i == len(lines):
            raise ValueError(f"{where}, line {start + 1}: {BEGIN!r} has no {END!r} in the same cell")
        exercise = f"{number}.{first_k + len(regions)}"
        in_string = cell_type == "code" and _inside_string(lines[:start])
        out.append(_stub(cell_type, begin["indent"], exercise, _description(begin["rest"]), in_string))
        regions.append(Region(exercise, tuple(body)))
        i += 1  # past the END line
    return "\n".join(out), regions


def has_markers(cell: NotebookNode) -> bool:
    """Whether any line of the cell's source is a solution marker, or looks like one."""
    return any(MARKER_RE.match(line) or near_miss(line) for line in cell.source.split("\n"))


def without_lecturer_cells(nb: NotebookNode) -> NotebookNode:
    """A deep copy of ``nb`` with its lecturer-only cells left out, outputs and run state cleared."""
    clean = copy.deepcopy(nb)
    clean.cells = [cell for cell in clean.cells if lecturer_only(cell) is None]
    for cell in clean.cells:
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.metadata.pop("execution", None)  # run timestamps, should a lecture copy carry any
    clean.metadata.pop("widgets", None)
    return clean


def process(nb: NotebookNode, number: int, name: str = "notebook") -> tuple[NotebookNode, list[Region]]:
    """The student copy of ``nb`` and its regions, in cell order."""
    student = without_lecturer_cells(nb)
    regions: list[Region] = []
    for index, cell in enumerate(student.cells):
        where = f"{name}, cell {index}"
        if cell.cell_type in ("code", "markdown"):
            cell.source, found = strip_cell(cell.source, cell.cell_type, number, len(regions) + 1, where)
            regions += found
        elif has_markers(cell):
            raise ValueError(f"{where}: solution markers are only read in code and Markdown cells")
    ensure_ids(student, name)
    return student, regions


def make_student_copy(nb: NotebookNode, number: int) -> NotebookNode:
    """The student copy of a lecture notebook; ``nb`` itself is left unchanged.

    Args:
        nb: a v4 lecture notebook.
        number: the notebook's ``N``, used in the exercise labels ``N.k``.

    Returns:
        a new notebook: lecturer-only cells dropped, regions stubbed, outputs,
        execution counts and widget state cleared.
    """
    return process(nb, number)[0]


def student_text(path: Path) -> tuple[str, list[Region]]:
    """The exact text of the student copy of the lecture notebook at ``path``, and its regions."""
    student, regions = process(read_notebook(path), notebook_number(path), path.name)
    return dumps(student), regions
