"""The series as an nbgrader course: cell metadata, determinism, and real nbgrader grading it end to end."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from exercise_notebooks import lecture_notebook
from nbformat.v4 import new_code_cell, new_markdown_cell

from flappy.exercises.__main__ import main
from flappy.exercises.nbgrader_course import (
    COURSE_ID,
    EXECUTE_TIMEOUT,
    MANUAL_POINTS,
    POINTS,
    check_calls,
    course_notebook,
    write_course,
)
from flappy.exercises.notebooks import lecture_notebooks
from flappy.exercises.strip import BEGIN_RE, END_RE, has_markers, lecturer_only

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
CHEAP = ("02_imitation_and_the_expert", "05_the_mse_loss")  # graded blank, wrong and right; the rest blank and right


# The nbgrader command lines this file runs (validate on 02's answers; the free-text test's generate, autograde
# and validate of a four-cell notebook) each take under 15 s on a quiet 2-core machine, each cell under
# EXECUTE_TIMEOUT: 1800 s is far past 10x a busy machine's time, and still ends a hung run.
NBGRADER_TIMEOUT = 1800


def grading(cell) -> dict:
    return cell.metadata["nbgrader"]


def test_cells_become_answers_tests_and_read_only_cells():
    nb = lecture_notebook()
    nb.cells[2].source = "fb.checks.check_bc_policy(TinyPolicy)"
    nb.cells.insert(3, new_markdown_cell("Equivalent answers...", metadata={"slideshow": {"slide_type": "notes"}}))
    nb.cells.append(new_code_cell("reflection = '''\n### BEGIN SOLUTION\nIt averages.\n### END SOLUTION\n'''"))
    course = course_notebook(nb, 3, "03_tiny.ipynb")
    kinds = [
        (cell.cell_type, grading(cell)["grade_id"], grading(cell)["solution"], grading(cell)["grade"],
         grading(cell)["locked"], grading(cell).get("points"))
        for cell in course.cells
    ]
    assert kinds == [
        ("markdown", "locked_tiny-0", False, False, True, None),
        ("code", "exercise_3_1_2", True, False, False, None),  # autograded answer: a check follows it
        ("code", "locked_tiny-2", False, False, True, None),  # the check cell: read-only, still gives feedback
        ("code", "test_3_1_2_check_bc_policy", False, True, True, POINTS["check_bc_policy"]),
        ("markdown", "exercise_3_3", True, True, False, MANUAL_POINTS),  # free text: graded by hand
        ("code", "exercise_3_4", True, True, False, MANUAL_POINTS),  # no fb.checks call in the next code cell
        ("code", "exercise_3_5", True, True, False, MANUAL_POINTS),  # nothing follows
    ]
    assert course.cells[3].source == (
        'result = fb.checks.check_bc_policy(TinyPolicy)\nassert result.status == "correct", result.message\n'
        "used = fb.checks.runs_in_lesson(fb.checks.check_bc_policy, TinyPolicy)  # the lesson's own use of it\n"
        'assert used.status == "correct", used.message'
    )
    assert course.cells[1].metadata["flappy"]["stub"].count('raise NotImplementedError("Exercise 3.') == 2
    assert "### BEGIN SOLUTION" in course.cells[1].source, "nbgrader strips the regions itself"
    assert all(cell.get("outputs", []) == [] for cell in course.cells)


def test_every_check_call_gets_its_test_and_unknown_checkers_a_default():
    assert check_calls("r = fb.checks.check_a(x)\nprint(fb.checks.check_b(y, z=1))\nfb.checks.hint('a')") == [
        ("check_a", "fb.checks.check_a(x)"),
        ("check_b", "fb.checks.check_b(y, z=1)"),
    ]
    nb = nbformat.v4.new_notebook(cells=[
        new_code_cell("a = '''\n### BEGIN SOLUTION\nx\n### END SOLUTION\n'''"),
        new_code_cell("fb.checks.check_new(a)\nfb.checks.check_new(a)"),
    ])
    tests = [c for c in course_notebook(nb, 5).cells if grading(c)["grade"] and not grading(c)["solution"]]
    assert [grading(c)["grade_id"] for c in tests] == ["test_5_1_check_new", "test_5_1_check_new_2"]
    assert [grading(c)["points"] for c in tests] == [1, 1]


def test_the_course_is_deterministic_and_covers_every_exercise(tmp_path, capsys):
    assert main(["--src", str(NOTEBOOKS), "--nbgrader", str(tmp_path / "a")]) == 0
    assert "wrote the nbgrader course" in capsys.readouterr().out
    write_course(NOTEBOOKS, tmp_path / "b")
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*") if p.is_file())
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    with_exercises = [p for p in lecture_notebooks(NOTEBOOKS) if any(map(has_markers, nbformat.read(p, 4).cells))]
    assert [p.parent.name for p in sorted((tmp_path / "a" / "source").glob("*/*.ipynb"))] == [
        p.stem for p in with_exercises
    ]
    config = (tmp_path / "a" / "nbgrader_config.py").read_text()
    assert f"c.Execute.timeout = {EXECUTE_TIMEOUT}" in config and repr(COURSE_ID) in config
    for path in with_exercises:
        course = nbformat.read(tmp_path / "a" / "source" / path.stem / path.name, as_version=4)
        assert all(lecturer_only(cell) is None and "nbgrader" in cell.metadata for cell in course.cells)
        code = [c for c in course.cells if c.cell_type == "code"]
        tests = [c for c in code if grading(c)["grade"] and not grading(c)["solution"]]
        checks = [c for c in code if grading(c)["locked"] and not grading(c)["grade"]]
        calls = [call for c in checks for call in check_calls(c.source)]
        assert len(tests) == len(calls) >= 1, path.name


# End to end: real nbgrader generates, autogrades and validates the course.


def test_the_docs_first_command_works_with_the_environment_not_activated(tmp_path):
    """nbgrader calls `alembic` from PATH; without the course's PATH fix the gradebook has no version table."""
    import sqlite3

    write_course(NOTEBOOKS, tmp_path)
    nbgrader(tmp_path, "db", "student", "add", "s1")
    tables = {row[0] for row in sqlite3.connect(tmp_path / "gradebook.db").execute(
        "SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert "alembic_version" in tables and "student" in tables


def _path_without_this_python() -> str:
    """PATH as a lecturer's shell has it with the environment not activated: the course's config must cope."""
    here = str(Path(sys.executable).parent)
    return os.pathsep.join(d for d in os.environ.get("PATH", "").split(os.pathsep) if d and d != here)


def nbgrader(course: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=_path_without_this_python())
    done = subprocess.run(
        [sys.executable, "-m", "nbgrader", *args], cwd=course, capture_output=True, text=True, env=env,
        timeout=NBGRADER_TIMEOUT,
    )
    assert done.returncode == 0, f"nbgrader {' '.join(args)}:\n{done.stdout}\n{done.stderr}"
    return done


def _config(course: Path):
    """The course's nbgrader_config.py, loaded as nbgrader loads it."""
    from traitlets.config import Config

    config, path = Config(), course / "nbgrader_config.py"
    namespace = {"get_config": lambda: config, "__file__": str(path)}
    exec(compile(path.read_text(), str(path), "exec"), namespace)
    return config, namespace


def _api(course: Path):
    """nbgrader's own Python API (``nbgrader.apps.NbGraderAPI``, what its formgrader runs) on ``course``: the
    same converters as the command line, in this process, without a Python start-up (about 3 s) a command."""
    from nbgrader.apps import NbGraderAPI

    return NbGraderAPI(config=_config(course)[0])


def _succeeded(result: dict, what: str) -> None:
    assert result["success"], f"nbgrader {what}:\n{result.get('log', '')}\n{result.get('error', '')}"


def _answered(release: nbformat.NotebookNode, source: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """The released notebook with every answer cell typed in as the lecture notebook has it."""
    answers = {grading(c)["grade_id"]: c.source for c in source.cells if grading(c)["solution"]}
    for cell in release.cells:
        if cell.metadata.get("nbgrader", {}).get("solution"):
            cell.source = answers[grading(cell)["grade_id"]]
    return release


def _wrong(answered: nbformat.NotebookNode) -> tuple[nbformat.NotebookNode, str]:
    """``answered`` with the last autograded answer made wrong (``return None``), and that answer's grade id."""
    cell = [c for c in answered.cells if grading(c).get("solution") and not grading(c)["grade"]][-1]
    lines, out, inside = cell.source.split("\n"), [], False
    for line in lines:
        begin = BEGIN_RE.match(line)
        if begin:
            out.append(f"{begin['indent']}return None")
            inside = True
        elif END_RE.match(line):
            inside = False
        elif not inside:
            out.append(line)
    cell.source = "\n".join(out)
    return answered, grading(cell)["grade_id"]


def _points(source: nbformat.NotebookNode, after: str | None = None) -> float:
    """The autograded points of ``source``, or only of the tests that follow the answer ``after``."""
    total, counting = 0.0, after is None
    for cell in source.cells:
        meta = grading(cell)
        if after is not None and meta.get("solution"):
            counting = meta["grade_id"] == after
        if counting and meta["grade"] and not meta["solution"]:
            total += meta["points"]
    return total


def _manual_code_points(source: nbformat.NotebookNode) -> float:
    """The points of the code answers graded by hand: solution cells that are graded themselves."""
    return sum(grading(c)["points"] for c in source.cells
               if c.cell_type == "code" and grading(c).get("solution") and grading(c).get("grade"))


ASSIGNMENTS = [p.stem for p in lecture_notebooks(NOTEBOOKS)
               if any(map(has_markers, nbformat.read(p, as_version=4).cells))]


def _stubs_of_the_student_copy(assignment: str) -> dict[str, str]:
    from flappy.exercises.strip import process

    student, _ = process(nbformat.read(NOTEBOOKS / f"{assignment}.ipynb", as_version=4), int(assignment[:2]))
    return {cell.id: cell.source for cell in student.cells}


# One course an assignment, so that pytest-xdist spreads the notebook runs over the workers; inside it, every
# submission (blank, wrong, answers) is graded through nbgrader's Python API: nbgrader takes about 3 s to start,
# and a course and commands of their own for each submission spent more on starting than on grading. The command
# line is run by validate here and by test_a_free_text_answer_is_graded_by_hand.
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::sqlalchemy.exc.SAWarning")  # nbgrader's gradebook, as on its command line
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_nbgrader_grades_blank_wrong_and_right_submissions(tmp_path, monkeypatch, assignment):
    pytest.importorskip("nbgrader")
    from nbgrader.api import Gradebook

    # not activated, as a lecturer may type it: the course's config puts the environment's bin on PATH for
    # the gradebook's `alembic` (monkeypatch restores PATH afterwards)
    monkeypatch.setenv("PATH", _path_without_this_python())

    started = time.perf_counter()
    course, name = tmp_path / "course", f"{assignment}.ipynb"
    write_course(NOTEBOOKS, course)
    api = _api(course)
    _succeeded(api.generate_assignment(assignment), f"generate_assignment {assignment}")
    source = nbformat.read(course / "source" / assignment / name, as_version=4)
    released = course / "release" / assignment / name
    released_text = released.read_text()
    assert "### BEGIN SOLUTION" not in released_text and "### END SOLUTION" not in released_text
    # the release's stubs are the student copy's, cell for cell
    stubs = _stubs_of_the_student_copy(assignment)
    answers = [cell for cell in nbformat.read(released, as_version=4).cells if grading(cell).get("solution")]
    assert answers and all(cell.source == stubs[cell.id] for cell in answers), assignment
    assert "YOUR CODE HERE" not in "".join(cell.source for cell in answers)

    full = _points(source)
    submissions = {"blank": (nbformat.read(released, as_version=4), 0.0),
                   "answers": (_answered(nbformat.read(released, as_version=4), source), full)}
    if assignment in CHEAP:
        wrong, spoiled = _wrong(_answered(nbformat.read(released, as_version=4), source))
        submissions["wrong"] = (wrong, full - _points(source, after=spoiled))
    for student, (nb, _) in submissions.items():
        folder = course / "submitted" / student / assignment
        folder.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, folder / name)
    for student in submissions:
        _succeeded(api.autograde(assignment, student), f"autograde {assignment} --student {student}")
    assert "NBGRADER_EXECUTION" not in os.environ, "grading in this process left its budget on for the next test"
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id=COURSE_ID) as gb:
        # the maximum also counts code answers graded by hand (5.2's reflection), which autograde leaves at 0
        assert gb.find_assignment(assignment).max_code_score == full + _manual_code_points(source) and full > 0
        scores = {student: gb.find_submission(assignment, student).code_score for student in submissions}
    assert scores == {student: expected for student, (_, expected) in submissions.items()}, \
        f"{assignment}: graded {scores}, out of {full} autograded points"
    if "wrong" in scores:
        assert 0 < scores["wrong"] < full or submissions["wrong"][1] == 0
    if assignment == CHEAP[0]:  # what a student runs before submitting (the answers' full score is the same tests)
        validated = nbgrader(course, "validate", str(course / "submitted" / "answers" / assignment / name))
        assert "Success! Your notebook passes all the tests." in validated.stdout, validated.stdout
    print(f"{assignment}, {len(submissions)} submissions: {time.perf_counter() - started:.0f} s")


def test_the_config_sets_what_nbgrader_needs_to_run_unattended(tmp_path):
    write_course(NOTEBOOKS, tmp_path / "course")
    config, namespace = _config(tmp_path / "course")
    assert config.CourseDirectory.root == str(tmp_path / "course")
    assert config.CourseDirectory.db_url == f"sqlite:///{tmp_path / 'course' / 'gradebook.db'}"
    assert config.CourseDirectory.course_id == COURSE_ID
    assert config.Execute.timeout == config.ExecutePreprocessor.timeout == EXECUTE_TIMEOUT
    assert namespace["ASSIGNMENTS"] == ASSIGNMENTS


@pytest.mark.slow
def test_a_free_text_answer_is_graded_by_hand(tmp_path):
    pytest.importorskip("nbgrader")
    from nbgrader.api import Gradebook

    src = tmp_path / "notebooks"
    src.mkdir()
    cells = [
        new_code_cell("import numpy as np\nimport flappy as fb"),
        new_code_cell(
            "def best_constant(targets):\n    ### BEGIN SOLUTION: the minimiser\n    return float(np.mean(targets))\n"
            "    ### END SOLUTION"
        ),
        new_code_cell("fb.checks.check_mse_minimiser(best_constant)"),
        new_markdown_cell("Why the mean?\n\n### BEGIN SOLUTION\nIts derivative vanishes there.\n### END SOLUTION"),
    ]
    lecture = nbformat.v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "language": "python",
                                                                            "display_name": "Python 3"}})
    nbformat.write(lecture, src / "07_tiny.ipynb")
    course = tmp_path / "course"
    (source,) = write_course(src, course)
    nbgrader(course, "generate_assignment", "07_tiny")
    released = nbformat.read(course / "release" / "07_tiny" / "07_tiny.ipynb", as_version=4)
    assert "**Your answer here.** (Exercise 7.2)" in released.cells[4].source
    assert "derivative" not in released.cells[4].source and "YOUR" not in released.cells[1].source
    assert 'raise NotImplementedError("Exercise 7.1: the minimiser")' in released.cells[1].source
    folder = course / "submitted" / "ada" / "07_tiny"
    folder.mkdir(parents=True)
    nbformat.write(_answered(released, nbformat.read(source, as_version=4)), folder / "07_tiny.ipynb")
    nbgrader(course, "autograde", "07_tiny")
    validated = nbgrader(course, "validate", str(folder / "07_tiny.ipynb"))
    assert "Success! Your notebook passes all the tests." in validated.stdout
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id=COURSE_ID) as gb:
        submission = gb.find_submission("07_tiny", "ada")
        assert (submission.code_score, submission.max_code_score) == (POINTS["check_mse_minimiser"],) * 2
        assert submission.max_written_score == MANUAL_POINTS and submission.needs_manual_grade


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::sqlalchemy.exc.SAWarning")  # nbgrader's gradebook, as on its command line
def test_a_deleted_test_cell_is_put_back_graded_and_reported(tmp_path, monkeypatch):
    """A TA grades the answer, not the missing test: the test comes back from source/, and the log says so."""
    pytest.importorskip("nbgrader")
    from nbgrader.api import Gradebook

    monkeypatch.setenv("PATH", _path_without_this_python())
    assignment = CHEAP[0]
    course, name = tmp_path / "course", f"{assignment}.ipynb"
    write_course(NOTEBOOKS, course)
    api = _api(course)
    _succeeded(api.generate_assignment(assignment), f"generate_assignment {assignment}")
    source = nbformat.read(course / "source" / assignment / name, as_version=4)
    answered = _answered(nbformat.read(course / "release" / assignment / name, as_version=4), source)
    test = next(c for c in answered.cells if grading(c).get("grade") and not grading(c).get("solution"))
    answered.cells.remove(test)
    folder = course / "submitted" / "eve" / assignment
    folder.mkdir(parents=True)
    nbformat.write(answered, folder / name)
    result = api.autograde(assignment, "eve")
    _succeeded(result, f"autograde {assignment} --student eve")
    assert f"the test cell {grading(test)['grade_id']} of {assignment} was deleted" in result["log"]
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id=COURSE_ID) as gb:
        assert gb.find_submission(assignment, "eve").code_score == _points(source) > 0
