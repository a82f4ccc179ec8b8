"""The lecture notebooks as their users meet them: slides metadata, and a check after every exercise."""

from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = sorted(Path(__file__).parents[1].glob("notebooks/[0-9][0-9]_*.ipynb"))


def test_there_are_lecture_notebooks():
    assert len(NOTEBOOKS) >= 5


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_cell_has_slideshow_metadata(path):
    nb = nbformat.read(path, as_version=4)
    missing = [i for i, cell in enumerate(nb.cells) if "slide_type" not in cell.metadata.get("slideshow", {})]
    assert not missing, f"{path.name}: cells {missing} have no slideshow slide_type"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_exercise_is_followed_by_its_check(path):
    nb = nbformat.read(path, as_version=4)
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    for i, cell in enumerate(code):
        if "### BEGIN SOLUTION" in cell.source:
            following = code[i + 1].source if i + 1 < len(code) else ""
            shows = ("fb.checks.check_", "fb.checks.reflection(", "fb.experiment.reflect(")  # a check, or a reflection
            assert any(call in following for call in shows), (
                f"{path.name}: the exercise cell starting {cell.source.splitlines()[0]!r} has no check cell after it"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_opens_with_what_you_will_learn_and_closes_with_a_summary(path):
    nb = nbformat.read(path, as_version=4)
    assert "**You will learn**" in nb.cells[0].source
    shown = [cell for cell in nb.cells if cell.metadata.get("slideshow", {}).get("slide_type") != "notes"]
    closing = shown[-2:] if shown[-1].source.startswith("### Questions") else shown[-1:]  # its own sub-slide
    assert "## Summary" in closing[0].source, \
        "the last cell a student sees is the summary, or its questions after it (notes may follow)"


@pytest.mark.parametrize("path", NOTEBOOKS + sorted(NOTEBOOKS[0].parent.glob("exercises/*.ipynb")),
                         ids=lambda p: str(p.relative_to(p.parents[1])))
def test_no_run_timestamps_are_committed(path):
    """`make execute` runs with record_timing off, so a re-run changes only what the cells print."""
    nb = nbformat.read(path, as_version=4)
    stamped = [i for i, cell in enumerate(nb.cells) if "execution" in cell.metadata]
    assert not stamped, f"{path.name}: cells {stamped} carry execution timestamps; run `make execute`"


def _slides(nb):
    """The cells of each slide: a slide or sub-slide cell and the cells after it, until the next one."""
    groups: list[list] = []
    for cell in nb.cells:
        kind = cell.metadata.get("slideshow", {}).get("slide_type")
        if kind in ("slide", "subslide") or not groups:
            groups.append([])
        groups[-1].append(cell)
    return groups


def _shows_a_picture(cell) -> bool:
    if cell.cell_type != "code" or cell.metadata.get("slideshow", {}).get("slide_type") in ("skip", "notes"):
        return False
    data = [o.get("data", {}) for o in cell.get("outputs", [])]
    return any("image/png" in d or "application/vnd.jupyter.widget-view+json" in d for d in data)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_slide_with_a_figure_or_a_widget_has_speaker_notes(path):
    nb = nbformat.read(path, as_version=4)
    bare = [next((c.source.splitlines() or [""])[0] for c in group if c.cell_type == "markdown")
            if any(c.cell_type == "markdown" for c in group) else "(no heading)"
            for group in _slides(nb)
            if any(map(_shows_a_picture, group))
            and not any(c.metadata.get("slideshow", {}).get("slide_type") == "notes" for c in group)]
    assert not bare, f"{path.name}: slides with a figure or widget and no notes cell: {bare}"


# Read from the back of a room at the live deck's 18.6 px code (issue 20): longer code goes to flappy or a skipped cell.
MAX_CODE_LINES_ON_A_SLIDE = 8


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_slide_shows_more_than_eight_lines_of_code(path):
    nb = nbformat.read(path, as_version=4)
    crowded = []
    for group in _slides(nb):
        shown = [c for c in group if c.cell_type == "code"
                 and c.metadata.get("slideshow", {}).get("slide_type") not in ("skip", "notes")]
        lines = sum(len(c.source.splitlines()) for c in shown)
        if lines > MAX_CODE_LINES_ON_A_SLIDE:
            heading = next((c.source.splitlines()[0] for c in group if c.cell_type == "markdown"), "(no heading)")
            crowded.append(f"{heading!r}: {lines} lines")
    assert not crowded, (f"{path.name}: slides with more than {MAX_CODE_LINES_ON_A_SLIDE} lines of code "
                         f"(move code to flappy or a skipped cell, or split the slide): {crowded}")
