"""Replacing a file only when that loses nobody's work: the rule of the student copies and the nbgrader course.

A tool-written folder keeps a manifest of the hash of every file as the tool
last wrote it (:mod:`flappy.exercises.manifest`). A file still as written is
the tool's own and may be replaced; anything else is a person's work, kept, or
with ``force`` saved into ``.backup/`` first. The file is hashed again right
before the atomic replace (:mod:`flappy.files`), so a save that lands between
the tool's look and its write is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from flappy import files
from flappy.exercises.manifest import Backups, Generated
from flappy.exercises.notebooks import file_hash, read_notebook, text_hash


@dataclass
class Written:
    """What :func:`write_student_copies` (or the nbgrader course's writer) did, file by file."""

    written: list[Path] = field(default_factory=list)
    removed: list[Path] = field(default_factory=list)
    backups: list[tuple[Path, Path]] = field(default_factory=list)  # (the copy, where it was saved)
    kept: list[Path] = field(default_factory=list)  # edited copies, left as they are
    left_alone: list[Path] = field(default_factory=list)  # notebooks the tool did not generate
    saved_meanwhile: list[Path] = field(default_factory=list)  # changed while the tool wrote: kept
    unreadable: list[tuple[Path, str]] = field(default_factory=list)  # kept, but they cannot be opened
    blocked: list[Path] = field(default_factory=list)  # a folder sits where a file should go
    sources: list[Path] = field(default_factory=list)  # the nbgrader course: its source notebooks
    problems: list[str] = field(default_factory=list)  # the nbgrader course: lectures misnamed, answers leaked


def _hash(target: Path) -> str | None:
    """The file's hash; None when there is no file."""
    return file_hash(target) if target.is_file() else None


def state_of(target: Path, expected_hash: str | None, entry: Generated | None) -> str:
    """``missing``, ``folder`` (one is in the way), ``current``, ``generated`` (as last written), ``edited`` or
    ``foreign`` (not listed)."""
    if target.is_dir():
        return "folder"
    if not target.exists():
        return "missing"
    found = file_hash(target)
    if found == expected_hash:
        return "current"
    if entry is not None and found == entry.copy_sha256:
        return "generated"
    return "edited" if entry is not None else "foreign"


def unreadable(target: Path) -> str | None:
    """Why ``target`` cannot be opened as a notebook, or None if it can."""
    try:
        read_notebook(target)
    except (ValueError, OSError) as err:
        return str(err)
    return None


def place(target: Path, text: str, entry: Generated | None, done: Written, backups: Backups, force: bool) -> bool:
    """Write ``text`` to ``target`` unless that would lose someone's work; True if ``target`` now holds it.

    What the tool last wrote (``entry``) is replaced; anything else is kept,
    or with ``force`` saved by ``backups`` first. The file is hashed again
    right before the atomic replace, so a save that lands meanwhile is kept.
    """
    expected = text_hash(text)
    state = state_of(target, expected, entry)
    if state == "folder":
        done.blocked.append(target)
        return False
    if state == "current":
        return True
    seen = _hash(target)
    if state in ("edited", "foreign"):
        if not force:
            why = unreadable(target) if target.suffix == ".ipynb" and state == "edited" else None
            if why is None:
                done.kept.append(target)
            else:
                done.unreadable.append((target, why))
            return False
        done.backups.append((target, backups.save(target)))
    if not files.write_text(target, text, unchanged=lambda: _hash(target) == seen):
        done.saved_meanwhile.append(target)
        return False
    done.written.append(target)
    return True


def discard(target: Path, entry: Generated | None, done: Written, backups: Backups, force: bool) -> bool:
    """Remove a file the tool wrote whose source is gone, keeping someone's work; True if it is gone."""
    state = state_of(target, None, entry)
    if state == "foreign":
        done.left_alone.append(target)
        return False
    if state == "folder":
        done.blocked.append(target)
        return False
    seen = _hash(target)
    if state == "edited":
        if not force:
            done.kept.append(target)
            return False
        done.backups.append((target, backups.save(target)))
    if _hash(target) != seen:
        done.saved_meanwhile.append(target)
        return False
    target.unlink()
    done.removed.append(target)
    return True
