"""``notebooks/exercises/``: the student copies, regenerated without ever losing a student's work.

The tool writes, next to the copies, a manifest ``.generated.json`` (committed)
that records for every copy the SHA-256 of the text it last generated and of the
lecture notebook it came from::

    {"copies": {"02_imitation.ipynb": {"copy_sha256": "...", "source_sha256": "..."}}, "format": 1, ...}

A copy on disk is then one of:

- *current*: equal to what the lecture notebook gives today;
- *generated*: equal to what the tool last wrote (the lecture changed since):
  it is replaced;
- *edited*: anything else, a student's work: it is never replaced nor removed,
  unless ``force``, which first saves it to ``.backup/<YYYYmmdd-HHMMSS>/`` in the
  same folder (ignored by git, hidden by Jupyter);
- *foreign*: a notebook the manifest does not list (``03_x-Copy1.ipynb``, a
  student's own): never touched, not even with ``force``.

A generated copy whose lecture notebook is gone is removed. The check tells a
stale copy (the manifest's hash differs from what the lecture gives today: the
lecture changed and nobody regenerated) from an edited one (the file's hash
differs from the manifest's: a student's work, a problem only when ``strict``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from flappy.exercises.leaks import find_leaks
from flappy.exercises.manifest import MANIFEST_NAME, Backups, Generated, backup_hint, read_manifest, write_manifest
from flappy.exercises.notebooks import (
    STUDENT_FOLDER,
    file_hash,
    lecture_notebooks,
    reads_notebook,
    require_dir,
    text_hash,
)
from flappy.exercises.strip import student_text

REGENERATE = "`python -m flappy.exercises`"
FORCE = "`python -m flappy.exercises --force`"


@dataclass
class Written:
    """What :func:`write_student_copies` did, file by file."""

    written: list[Path] = field(default_factory=list)
    removed: list[Path] = field(default_factory=list)
    backups: list[tuple[Path, Path]] = field(default_factory=list)  # (the copy, where it was saved)
    kept: list[Path] = field(default_factory=list)  # edited copies, left as they are
    left_alone: list[Path] = field(default_factory=list)  # notebooks the tool did not generate


@dataclass
class Checked:
    """What :func:`check_student_copies` found: ``problems`` fail; ``students`` are a student's work, left alone."""

    problems: list[str] = field(default_factory=list)
    students: list[str] = field(default_factory=list)


def student_dir(src_dir: Path | str, dst_dir: Path | str | None) -> Path:
    """``dst_dir``, or by default ``src_dir / "exercises"``."""
    return Path(src_dir) / STUDENT_FOLDER if dst_dir is None else Path(dst_dir)


def _state(target: Path, expected_hash: str | None, entry: Generated | None) -> str:
    """``missing``, ``current``, ``generated`` (as last written), ``edited`` (listed, changed) or ``foreign``."""
    if not target.exists():
        return "missing"
    found = file_hash(target)
    if found == expected_hash:
        return "current"
    if entry is not None and found == entry.copy_sha256:
        return "generated"
    return "edited" if entry is not None else "foreign"


def write_student_copies(
    src_dir: Path | str, dst_dir: Path | str | None = None, *, force: bool = False, now: float | None = None
) -> Written:
    """Write the student copy of every ``NN_*.ipynb`` in ``src_dir`` into ``dst_dir``, keeping students' work.

    Current copies are not touched; copies as last generated are replaced;
    edited copies are kept (or, with ``force``, backed up and replaced); generated
    copies whose lecture notebook is gone are removed (edited ones only with
    ``force``, after a backup); notebooks the manifest does not list are never
    touched. The manifest is rewritten when anything it records changed.

    Args:
        src_dir: the lecture notebooks (``notebooks/``).
        dst_dir: where the copies go; by default ``src_dir / "exercises"``.
        force: replace or remove edited copies too, after saving them into ``.backup/``.
        now: the time that names the backup folder (default: now).

    Returns:
        what was written, removed, backed up, kept and left alone.
    """
    src_dir = Path(src_dir)
    dst_dir = student_dir(src_dir, dst_dir)
    require_dir(src_dir)
    dst_dir.mkdir(parents=True, exist_ok=True)
    old = read_manifest(dst_dir)
    entries = dict(old)
    done = Written()
    backups = Backups(dst_dir, now)
    sources = lecture_notebooks(src_dir)
    for path in sources:
        text, _ = student_text(path)
        target, expected = dst_dir / path.name, text_hash(text)
        state = _state(target, expected, old.get(path.name))
        if state in ("edited", "foreign"):
            if not force:
                done.kept.append(target)
                continue
            done.backups.append((target, backups.save(target)))
        if state != "current":
            target.write_text(text, encoding="utf-8", newline="\n")
            done.written.append(target)
        entries[path.name] = Generated(file_hash(path), expected)
    names = {p.name for p in sources}
    for extra in sorted(dst_dir.glob("*.ipynb")):
        if extra.name in names:
            continue
        state = _state(extra, None, old.get(extra.name))
        if state == "foreign":
            done.left_alone.append(extra)
            continue
        if state == "edited":
            if not force:
                done.kept.append(extra)
                continue
            done.backups.append((extra, backups.save(extra)))
        extra.unlink()
        done.removed.append(extra)
        del entries[extra.name]
    for name in list(entries):
        if name not in names and not (dst_dir / name).exists():
            del entries[name]  # its lecture notebook and its copy are both gone
    write_manifest(dst_dir, entries)
    return done


def check_student_copies(
    src_dir: Path | str, dst_dir: Path | str | None = None, *, strict: bool = False
) -> Checked:
    """Every way ``dst_dir`` differs from what :func:`write_student_copies` would write, or leaks.

    Args:
        src_dir: the lecture notebooks (``notebooks/``); none at all is in sync.
        dst_dir: the student copies; by default ``src_dir / "exercises"``.
        strict: count edited copies and notebooks the tool did not generate as
            problems (a clean clone, in CI); else they are a student's, and listed apart.

    Returns:
        ``problems``, one readable line each (empty when in sync): missing or stale
        copies, an outdated manifest, unbalanced markers in a lecture notebook, and
        answer text or lecturer-only cells in a generated copy; and ``students``:
        the edited or foreign notebooks left alone.
    """
    src_dir = Path(src_dir)
    dst_dir = student_dir(src_dir, dst_dir)
    require_dir(src_dir)
    checked = Checked()
    entries = read_manifest(dst_dir) if dst_dir.is_dir() else {}
    mine = checked.problems if strict else checked.students
    sources = lecture_notebooks(src_dir)
    for path in sources:
        target = dst_dir / path.name
        shown = target.as_posix()
        try:
            text, regions = student_text(path)
            checked.problems += find_leaks(reads_notebook(text), regions, shown)
        except ValueError as err:
            checked.problems.append(f"{path.as_posix()}: {err}")
            continue
        entry, expected = entries.get(path.name), text_hash(text)
        state = _state(target, expected, entry)
        keep_it = (
            f"which keeps this copy: it differs from the generated one; {FORCE} replaces it after saving it "
            f"into {backup_hint(dst_dir)}"
        )
        if state == "missing":
            checked.problems.append(f"{shown}: missing; run {REGENERATE} to write it")
        elif entry is None:
            checked.problems.append(
                f"{shown}: not listed in {MANIFEST_NAME}; run {REGENERATE}"
                + ("" if state == "current" else f" ({keep_it})")
            )
        elif entry.copy_sha256 != expected:
            why = (
                f"{path.as_posix()} changed since it was generated"
                if entry.source_sha256 != file_hash(path)
                else "the generator's output changed since it was generated"
            )
            if state == "current":
                checked.problems.append(f"{dst_dir.as_posix()}/{MANIFEST_NAME}: out of date for {path.name}; "
                                        f"run {REGENERATE}")
            else:
                checked.problems.append(
                    f"{shown}: stale, {why}; run {REGENERATE}" + (f" ({keep_it})" if state == "edited" else "")
                )
        elif state == "edited":
            mine.append(
                f"{shown}: differs from the copy generated from {path.as_posix()} (edited by hand); "
                f"{FORCE} replaces it after saving it into {backup_hint(dst_dir)}"
            )
    names = {p.name for p in sources}
    for extra in sorted(dst_dir.glob("*.ipynb")) if dst_dir.is_dir() else []:
        if extra.name in names:
            continue
        state = _state(extra, None, entries.get(extra.name))
        if state == "generated":
            checked.problems.append(
                f"{extra.as_posix()}: extra, generated from {(src_dir / extra.name).as_posix()}, which is gone; "
                f"run {REGENERATE} to remove it"
            )
        elif state == "edited":
            mine.append(
                f"{extra.as_posix()}: generated from {(src_dir / extra.name).as_posix()}, which is gone, and "
                f"edited since; {FORCE} removes it after saving it into {backup_hint(dst_dir)}"
            )
        else:
            mine.append(
                f"{extra.as_posix()}: not generated by flappy.exercises (no lecture notebook "
                f"{(src_dir / extra.name).as_posix()}); left alone"
            )
    for name in sorted(set(entries) - names):
        if not (dst_dir / name).exists():
            checked.problems.append(f"{dst_dir.as_posix()}/{MANIFEST_NAME}: lists {name}, which is gone; "
                                    f"run {REGENERATE}")
    return checked

