"""The manifest ``.generated.json`` of the student copies, and the backups of copies a student edited.

The manifest tells a copy as the tool last wrote it (which may be replaced)
from a student's work (which may not). It sits beside the copies, is committed,
and is written sorted and stable::

    {
     "about": "...",
     "copies": {
      "02_imitation_and_the_expert.ipynb": {"copy_sha256": "<hex>", "source_sha256": "<hex>"}
     },
     "format": 1,
     "kind": "student copies"
    }

``copy_sha256`` hashes the copy as written, ``source_sha256`` the lecture
notebook it came from (both reading CRLF as LF). ``kind`` says which tool wrote
it, :data:`STUDENT_COPIES` or :data:`COURSE` (the nbgrader course keeps one
too), and a tool refuses a folder whose manifest is the other's. A manifest
written before the kind was recorded is told by its names: a course lists
``nbgrader_config.py``. Every name is a path inside the folder: a copy's is a
plain file name, a course file's a relative path without ``..``. Backups go to
``.backup/<YYYYmmdd-HHMMSS>/<name>.ipynb`` beside the copies: hidden by
Jupyter's file browser, ignored by git, and never taken for a lesson.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from flappy import files

MANIFEST_NAME = ".generated.json"
MANIFEST_FORMAT = 1
STUDENT_COPIES = "student copies"
COURSE = "nbgrader course"
_TOOL = {STUDENT_COPIES: "`python -m flappy.exercises`", COURSE: "`python -m flappy.exercises --nbgrader DIR`"}
BACKUP_FOLDER = ".backup"
_ABOUT = (
    "Written by `python -m flappy.exercises`: the SHA-256 of each student copy as last generated and of "
    "its lecture notebook. A copy whose hash differs is a student's work and is only replaced with --force, "
    "after a backup into .backup/."
)


@dataclass(frozen=True)
class Generated:
    """What the manifest records of one copy: the hashes of its lecture notebook and of the text written."""

    source_sha256: str
    copy_sha256: str


def _kind_of(data: dict) -> str:
    """The kind a manifest records, or for an untagged one (written before kinds), the kind its names show."""
    if "kind" in data:
        if data["kind"] not in _TOOL:
            raise ValueError(f"kind {data['kind']!r}, this tool reads {STUDENT_COPIES!r} or {COURSE!r}")
        return data["kind"]
    names = data["copies"]
    return COURSE if "nbgrader_config.py" in names or any(str(n).startswith("source/") for n in names) else (
        STUDENT_COPIES)


def manifest_kind(folder: Path) -> str | None:
    """Which tool's manifest ``folder`` holds (:data:`STUDENT_COPIES` or :data:`COURSE`), None if none or unreadable."""
    try:
        return _kind_of(json.loads((folder / MANIFEST_NAME).read_text(encoding="utf-8")))
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def bad_name(name: str, kind: str) -> str | None:
    """What is wrong with a manifest entry's name, or None for a path inside the folder that this kind writes."""
    parts = name.split("/")
    if not name or "\\" in name or name.startswith("/") or ":" in parts[0] or {"", ".", ".."} & set(parts):
        return "is not a path inside"
    if kind == STUDENT_COPIES and (len(parts) > 1 or not name.endswith(".ipynb")):
        return "is not the file name of a notebook in"
    return None


def read_manifest(dst_dir: Path, kind: str = STUDENT_COPIES) -> dict[str, Generated]:
    """The manifest of ``dst_dir`` (empty when there is none), or a ValueError when it cannot be read.

    Raises:
        ValueError: when it is damaged, is the other tool's (``kind``), or names a file outside ``dst_dir``.
    """
    path = dst_dir / MANIFEST_NAME
    if not path.exists():
        return {}
    redo = f"restore it from git, or delete it and run {_TOOL[kind][:-1]} --force`"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("format") != MANIFEST_FORMAT:
            raise ValueError(f"format {data.get('format')!r}, this tool reads {MANIFEST_FORMAT}")
        found = _kind_of(data)
        entries = {name: Generated(entry["source_sha256"], entry["copy_sha256"])
                   for name, entry in data["copies"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"{path.as_posix()} cannot be read ({err}); {redo}") from None
    if found != kind:
        raise ValueError(
            f"{dst_dir.as_posix()} holds the {found} of {_TOOL[found]} ({path.as_posix()} says so), and "
            f"{_TOOL[kind]} writes the {kind} only into a folder of their own: pass another folder"
        )
    for name in entries:
        why = bad_name(name, kind)
        if why is not None:
            raise ValueError(f"{path.as_posix()} lists {name!r}, which {why} {dst_dir.as_posix()}; every name is "
                             f"{'a notebook file name' if kind == STUDENT_COPIES else 'a relative path without ..'} "
                             f"there: {redo}")
    return entries


def manifest_text(entries: dict[str, Generated], about: str = _ABOUT, kind: str = STUDENT_COPIES) -> str:
    """The manifest as the tool writes it: sorted keys, one entry per copy, a final newline."""
    copies = {
        name: {"copy_sha256": entry.copy_sha256, "source_sha256": entry.source_sha256}
        for name, entry in sorted(entries.items())
    }
    data = {"about": about, "copies": copies, "format": MANIFEST_FORMAT, "kind": kind}
    return json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False) + "\n"


def write_manifest(dst_dir: Path, entries: dict[str, Generated], about: str = _ABOUT,
                   kind: str = STUDENT_COPIES) -> None:
    """Write the manifest of ``dst_dir`` atomically, unless it already says exactly this."""
    path, text = dst_dir / MANIFEST_NAME, manifest_text(entries, about, kind)
    if not path.is_file() or path.read_bytes() != text.encode("utf-8"):
        files.write_text(path, text)


def backup_hint(dst_dir: Path) -> str:
    """Where ``--force`` saves an edited copy, for a message."""
    return f"{(dst_dir / BACKUP_FOLDER).as_posix()}/<date-time>/"


class Backups:
    """Saves edited copies into one ``.backup/<YYYYmmdd-HHMMSS>/`` folder per run, made on the first save."""

    def __init__(self, dst_dir: Path, now: float | None = None):
        self.root = dst_dir / BACKUP_FOLDER
        self.stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
        self.folder: Path | None = None

    def save(self, path: Path) -> Path:
        """Copy ``path`` into this run's backup folder (atomically); return the copy's path.

        Raises:
            OSError: naming the backup folder, when it cannot be made or written (then nothing is replaced).
        """
        try:
            if self.folder is None:
                folder, n = self.root / self.stamp, 1
                while folder.exists():
                    n += 1
                    folder = self.root / f"{self.stamp}-{n}"
                folder.mkdir(parents=True)
                self.folder = folder
            backup = self.folder / path.name
            files.write_bytes(backup, path.read_bytes())
        except OSError as err:
            raise OSError(
                f"cannot save {path.as_posix()} into {self.root.as_posix()}/ before replacing it ({err.strerror}); "
                f"nothing was replaced: make {self.root.as_posix()} a folder you can write, or move it away"
            ) from None
        return backup
