"""nbgrader's solution clearing, with the student copies' stubs instead of ``# YOUR CODE HERE``.

nbgrader's ``ClearSolutions`` replaces every ``### BEGIN SOLUTION`` region by one
fixed stub per language, ``# YOUR CODE HERE / raise NotImplementedError()``, so
a released notebook would lose what the student copies show there: the
exercise's label and task (``raise NotImplementedError("Exercise 5.1: return
{"a": "<letter>", ...}")``), the ``Your answer here.`` of a free-text answer.
:mod:`flappy.exercises.nbgrader_course` stores that text in each solution cell's
``metadata.flappy.stub``; :class:`StudentStubs` releases it, and falls back to
nbgrader's own stub for a cell without one. The course's ``nbgrader_config.py``
puts it in ``GenerateAssignment.preprocessors`` in place of ``ClearSolutions``.

Autograde's own sanitizing overwrites the test cells a student edited, but a
test cell the student *deleted* is simply missing: its points silently become 0
and nothing says why. :class:`RestoreDeletedTests` puts it back where the
source notebook has it, so the answer is graded as a TA would grade it, and
logs a warning naming the student and the test.

Importing this module needs nbgrader (the ``dev`` extras).
"""

from __future__ import annotations

import copy
from pathlib import Path

import nbformat
from nbformat import NotebookNode
from nbgrader.preprocessors import ClearSolutions, NbGraderPreprocessor
from traitlets import Unicode


class StudentStubs(ClearSolutions):
    """``ClearSolutions`` that releases a solution cell's ``metadata.flappy.stub`` when it has one."""

    def _replace_solution_region(self, cell: NotebookNode, language: str) -> bool:
        stub = cell.metadata.get("flappy", {}).get("stub")
        if stub is None:
            return super()._replace_solution_region(cell, language)
        replaced = super()._replace_solution_region(cell, language)  # its checks: nesting, a missing END
        cell.metadata.pop("flappy")
        if replaced:
            cell.source = stub
        return replaced


def _grade_id(cell: NotebookNode) -> str | None:
    return cell.metadata.get("nbgrader", {}).get("grade_id")


def _is_test(cell: NotebookNode) -> bool:
    meta = cell.metadata.get("nbgrader", {})
    return bool(meta.get("grade")) and not meta.get("solution")


class RestoreDeletedTests(NbGraderPreprocessor):
    """Autograde's sanitizing step: each test cell missing from a submission is put back, after the cell that
    precedes it in ``source/``, with a warning in the log. ``source_dir`` is the course's ``source/`` folder."""

    source_dir = Unicode("", help="the course's source/ folder, which holds each assignment's notebooks").tag(
        config=True)

    def preprocess(self, nb: NotebookNode, resources: dict) -> tuple[NotebookNode, dict]:
        info = resources["nbgrader"]
        path = Path(self.source_dir) / info["assignment"] / f"{info['notebook']}.ipynb"
        source = nbformat.read(path, as_version=nbformat.NO_CONVERT)
        present = {_grade_id(c) for c in nb.cells}
        for k, cell in enumerate(source.cells):
            if not _is_test(cell) or _grade_id(cell) in present:
                continue
            present.add(_grade_id(cell))
            before = [_grade_id(c) for c in source.cells[:k] if _grade_id(c)]
            at = next((i + 1 for i in reversed(range(len(nb.cells))) if _grade_id(nb.cells[i]) in before), 0)
            nb.cells.insert(at, copy.deepcopy(cell))
            self.log.warning("%s: the test cell %s of %s was deleted from the submission; it is put back and "
                             "graded", info["student"], _grade_id(cell), info["notebook"])
        return nb, resources


def autograde_sanitizers() -> list:
    """nbgrader's default ``Autograde.sanitize_preprocessors``, with :class:`RestoreDeletedTests` first."""
    from nbgrader.converters import Autograde

    return [RestoreDeletedTests, *Autograde.class_traits()["sanitize_preprocessors"].default()]


def preprocessors() -> list:
    """nbgrader's default ``GenerateAssignment.preprocessors``, with :class:`StudentStubs` for ``ClearSolutions``."""
    from nbgrader.converters import GenerateAssignment

    default = GenerateAssignment.class_traits()["preprocessors"].default()
    return [StudentStubs if p is ClearSolutions else p for p in default]
