"""The series as an nbgrader course: ``python -m flappy.exercises --nbgrader DIR``.

It writes ``DIR/nbgrader_config.py`` and, for every lecture notebook with at
least one solution region, ``DIR/source/<NN_name>/<NN_name>.ipynb``: the
lecture notebook without its lecturer-only cells and outputs, each cell carrying
``metadata.nbgrader`` (schema 3), so that nbgrader itself strips, locks and grades:

- a code cell with solution regions that is followed (next code cell) by a check
  cell is an *autograded answer* (``solution``); nbgrader replaces each
  ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region by its stub;
- a Markdown cell with regions, or a code cell with regions and no check after
  it (a free-text reflection), is a *manually graded answer* (``solution`` and
  ``grade``, :data:`MANUAL_POINTS` points);
- every call ``fb.checks.check_x(...)`` of a check cell that comes after an
  exercise gets a companion *autograded test* cell right after the check cell,
  worth ``POINTS["check_x"]``::

      result = fb.checks.check_x(answer)
      assert result.status == "correct", result.message
      used = fb.checks.runs_in_lesson(fb.checks.check_x, answer)  # when the lesson uses it
      assert used.status == "correct", used.message

  the second assertion runs the lesson's own use of the answer, at its smallest
  (:mod:`flappy.checks.lesson`): an answer that passes its check but crashes the
  lesson's next cell gets no points;
- every solution cell carries ``metadata.flappy.stub``, the student copy's text
  of the cell; nbgrader's ``generate_assignment`` releases that text instead of its
  own ``# YOUR CODE HERE`` (:class:`flappy.exercises.nbgrader_stubs.StudentStubs`,
  set in the course's ``nbgrader_config.py``), so the stubs keep their hints;

- every other cell, the check cells included, is *read-only* (``locked``); the
  check cells still give the student their immediate feedback.

The same lecture notebooks always give byte-identical files. Regenerating
replaces only what it last wrote and keeps a lecturer's edits
(:func:`update_course`).
"""

from __future__ import annotations

import ast
import contextlib
import re
from pathlib import Path

from nbformat import NotebookNode
from nbformat.v4 import new_code_cell

from flappy.exercises.confine import lecture_name_problems, require_apart, require_inside, require_lecture_folder
from flappy.exercises.keep import Written, discard, place
from flappy.exercises.manifest import (
    BACKUP_FOLDER,
    COURSE,
    MANIFEST_NAME,
    Backups,
    Generated,
    read_manifest,
    write_manifest,
)
from flappy.exercises.notebooks import (
    dumps,
    ensure_ids,
    file_hash,
    notebook_number,
    read_notebook,
    require_dir,
    require_lectures,
    text_hash,
)
from flappy.exercises.strip import has_markers, strip_cell, without_lecturer_cells

COURSE_ID = "flappy-bc"
EXECUTE_TIMEOUT = 600  # seconds per cell; notebook 07 trains for about 30 s, its DAgger cell for about 50 s
# Points of the autograded test of each checker, that is of each exercise it checks.
POINTS = {
    "check_window_chunks": 2,  # 2.1 window_chunks
    "check_bc_policy": 3,  # 3.1-3.2 BCPolicy
    "check_mse_loss": 2,  # 4.1 mse_loss
    "check_mse_minimiser": 1,  # 4.2 best_constant
    "check_trap_answers": 2,  # 5.1 the trap in three answers (the 5.2 reflection is graded by hand)
    "check_flow_pair": 2,  # 6.1 flow_pair
}
DEFAULT_POINTS = 1  # a checker the table does not list yet
MANUAL_POINTS = 2  # each manually graded answer: a Markdown answer, or a code answer no checker reads
COURSE_ABOUT = (
    "Written by `python -m flappy.exercises --nbgrader DIR`: the SHA-256 of each course file as last written. "
    "A file whose hash differs was edited by hand and is only replaced with --force, after a backup into .backup/."
)
CHECK_CALL_RE = re.compile(r"^(?:\w+\.)*checks\.(?P<name>check_\w+)$")


def _nbgrader(grade_id: str, *, solution=False, grade=False, locked=False, points: float = 0) -> dict:
    meta = {
        "grade": grade,
        "grade_id": grade_id,
        "locked": locked,
        "schema_version": 3,
        "solution": solution,
        "task": False,
    }
    if grade:
        meta["points"] = points
    return meta


def check_calls(source: str, where: str = "cell") -> list[tuple[str, str]]:
    """The ``fb.checks.check_x(...)`` calls of a code cell: ``(checker name, call text)``, in order."""
    try:
        tree = ast.parse(source)
    except SyntaxError as err:
        raise ValueError(f"{where}: cannot be parsed as Python to find its checks: {err}") from None
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            match = CHECK_CALL_RE.match(ast.unparse(node.func))
            if match:
                calls.append((node.lineno, node.col_offset, match["name"], ast.get_source_segment(source, node)))
    return [(name, text) for _, _, name, text in sorted(calls)]


def _test_source(checker: str, call: str) -> str:
    """The autograded test of one check call: the check's verdict, then the lesson's own use of the answer."""
    from flappy.checks.lesson import USES as LESSON_USES  # the checkers load torch: only a course needs them

    source = f'result = {call}\nassert result.status == "correct", result.message'
    if checker not in LESSON_USES:
        return source
    tree = ast.parse(call, mode="eval").body
    answer = ", ".join(ast.unparse(arg) for arg in tree.args) if isinstance(tree, ast.Call) else ""
    return (
        f"{source}\nused = fb.checks.runs_in_lesson(fb.checks.{checker}, {answer})  # the lesson's own use of it\n"
        'assert used.status == "correct", used.message'
    )


def _safe_id(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "-", text)


def course_notebook(nb: NotebookNode, number: int, name: str = "notebook") -> NotebookNode:
    """The nbgrader source version of a lecture notebook; ``nb`` itself is left unchanged.

    Raises:
        ValueError: for unbalanced markers, or a check cell that is not Python.
    """
    course = without_lecturer_cells(nb)
    ensure_ids(course, name)
    labels: dict[int, str] = {}  # cell index -> the label of its first region
    found = 0
    for index, cell in enumerate(course.cells):
        if cell.cell_type in ("code", "markdown"):
            stub, regions = strip_cell(cell.source, cell.cell_type, number, found + 1, f"{name}, cell {index}")
            if regions:
                cell.metadata["flappy"] = {"stub": stub}  # what the release shows: the student copy's stub
                labels[index] = regions[0].exercise if len(regions) == 1 else (
                    f"{regions[0].exercise}-{regions[-1].exercise.split('.')[-1]}"
                )
            found += len(regions)
        elif has_markers(cell):
            raise ValueError(f"{name}, cell {index}: solution markers are only read in code and Markdown cells")
    code = [i for i, cell in enumerate(course.cells) if cell.cell_type == "code"]
    next_code = {i: next((j for j in code if j > i), None) for i in range(len(course.cells))}
    cells: list[NotebookNode] = []
    used: set[str] = set()
    last_label = None
    for index, cell in enumerate(course.cells):
        cells.append(cell)
        label = labels.get(index)
        if label is not None:
            last_label = label
            following = next_code[index]
            checked = (
                cell.cell_type == "code"
                and following is not None
                and following not in labels
                and check_calls(course.cells[following].source, f"{name}, cell {following}")
            )
            grade_id = f"exercise_{_safe_id(label).replace('-', '_')}"
            if checked:
                cell.metadata["nbgrader"] = _nbgrader(grade_id, solution=True)
            else:
                cell.metadata["nbgrader"] = _nbgrader(grade_id, solution=True, grade=True, points=MANUAL_POINTS)
            continue
        cell.metadata["nbgrader"] = _nbgrader(f"locked_{_safe_id(cell.id)}", locked=True)
        if cell.cell_type != "code" or last_label is None:
            continue
        for checker, call in check_calls(cell.source, f"{name}, cell {index}"):
            base = f"test_{last_label.replace('.', '_').replace('-', '_')}_{checker}"
            grade_id, n = base, 1
            while grade_id in used:
                n += 1
                grade_id = f"{base}_{n}"
            used.add(grade_id)
            test = new_code_cell(
                _test_source(checker, call),
                metadata={"slideshow": {"slide_type": "skip"}, "nbgrader": _nbgrader(
                    grade_id, grade=True, locked=True, points=POINTS.get(checker, DEFAULT_POINTS)
                )},
            )
            test["id"] = grade_id.replace("_", "-")
            cells.append(test)
    course.cells = cells
    return course


def config_text(assignments: list[str]) -> str:
    """The text of ``nbgrader_config.py`` for these assignments."""
    listed = "".join(f"    {name!r},\n" for name in assignments)
    return f'''"""nbgrader configuration of the course, written by `python -m flappy.exercises --nbgrader DIR`.

Run every nbgrader command from this folder, in the Python environment where
`flappy` is installed (`make setup`): the notebooks `import flappy as fb`, and
their kernel is that same Python (nbgrader runs the `python3` kernel, which
jupyter_client starts with the Python running nbgrader).
"""

import importlib.util
import os
import sys

c = get_config()  # noqa: F821 (nbgrader provides it)

# nbgrader runs `alembic` (the gradebook's version table) from PATH: this Python's own bin goes first, so
# `.venv/bin/nbgrader ...` works as typed whether or not the environment is activated.
BIN = os.path.dirname(sys.executable)
if BIN not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = BIN + os.pathsep + os.environ.get("PATH", "")

HERE = os.path.dirname(os.path.abspath(__file__))
# The assignments, one per lecture notebook with exercises; `nbgrader generate_assignment NAME`
# adds each to the gradebook on its first run.
ASSIGNMENTS = [
{listed}]

c.CourseDirectory.course_id = {COURSE_ID!r}
c.CourseDirectory.root = HERE
c.CourseDirectory.db_url = "sqlite:///" + os.path.join(HERE, "gradebook.db")

# Whole notebooks run unattended: the slowest cell (DAgger, in 07) takes about a minute.
c.ExecutePreprocessor.timeout = {EXECUTE_TIMEOUT}
c.Execute.timeout = {EXECUTE_TIMEOUT}
c.Execute.interrupt_on_timeout = True

# Progress bars would fill the feedback with stderr output.
os.environ.setdefault("TQDM_DISABLE", "1")
os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")

if importlib.util.find_spec("flappy") is None:
    raise SystemExit(
        "nbgrader_config.py: this Python cannot import flappy, which every notebook needs; "
        "run nbgrader from the environment `make setup` builds (.venv/bin/nbgrader)"
    )

# Released stubs are the student copies' (the exercise's label and task), not "# YOUR CODE HERE".
from flappy.exercises.nbgrader_stubs import autograde_sanitizers, preprocessors  # noqa: E402

c.GenerateAssignment.preprocessors = preprocessors()
# A test cell a student deleted is put back and graded, with a warning, not silently scored 0.
c.Autograde.sanitize_preprocessors = autograde_sanitizers()
c.RestoreDeletedTests.source_dir = os.path.join(HERE, "source")
'''


def update_course(src_dir: Path | str, course_dir: Path | str, *, force: bool = False) -> Written:
    """Write ``nbgrader_config.py`` and ``source/`` of the course into ``course_dir``, keeping a lecturer's edits.

    The student copies' rule: ``course_dir/.generated.json`` records the hash of
    every file as last written; a file still as written is replaced when its
    lecture changes (atomically, re-checked right before the replace), one edited
    by hand is kept (with ``force``: saved into ``course_dir/.backup/`` first), and
    the assignment of a lecture notebook that is gone is removed on the same
    terms. Nothing else in ``course_dir`` (release, submitted, autograded, the
    gradebook) is touched, and nothing at all when a path it would write
    leads out of ``course_dir`` (:mod:`flappy.exercises.confine`).

    Returns:
        what was written, kept, backed up and removed; ``sources``: the source
        notebooks, one per assignment, in name order.
    """
    src_dir, course_dir = Path(src_dir), Path(course_dir)
    require_dir(src_dir)
    require_apart(src_dir, course_dir, "--nbgrader")
    require_lecture_folder(src_dir)
    lectures = require_lectures(src_dir)
    planned: dict[str, tuple[str, str]] = {}  # path in the course -> (text, hash of its lecture notebook)
    for path in lectures:
        lecture = read_notebook(path)
        if not any(cell.cell_type in ("code", "markdown") and has_markers(cell) for cell in lecture.cells):
            continue
        text = dumps(course_notebook(lecture, notebook_number(path), path.name))
        planned[f"source/{path.stem}/{path.name}"] = (text, file_hash(path))
    assignments = [name.split("/")[1] for name in planned]
    planned["nbgrader_config.py"] = (config_text(assignments), "")
    old = read_manifest(course_dir, COURSE)
    require_inside(course_dir, [course_dir / n for n in (BACKUP_FOLDER, MANIFEST_NAME, *planned, *old)])
    course_dir.mkdir(parents=True, exist_ok=True)
    entries, done, backups = dict(old), Written(problems=lecture_name_problems(src_dir)), Backups(course_dir)
    for name, (text, source_hash) in planned.items():
        target = course_dir / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if place(target, text, old.get(name), done, backups, force):
            entries[name] = Generated(source_hash, text_hash(text))
    for name in sorted(set(old) - set(planned)):  # the assignment of a lecture notebook that is gone
        target = course_dir / name
        if not target.exists() or discard(target, old[name], done, backups, force):
            del entries[name]
            with contextlib.suppress(OSError):
                target.parent.rmdir()  # its folder, if nothing else is in it
    write_manifest(course_dir, entries, COURSE_ABOUT, COURSE)
    done.sources = [course_dir / name for name in planned if name.startswith("source/")]
    return done


def write_course(src_dir: Path | str, course_dir: Path | str, *, force: bool = False) -> list[Path]:
    """:func:`update_course`, returning only the source notebooks, one per assignment, in name order."""
    return update_course(src_dir, course_dir, force=force).sources
