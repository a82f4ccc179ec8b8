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

Importing this module needs nbgrader (the ``dev`` extras).
"""

from __future__ import annotations

from nbformat import NotebookNode
from nbgrader.preprocessors import ClearSolutions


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


def preprocessors() -> list:
    """nbgrader's default ``GenerateAssignment.preprocessors``, with :class:`StudentStubs` for ``ClearSolutions``."""
    from nbgrader.converters import GenerateAssignment

    default = GenerateAssignment.class_traits()["preprocessors"].default()
    return [StudentStubs if p is ClearSolutions else p for p in default]
