"""The manifest ``.generated.json`` of the student copies, and the backups of copies a student edited.

The manifest tells a copy as the tool last wrote it (which may be replaced)
from a student's work (which may not). It sits beside the copies, is committed,
and is written sorted and stable::

    {
     "about": "...",
     "copies": {
      "02_imitation_and_the_expert.ipynb": {"copy_sha256": "<hex>", "source_sha256": "<hex>"}
     },
     "format": 1
    }

``copy_sha256`` hashes the copy as written, ``source_sha256`` the lecture
notebook it came from (both reading CRLF as LF). Backups go to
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


def read_manifest(dst_dir: Path) -> dict[str, Generated]:
    """The manifest of ``dst_dir`` (empty when there is none), or a ValueError when it cannot be read."""
    path = dst_dir / MANIFEST_NAME
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("format") != MANIFEST_FORMAT:
            raise ValueError(f"format {data.get('format')!r}, this tool reads {MANIFEST_FORMAT}")
        return {name: Generated(entry["source_sha256"], entry["copy_sha256"]) for name, entry in data["copies"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(
            f"{path.as_posix()} cannot be read ({err}); restore it from git, or delete it and run "
            "`python -m flappy.exercises --force`"
        ) from None


def manifest_text(entries: dict[str, Generated], about: str = _ABOUT) -> str:
    """The manifest as the tool writes it: sorted keys, one entry per copy, a final newline."""
    copies = {
        name: {"copy_sha256": entry.copy_sha256, "source_sha256": entry.source_sha256}
        for name, entry in sorted(entries.items())
    }
    data = {"about": about, "copies": copies, "format": MANIFEST_FORMAT}
    return json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False) + "\n"


def write_manifest(dst_dir: Path, entries: dict[str, Generated], about: str = _ABOUT) -> None:
    """Write the manifest of ``dst_dir`` atomically, unless it already says exactly this."""
    path, text = dst_dir / MANIFEST_NAME, manifest_text(entries, about)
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
