"""Finding, reading and writing the series' notebooks, byte for byte reproducibly."""

from __future__ import annotations

import copy
import hashlib
import re
from pathlib import Path

import nbformat
from nbformat import NotebookNode

LECTURE_RE = re.compile(r"^(?P<number>\d+)_.+\.ipynb$")
DEFAULT_SRC = Path("notebooks")
STUDENT_FOLDER = "exercises"  # the student copies live in this subfolder of the lecture notebooks


def notebook_number(path: Path | str) -> int:
    """The ``N`` of ``NN_topic.ipynb``, or a ValueError for a name that does not start with digits."""
    match = LECTURE_RE.match(Path(path).name)
    if match is None:
        raise ValueError(f"lecture notebooks are named NN_topic.ipynb, got {Path(path).name!r}")
    return int(match["number"])


def lecture_notebooks(src_dir: Path | str) -> list[Path]:
    """The ``NN_*.ipynb`` files directly inside ``src_dir``, sorted by name (a folder so named is no notebook)."""
    return sorted(p for p in Path(src_dir).glob("*.ipynb") if LECTURE_RE.match(p.name) and not p.is_dir())


def require_dir(src_dir: Path) -> None:
    """A FileNotFoundError that says what to do when the lecture notebook folder is not there."""
    if not src_dir.is_dir():
        raise FileNotFoundError(
            f"no lecture notebook folder {src_dir.resolve()}: run from the repository root or pass --src"
        )


def require_lectures(src_dir: Path) -> list[Path]:
    """:func:`lecture_notebooks` of ``src_dir``, or a FileNotFoundError when it holds none."""
    found = lecture_notebooks(src_dir)
    if not found:
        raise FileNotFoundError(
            f"no lecture notebooks (NN_topic.ipynb) in {src_dir.as_posix()}: pass --src the folder that holds them"
        )
    return found


def read_notebook(path: Path | str) -> NotebookNode:
    """Read a v4 notebook exactly as stored: no conversion, and no ids drawn at random.

    Raises:
        ValueError: naming the notebook, when it is not UTF-8 or not a v4 notebook.
        OSError: when it cannot be read at all (a folder, no permission).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{Path(path).as_posix()} cannot be read as a notebook: it is not UTF-8 text ({err.reason} "
                         f"at byte {err.start}); open it in Jupyter and save it again") from None
    return reads_notebook(text, Path(path).as_posix())


def reads_notebook(text: str, name: str = "notebook") -> NotebookNode:
    """:func:`read_notebook` for a notebook's text; ``name`` says which in an error."""
    try:
        nb = nbformat.reader.reads(text)
    except (ValueError, nbformat.ValidationError) as err:
        raise ValueError(f"{name} cannot be read as a notebook: {err}") from None
    if nb.nbformat != 4:
        raise ValueError(f"{name}: nbformat {nb.nbformat} is not supported; open and save it in Jupyter (v4)")
    return nb


def dumps(nb: NotebookNode) -> str:
    """The notebook as text in nbformat's own stable layout (sorted keys, indent 1, final newline)."""
    text = nbformat.writes(copy.deepcopy(nb), version=nbformat.NO_CONVERT)
    return text if text.endswith("\n") else text + "\n"


def text_hash(text: str) -> str:
    """SHA-256 of ``text`` with its line ends made ``\\n``, so that a CRLF checkout hashes the same."""
    return _bytes_hash(text.encode("utf-8"))


def file_hash(path: Path) -> str:
    """:func:`text_hash` of a file's content (any bytes: a copy broken by hand still has a hash)."""
    return _bytes_hash(path.read_bytes())


def _bytes_hash(data: bytes) -> str:
    return hashlib.sha256(data.replace(b"\r\n", b"\n")).hexdigest()


def ensure_ids(nb: NotebookNode, name: str) -> None:
    """Give cells that lack a unique id a stable one, so that nbformat does not draw a random one."""
    if (nb.nbformat, nb.nbformat_minor) < (4, 5):
        return
    seen: set[str] = set()
    for index, cell in enumerate(nb.cells):
        if cell.get("id") in seen or not cell.get("id"):
            digest = hashlib.sha1(f"{name}:{index}:{cell.source}".encode()).hexdigest()
            cell["id"] = f"cell-{digest[:12]}"
        seen.add(cell["id"])
