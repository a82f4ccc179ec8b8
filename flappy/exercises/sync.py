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

A generated copy whose lecture notebook is gone is removed. Every copy is
written atomically (:mod:`flappy.files`), and the file is hashed again right
before the replace: a save that lands in between is kept, never overwritten.
The lecture folder itself is never written: a destination that is, or
contains, the lecture folder is refused, and so is every path that a symlink
leads out of the destination (:mod:`flappy.exercises.confine`).

The check's rule: a copy the tool wrote (its hash is the manifest's) whose
lecture then changed is *stale*, a problem; a filled-in copy is a student's
work and never stale, whatever the lecture did since (a problem only when
``strict``). A listed copy that cannot be opened as a notebook (a write cut
off half way, a damaged file) is always a problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from flappy.exercises.answers import copy_leaks
from flappy.exercises.confine import lecture_name_problems, require_apart, require_inside, require_lecture_folder
from flappy.exercises.keep import Written, discard, place, state_of, unreadable
from flappy.exercises.leaks import find_leaks
from flappy.exercises.manifest import (
    BACKUP_FOLDER,
    MANIFEST_NAME,
    Backups,
    Generated,
    backup_hint,
    read_manifest,
    write_manifest,
)
from flappy.exercises.notebooks import (
    STUDENT_FOLDER,
    file_hash,
    read_notebook,
    reads_notebook,
    require_dir,
    require_lectures,
    text_hash,
)
from flappy.exercises.strip import student_text

REGENERATE = "`python -m flappy.exercises`"
FORCE = "`python -m flappy.exercises --force`"


@dataclass
class Checked:
    """What :func:`check_student_copies` found: ``problems`` fail; ``students`` are a student's work, left alone."""

    problems: list[str] = field(default_factory=list)
    students: list[str] = field(default_factory=list)


def student_dir(src_dir: Path | str, dst_dir: Path | str | None) -> Path:
    """``dst_dir``, or by default ``src_dir / "exercises"``."""
    return Path(src_dir) / STUDENT_FOLDER if dst_dir is None else Path(dst_dir)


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
    require_apart(src_dir, dst_dir)
    require_lecture_folder(src_dir)
    sources = require_lectures(src_dir)
    old = read_manifest(dst_dir)
    texts = {path: student_text(path)[0] for path in sources}
    require_inside(dst_dir, [dst_dir / BACKUP_FOLDER, dst_dir / MANIFEST_NAME, *(dst_dir / p.name for p in sources),
                             *(dst_dir / name for name in old)])
    dst_dir.mkdir(parents=True, exist_ok=True)
    entries = dict(old)
    done = Written()
    backups = Backups(dst_dir, now)
    for path, text in texts.items():
        if place(dst_dir / path.name, text, old.get(path.name), done, backups, force):
            entries[path.name] = Generated(file_hash(path), text_hash(text))
    names = {p.name for p in sources}
    for extra in sorted(dst_dir.glob("*.ipynb")):
        if extra.name not in names and discard(extra, old.get(extra.name), done, backups, force):
            entries.pop(extra.name, None)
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
        src_dir: the lecture notebooks (``notebooks/``); a folder without any is an error.
        dst_dir: the student copies; by default ``src_dir / "exercises"``.
        strict: count edited copies and notebooks the tool did not generate as
            problems (a clean clone, in CI); else they are a student's, and listed apart.

    Returns:
        ``problems``, one readable line each (empty when in sync): missing or stale
        copies, copies that cannot be opened, an outdated manifest, unbalanced
        markers in a lecture notebook, answer text or lecturer-only cells in a
        generated copy, and complete definitions there that a checker accepts
        (:mod:`flappy.exercises.answers`); and ``students``: the edited or foreign
        notebooks left alone.
    """
    src_dir = Path(src_dir)
    dst_dir = student_dir(src_dir, dst_dir)
    require_dir(src_dir)
    require_apart(src_dir, dst_dir)
    require_lecture_folder(src_dir)
    sources = require_lectures(src_dir)
    checked = Checked(problems=lecture_name_problems(src_dir))
    entries = read_manifest(dst_dir) if dst_dir.is_dir() else {}
    mine = checked.problems if strict else checked.students
    lectures, copies = {}, {}
    for path in sources:
        target = dst_dir / path.name
        shown = target.as_posix()
        try:
            text, regions = student_text(path)
            lectures[shown], copies[shown] = read_notebook(path), reads_notebook(text)
            checked.problems += find_leaks(copies[shown], regions, shown)
        except ValueError as err:
            checked.problems.append(f"{path.as_posix()}: {err}")
            continue
        entry, expected = entries.get(path.name), text_hash(text)
        state = state_of(target, expected, entry)
        replace = f"{FORCE} replaces it after saving it into {backup_hint(dst_dir)}"
        if state == "missing":
            checked.problems.append(f"{shown}: missing; run {REGENERATE} to write it")
        elif state == "folder":
            checked.problems.append(f"{shown}: a folder, where the student copy goes; move it away, then run "
                                    f"{REGENERATE}")
        elif state in ("edited", "foreign") and unreadable(target) is not None:
            checked.problems.append(
                f"{shown}: cannot be opened ({unreadable(target)}); a write was cut off or the file was damaged: "
                f"{replace}"
            )
        elif entry is None:
            if state == "current":
                checked.problems.append(f"{shown}: not listed in {MANIFEST_NAME}; run {REGENERATE}")
            else:
                mine.append(f"{shown}: not listed in {MANIFEST_NAME} and differs from the generated copy, so it is "
                            f"taken for a student's work; {replace}")
        elif state == "current":
            if entry.copy_sha256 != expected:
                checked.problems.append(f"{dst_dir.as_posix()}/{MANIFEST_NAME}: out of date for {path.name}; "
                                        f"run {REGENERATE}")
        elif state == "generated":
            why = (
                f"{path.as_posix()} changed since it was generated"
                if entry.source_sha256 != file_hash(path)
                else "the generator's output changed since it was generated"
            )
            checked.problems.append(f"{shown}: stale, {why}; run {REGENERATE}")
        else:  # edited: a student's work, never stale
            news = "" if entry.copy_sha256 == expected else f"; {path.as_posix()} changed since"
            mine.append(f"{shown}: differs from the copy generated from {path.as_posix()} (edited by hand{news}); "
                        f"{replace}")
    names = {p.name for p in sources}
    for extra in sorted(dst_dir.glob("*.ipynb")) if dst_dir.is_dir() else []:
        if extra.name in names:
            continue
        state = state_of(extra, None, entries.get(extra.name))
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
    checked.problems += copy_leaks(lectures, copies)
    return checked

