"""Student copies of the lecture notebooks: solutions stripped, outputs cleared.

The lecture notebooks ``notebooks/NN_topic.ipynb`` are the single source. An
answer sits between two marker lines (nbgrader's, at any indentation)::

    ### BEGIN SOLUTION: build the three Linear layers
    self.net = ...
    ### END SOLUTION

The text after ``BEGIN SOLUTION`` (an optional ``:`` first) describes the task.
In the student copy the region becomes, at the marker's indentation:

- in a code cell: ``raise NotImplementedError("Exercise N.k: <description>")``;
- in a Markdown cell: ``**Your answer here.** (Exercise N.k: <description>)``;
- inside a triple-quoted string of a code cell (a prose answer that a checker
  reads, such as ``writeup = \"\"\"...\"\"\"``): ``Your answer here. (Exercise N.k: ...)``.

``N`` is the notebook's number (``03_bc_policy.ipynb`` -> 3) and ``k`` counts the
regions of that notebook from 1, in cell order. Outputs, execution counts, run
timestamps and widget state are cleared; everything else (cell ids, tags, slideshow metadata)
is kept. The same lecture notebook always gives a byte-identical copy.

Usage, from the repository root::

    python -m flappy.exercises           # write notebooks/exercises/
    python -m flappy.exercises --check   # exit 1 if a copy is stale, missing, extra or leaks an answer
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbformat import NotebookNode

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
BEGIN_RE = re.compile(r"^(?P<indent>[ \t]*)### BEGIN SOLUTION(?P<rest>(?:[\s:-].*)?)$")
END_RE = re.compile(r"^[ \t]*### END SOLUTION\s*$")
MARKER_RE = re.compile(r"^[ \t]*### (BEGIN|END) SOLUTION")
LECTURE_RE = re.compile(r"^(?P<number>\d+)_.+\.ipynb$")
MIN_LEAK_LENGTH = 8  # shorter solution lines ("return x") are too common to count as a leak

DEFAULT_SRC = Path("notebooks")
STUDENT_FOLDER = "exercises"  # the student copies live in this subfolder of the lecture notebooks


@dataclass(frozen=True)
class Region:
    """One marked answer: its label ``"N.k"`` and the lines between its markers."""

    exercise: str
    lines: tuple[str, ...]


def notebook_number(path: Path | str) -> int:
    """The ``N`` of ``NN_topic.ipynb``, or a ValueError for a name that does not start with digits."""
    match = LECTURE_RE.match(Path(path).name)
    if match is None:
        raise ValueError(f"lecture notebooks are named NN_topic.ipynb, got {Path(path).name!r}")
    return int(match["number"])


def lecture_notebooks(src_dir: Path | str) -> list[Path]:
    """The ``NN_*.ipynb`` files directly inside ``src_dir``, sorted by name."""
    return sorted(p for p in Path(src_dir).glob("*.ipynb") if LECTURE_RE.match(p.name))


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


def _strip_cell(
    source: str, cell_type: str, number: int, first_k: int, where: str
) -> tuple[str, list[Region]]:
    """Replace every marked region of one cell's source; return the new source and the regions."""
    out: list[str] = []
    regions: list[Region] = []
    lines = source.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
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


def _process(nb: NotebookNode, number: int, name: str = "notebook") -> tuple[NotebookNode, list[Region]]:
    student = copy.deepcopy(nb)
    regions: list[Region] = []
    for index, cell in enumerate(student.cells):
        where = f"{name}, cell {index}"
        if cell.cell_type in ("code", "markdown"):
            cell.source, found = _strip_cell(cell.source, cell.cell_type, number, len(regions) + 1, where)
            regions += found
        elif any(MARKER_RE.match(line) for line in cell.source.split("\n")):
            raise ValueError(f"{where}: solution markers are only read in code and Markdown cells")
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.metadata.pop("execution", None)  # run timestamps, should a lecture copy carry any
    student.metadata.pop("widgets", None)
    _ensure_ids(student, name)
    return student, regions


def _ensure_ids(nb: NotebookNode, name: str) -> None:
    """Give cells that lack a unique id a stable one, so that nbformat does not draw a random one."""
    if (nb.nbformat, nb.nbformat_minor) < (4, 5):
        return
    seen: set[str] = set()
    for index, cell in enumerate(nb.cells):
        if cell.get("id") in seen or not cell.get("id"):
            digest = hashlib.sha1(f"{name}:{index}:{cell.source}".encode()).hexdigest()
            cell["id"] = f"cell-{digest[:12]}"
        seen.add(cell["id"])


def make_student_copy(nb: NotebookNode, number: int) -> NotebookNode:
    """The student copy of a lecture notebook; ``nb`` itself is left unchanged.

    Args:
        nb: a v4 lecture notebook.
        number: the notebook's ``N``, used in the exercise labels ``N.k``.

    Returns:
        a new notebook: regions stubbed, outputs, execution counts and widget state cleared.
    """
    return _process(nb, number)[0]


def read_notebook(path: Path | str) -> NotebookNode:
    """Read a v4 notebook exactly as stored: no conversion, and no ids drawn at random."""
    try:
        nb = nbformat.reader.reads(Path(path).read_text(encoding="utf-8"))
    except (ValueError, nbformat.ValidationError) as err:
        raise ValueError(f"{Path(path).as_posix()} cannot be read as a notebook: {err}") from None
    if nb.nbformat != 4:
        raise ValueError(f"{path}: nbformat {nb.nbformat} is not supported; open and save it in Jupyter (v4)")
    return nb


def dumps(nb: NotebookNode) -> str:
    """The notebook as text in nbformat's own stable layout (sorted keys, indent 1, final newline)."""
    text = nbformat.writes(copy.deepcopy(nb), version=nbformat.NO_CONVERT)
    return text if text.endswith("\n") else text + "\n"


def student_text(path: Path) -> tuple[str, list[Region]]:
    """The exact text of the student copy of the lecture notebook at ``path``, and its regions."""
    student, regions = _process(read_notebook(path), notebook_number(path), path.name)
    return dumps(student), regions


def _is_trivial(line: str) -> bool:
    stripped = line.strip()
    return len(stripped) < MIN_LEAK_LENGTH or stripped.startswith("#") or not re.search(r"\w", stripped)


def find_leaks(student: NotebookNode, regions: list[Region], name: str = "notebook") -> list[str]:
    """Answer text that survives in a student copy: a marker line, or a non-trivial solution line.

    A solution line is non-trivial when, stripped, it is at least 8 characters long,
    not a comment and not only punctuation. It leaks when any cell of the copy has
    a line equal to it (compared stripped).
    """
    answers: dict[str, str] = {}
    for region in regions:
        for line in region.lines:
            if not _is_trivial(line):
                answers.setdefault(line.strip(), region.exercise)
    problems = []
    for index, cell in enumerate(student.cells):
        for number, line in enumerate(cell.source.split("\n"), start=1):
            if MARKER_RE.match(line):
                problems.append(
                    f"{name}: cell {index}, line {number} still has a solution marker: {line.strip()!r}"
                )
            elif line.strip() in answers:
                problems.append(
                    f"{name}: cell {index}, line {number} leaks the answer to Exercise "
                    f"{answers[line.strip()]}: {line.strip()!r} (if regenerating does not remove it, the "
                    "lecture notebook repeats this line outside the solution region: reword one of them)"
                )
    return problems


def write_student_copies(src_dir: Path | str = DEFAULT_SRC, dst_dir: Path | str | None = None) -> list[Path]:
    """Write the student copy of every ``NN_*.ipynb`` in ``src_dir`` into ``dst_dir``.

    Files whose content is already right are not touched. Generated copies whose
    lecture notebook is gone (``NN_*.ipynb`` in ``dst_dir`` with no source) are removed.

    Args:
        src_dir: the lecture notebooks (``notebooks/``).
        dst_dir: where the copies go; by default ``src_dir / "exercises"``.

    Returns:
        the paths written or removed.
    """
    src_dir = Path(src_dir)
    dst_dir = src_dir / STUDENT_FOLDER if dst_dir is None else Path(dst_dir)
    _require_dir(src_dir)
    dst_dir.mkdir(parents=True, exist_ok=True)
    changed = []
    sources = lecture_notebooks(src_dir)
    for path in sources:
        text, _ = student_text(path)
        target = dst_dir / path.name
        if not target.exists() or target.read_text(encoding="utf-8") != text:
            target.write_text(text, encoding="utf-8", newline="\n")
            changed.append(target)
    names = {p.name for p in sources}
    for extra in lecture_notebooks(dst_dir):
        if extra.name not in names:
            extra.unlink()
            changed.append(extra)
    return changed


def check_student_copies(src_dir: Path | str = DEFAULT_SRC, dst_dir: Path | str | None = None) -> list[str]:
    """Every way ``dst_dir`` differs from what ``write_student_copies`` would write, or leaks.

    Args:
        src_dir: the lecture notebooks (``notebooks/``); none at all is in sync.
        dst_dir: the student copies; by default ``src_dir / "exercises"``.

    Returns:
        one readable line per problem (empty when in sync): missing, stale or extra
        copies, unbalanced markers in a lecture notebook, and answer text in a copy.
    """
    src_dir = Path(src_dir)
    dst_dir = src_dir / STUDENT_FOLDER if dst_dir is None else Path(dst_dir)
    _require_dir(src_dir)
    problems = []
    sources = lecture_notebooks(src_dir)
    for path in sources:
        target = dst_dir / path.name
        shown = target.as_posix()
        try:
            text, regions = student_text(path)
        except ValueError as err:
            problems.append(f"{path.as_posix()}: {err}")
            continue
        if not target.exists():
            problems.append(f"{shown}: missing; run `python -m flappy.exercises` to write it")
            continue
        stored = target.read_text(encoding="utf-8")
        if stored != text:
            problems.append(
                f"{shown}: stale, it differs from the student copy of {path.as_posix()}; "
                "run `python -m flappy.exercises` to regenerate it"
            )
        try:
            problems += find_leaks(read_notebook(target), regions, shown)
        except ValueError as err:  # a copy broken by hand is a problem to report, not a crash
            problems.append(str(err))
    names = {p.name for p in sources}
    for extra in sorted(dst_dir.glob("*.ipynb")) if dst_dir.is_dir() else []:
        if extra.name not in names:
            problems.append(
                f"{extra.as_posix()}: extra, no lecture notebook {(src_dir / extra.name).as_posix()} "
                "generates it; delete it (or run `python -m flappy.exercises`, which removes NN_*.ipynb "
                "extras)"
            )
    return problems


def _require_dir(src_dir: Path) -> None:
    if not src_dir.is_dir():
        raise FileNotFoundError(
            f"no lecture notebook folder {src_dir.resolve()}: run from the repository root or pass --src"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flappy.exercises", description=__doc__.split("\n")[0])
    parser.add_argument(
        "--src", type=Path, default=DEFAULT_SRC, help="lecture notebooks (default: notebooks)"
    )
    parser.add_argument("--dst", type=Path, help="student copies (default: SRC/exercises)")
    parser.add_argument(
        "--check", action="store_true", help="only check that the copies are in sync, write nothing"
    )
    args = parser.parse_args(argv)
    args.dst = args.src / STUDENT_FOLDER if args.dst is None else args.dst
    try:
        if not args.check:
            for path in write_student_copies(args.src, args.dst):
                print(f"{'removed' if not path.exists() else 'wrote'} {path.as_posix()}")
        problems = check_student_copies(args.src, args.dst)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    count = len(lecture_notebooks(args.src))
    if problems:
        print(
            f"{len(problems)} problem(s) with the student copies in {args.dst.as_posix()}:", file=sys.stderr
        )
        for problem in problems:
            print(f"  {problem}", file=sys.stderr)
        return 1
    print(
        f"{count} student cop{'y' if count == 1 else 'ies'} in {args.dst.as_posix()} in sync, no answers "
        "leaked"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
