"""What a student copy must not contain: a solution marker, an answer line, or a lecturer-only cell.

Every cell is searched, whatever its type, and in every part: its source, its
outputs, its attachments and its metadata; so is the notebook's own metadata.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any

from nbformat import NotebookNode

from flappy.exercises.strip import MARKER_RE, Region, lecturer_only, near_miss

MIN_LEAK_LENGTH = 8  # shorter solution lines ("return x") are too common to count as a leak


def _is_trivial(line: str) -> bool:
    stripped = line.strip()
    return len(stripped) < MIN_LEAK_LENGTH or stripped.startswith("#") or not re.search(r"\w", stripped)


def _strings(value: Any, where: str) -> Iterator[tuple[str, str]]:
    """Every string inside a JSON-like value, with where it sits (``outputs[0].data.text/plain``)."""
    if isinstance(value, str):
        yield where, value
    elif isinstance(value, dict):
        for key in sorted(value):
            yield from _strings(value[key], f"{where}.{key}")
    elif isinstance(value, list):
        if value and all(isinstance(item, str) for item in value):  # a multi-line string stored as a list
            yield where, "".join(value)
        else:
            for i, item in enumerate(value):
                yield from _strings(item, f"{where}[{i}]")


def _cell_texts(cell: NotebookNode) -> Iterator[tuple[str, str]]:
    yield "", cell.get("source", "")
    for part in ("outputs", "attachments", "metadata"):
        if cell.get(part):
            yield from _strings(cell[part], part)


def find_leaks(student: NotebookNode, regions: list[Region], name: str = "notebook") -> list[str]:
    """Everything in a student copy that gives an answer away or belongs to the lecturer.

    That is: a solution marker line; a non-trivial solution line (stripped, at
    least 8 characters long, not a comment, not only punctuation) equal to a
    stripped line anywhere in the copy; and a lecturer-only cell.

    Args:
        student: the student copy.
        regions: the regions of its lecture notebook, as :func:`flappy.exercises.strip.process` gives them.
        name: how the problems name the copy.

    Returns:
        one readable line per problem, empty when the copy is clean.
    """
    answers: dict[str, str] = {}
    for region in regions:
        for line in region.lines:
            if not _is_trivial(line):
                answers.setdefault(line.strip(), region.exercise)
    problems = []
    texts = [(f"{name}: notebook metadata{where}", text) for where, text in _strings(student.metadata, "")]
    for index, cell in enumerate(student.cells):
        reason = lecturer_only(cell)
        if reason is not None:
            problems.append(f"{name}: cell {index} is lecturer-only ({reason}) and must not be in a student copy")
        texts += [(f"{name}: cell {index}{', ' + where if where else ''}", text) for where, text in _cell_texts(cell)]
    for where, text in texts:
        for number, line in enumerate(text.split("\n"), start=1):
            if MARKER_RE.match(line) or near_miss(line):
                problems.append(f"{where}, line {number} still has a solution marker: {line.strip()!r}")
            elif line.strip() in answers:
                problems.append(
                    f"{where}, line {number} leaks the answer to Exercise "
                    f"{answers[line.strip()]}: {line.strip()!r} (if regenerating does not remove it, the "
                    "lecture notebook repeats this line outside the solution region: reword one of them)"
                )
    return problems
