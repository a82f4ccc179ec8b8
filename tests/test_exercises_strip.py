"""The student copy of one notebook: stubs, lecturer-only cells dropped, cleared outputs, kept metadata, leaks."""

from __future__ import annotations

import ast

import nbformat
import pytest
from exercise_notebooks import lecture_notebook, write_lecture_folder
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output, new_raw_cell

from flappy.exercises.leaks import find_leaks
from flappy.exercises.notebooks import dumps, notebook_number
from flappy.exercises.strip import HARNESS_TAG, LECTURER_TAG, lecturer_only, make_student_copy, process
from flappy.exercises.sync import check_student_copies, write_student_copies


def test_regions_become_stubs():
    student = make_student_copy(lecture_notebook(), 3)
    policy, markdown, writeup = student.cells[1].source, student.cells[3].source, student.cells[4].source
    assert '        raise NotImplementedError("Exercise 3.1: build the \\"two\\" layers")' in policy.split("\n")
    assert '        raise NotImplementedError("Exercise 3.2: write your code here")' in policy.split("\n")
    assert "super().__init__()" in policy and "def forward(self, state):" in policy
    assert markdown == "Why does it crash?\n\n**Your answer here.** (Exercise 3.3)"
    assert "Your answer here. (Exercise 3.4: explain the crash)" in writeup.split("\n")
    for cell in student.cells:
        assert "SOLUTION" not in cell.source
        if cell.cell_type == "code":
            ast.parse(cell.source)  # every stub is valid Python


def test_outputs_and_widgets_cleared_everything_else_kept():
    lecture = lecture_notebook()
    before = nbformat.writes(lecture)
    student = make_student_copy(lecture, 3)
    assert nbformat.writes(lecture) == before, "the lecture notebook must not be changed"
    assert "widgets" not in student.metadata
    assert student.metadata.kernelspec == lecture.metadata.kernelspec
    assert (student.nbformat, student.nbformat_minor) == (lecture.nbformat, lecture.nbformat_minor)
    for mine, theirs in zip(student.cells, lecture.cells):
        assert mine.id == theirs.id
        assert mine.metadata == theirs.metadata
        assert mine.cell_type == theirs.cell_type
        if mine.cell_type == "code":
            assert mine.outputs == [] and mine.execution_count is None
    assert student.cells[2].source == lecture.cells[2].source


def test_missing_ids_get_stable_ones_and_old_notebooks_get_none():
    nb = lecture_notebook()
    del nb.cells[0]["id"]
    nb.cells[2].id = nb.cells[1].id  # a duplicate, as a bad merge leaves it
    first, second = (dumps(make_student_copy(nb, 3)) for _ in range(2))
    assert first == second
    ids = [cell.id for cell in nbformat.reads(first, as_version=nbformat.NO_CONVERT).cells]
    assert len(set(ids)) == len(ids)
    old = new_notebook(cells=[new_code_cell("x = 1")])
    old.nbformat_minor = 4
    del old.cells[0]["id"]
    assert "id" not in make_student_copy(old, 1).cells[0]


LECTURER_CELLS = [
    new_markdown_cell("Ask the room first.", metadata={"slideshow": {"slide_type": "notes"}}),
    new_code_cell("answer_key = 42", metadata={"tags": ["nbval-ignore-output", LECTURER_TAG]}),
    new_markdown_cell("**Presenter.** Equivalent answers: `((p - a) ** 2).mean()`."),
    new_markdown_cell("  Presenter: drag the slider to 0.1."),
    new_code_cell('print("hard: mean <= 500", mean <= 500)',
                  metadata={"tags": [HARNESS_TAG], "slideshow": {"slide_type": "skip"}}),
]


@pytest.mark.parametrize("cell", LECTURER_CELLS,
                         ids=["notes", "tagged", "bold-presenter", "presenter-colon", "harness"])
def test_lecturer_only_cells_are_left_out(cell):
    nb = lecture_notebook()
    nb.cells.insert(3, cell)
    cell.id = "for-the-lecturer"
    assert lecturer_only(cell)
    student, regions = process(nb, 3)
    assert [c.id for c in student.cells] == [f"tiny-{i}" for i in range(5)]
    assert [r.exercise for r in regions] == ["3.1", "3.2", "3.3", "3.4"], "dropped cells do not shift the labels"
    assert find_leaks(student, regions) == []


@pytest.mark.parametrize(
    "cell",
    [
        new_markdown_cell("The presenter of this course says: Presenter: no.", metadata={"tags": ["lecture"]}),
        new_code_cell("Presenter = 1", metadata={"slideshow": {"slide_type": "fragment"}}),
        new_raw_cell("**Presenter** in a raw cell is shown as typed"),
    ],
)
def test_students_see_everything_else(cell):
    assert lecturer_only(cell) is None


def test_a_notebook_without_regions_is_copied_with_outputs_cleared(tmp_path):
    src, dst = write_lecture_folder(tmp_path)
    write_student_copies(src, dst)
    intro = nbformat.read(dst / "01_intro.ipynb", as_version=nbformat.NO_CONVERT)
    assert intro.cells[0].source == "1 + 1" and intro.cells[0].outputs == []


LEAK = "        self.net = nn.Sequential(nn.Linear(4, hidden), nn.ReLU(), nn.Linear(hidden, 20))"


@pytest.mark.parametrize(
    "plant, where",
    [
        (lambda cell: setattr(cell, "source", cell.source + "\n" + LEAK), "cell 2, line 2"),
        (lambda cell: setattr(cell, "source", cell.source + "\n### END SOLUTION"), "cell 2, line 2"),
        (
            lambda cell: cell.outputs.append(new_output("stream", name="stdout", text="ok\n" + LEAK.strip())),
            "cell 2, outputs[0].text, line 2",
        ),
        (
            lambda cell: cell.outputs.append(
                new_output("display_data", data={"text/markdown": "Because the average lies at the wall."})
            ),
            "cell 2, outputs[0].data.text/markdown, line 1",
        ),
        (lambda cell: cell.metadata.update(hint={"text": LEAK}), "cell 2, metadata.hint.text, line 1"),
        (
            lambda cell: cell.update(attachments={"a.txt": {"text/plain": "The mean of the two gaps is the wall."}}),
            "cell 2, attachments.a.txt.text/plain, line 1",
        ),
    ],
    ids=["source", "marker", "stream-output", "markdown-output", "metadata", "attachment"],
)
def test_a_leaked_answer_is_found_anywhere_in_a_cell(plant, where):
    student, regions = process(lecture_notebook(), 3)
    plant(student.cells[2])
    problems = find_leaks(student, regions, "copy")
    assert len(problems) == 1 and problems[0].startswith(f"copy: {where} "), problems


def test_leaks_in_notebook_metadata_and_raw_cells_and_lecturer_cells_are_found():
    student, regions = process(lecture_notebook(), 3)
    student.metadata["answers"] = ["Because the average lies at the wall."]
    student.cells.append(new_raw_cell("### BEGIN SOLUTION"))
    student.cells.append(new_markdown_cell("Say it slowly.", metadata={"slideshow": {"slide_type": "notes"}}))
    problems = find_leaks(student, regions, "copy")
    assert len(problems) == 3, problems
    assert "notebook metadata.answers" in problems[1] and "Exercise 3.3" in problems[1]
    assert problems[0] == (
        "copy: cell 6 is lecturer-only (a speaker note (slide_type 'notes')) and must not be in a student copy"
    )
    assert "cell 5, line 1 still has a solution marker" in problems[2]


def test_an_answer_repeated_outside_its_region_is_a_leak(tmp_path):
    src, dst = write_lecture_folder(tmp_path)
    lecture = nbformat.read(src / "03_tiny.ipynb", as_version=4)
    lecture.cells.append(new_markdown_cell("Recap:\n\nBecause the average lies at the wall."))
    lecture.cells[-1].id = "recap"
    nbformat.write(lecture, src / "03_tiny.ipynb")
    write_student_copies(src, dst)
    problems = check_student_copies(src, dst).problems
    assert len(problems) == 1 and "leaks the answer to Exercise 3.3" in problems[0]


@pytest.mark.parametrize(
    "source, message",
    [
        ("### BEGIN SOLUTION\nx = 1", "has no '### END SOLUTION'"),
        ("x = 1\n### END SOLUTION", "without a '### BEGIN SOLUTION'"),
        ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION", "a new '### BEGIN SOLUTION'"),
    ],
)
def test_unbalanced_markers_are_reported_with_their_cell(tmp_path, source, message):
    nb = new_notebook(cells=[new_markdown_cell("intro"), new_code_cell(source)])
    with pytest.raises(ValueError, match="cell 1, line"):
        make_student_copy(nb, 2)
    nbformat.write(nb, tmp_path / "02_broken.ipynb")
    problems = check_student_copies(tmp_path, tmp_path / "exercises").problems
    assert len(problems) == 1 and "02_broken.ipynb" in problems[0] and message in problems[0]


def test_notebook_number_comes_from_the_file_name():
    assert notebook_number("notebooks/03_bc_policy.ipynb") == 3
    assert notebook_number("12_flow.ipynb") == 12
    with pytest.raises(ValueError, match="NN_topic"):
        notebook_number("scratch.ipynb")
