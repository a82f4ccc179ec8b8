"""Where the lecturer tools may write: inside the folder each one owns, never the lectures, never through a link.

The student copies go to ``SRC/exercises`` (or a ``--dst`` outside SRC), the
nbgrader course to a ``--nbgrader`` folder outside SRC. Before a tool writes
anything it resolves every path it may write, replace, remove or back up
(symlinks followed) and refuses the run when one lands outside its folder: an
assignment folder or a ``.backup`` linked to the lectures would otherwise
replace a lecture notebook. It also refuses a SRC that is a folder this tool
wrote (copies of the copies), and :func:`lecture_name_problems` reports the
notebooks of SRC that would silently get no copy or share a number.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from flappy.exercises.manifest import MANIFEST_NAME, manifest_kind
from flappy.exercises.notebooks import LECTURE_RE, STUDENT_FOLDER, lecture_notebooks, notebook_number


def require_apart(src_dir: Path, dst_dir: Path, name: str = "--dst") -> None:
    """A ValueError when ``dst_dir`` is the lecture folder, contains it, or lies inside it.

    The student copies (``name`` ``--dst``) may go to ``SRC/exercises``; the
    nbgrader course (``--nbgrader``) goes outside SRC altogether, so that it can
    never be taken for, nor replace, the student copies.
    """
    src, dst = src_dir.resolve(), dst_dir.resolve()
    default = (src / STUDENT_FOLDER).resolve()
    if dst == src or src.is_relative_to(dst):
        where = "is" if dst == src else "contains"
        raise ValueError(f"{name} {dst_dir.as_posix()} {where} the lecture folder {src_dir.as_posix()}, which this "
                         f"tool never writes; pass a folder of its own, for example {default.as_posix()}")
    if not dst.is_relative_to(src):
        return
    if name != "--dst":
        raise ValueError(f"{name} {dst_dir.as_posix()} lies inside the lecture folder {src_dir.as_posix()}, where "
                         f"the lectures and the student copies live; put the course in a folder outside it, for "
                         f"example {(src.parent / 'course').as_posix()}")
    if not dst.is_relative_to(default):
        raise ValueError(f"{name} {dst_dir.as_posix()} lies inside the lecture folder {src_dir.as_posix()}; the "
                         f"student copies go to {(src_dir / STUDENT_FOLDER).as_posix()} or a folder outside it")


def require_lecture_folder(src_dir: Path) -> None:
    """A ValueError when ``src_dir`` holds a manifest: it is the student copies or a course, not the lectures."""
    kind = manifest_kind(src_dir) or "files"
    if (src_dir / MANIFEST_NAME).exists():
        raise ValueError(f"--src {src_dir.as_posix()} holds {MANIFEST_NAME}, so it is a folder of {kind} "
                         "that this tool wrote, not of lecture notebooks; pass --src the lecture folder (notebooks)")


def require_inside(folder: Path, targets: Iterable[Path]) -> None:
    """A ValueError when a path the tool may write resolves outside ``folder`` (a symlink leads out of it)."""
    root = folder.resolve()
    for target in targets:
        real = target.resolve()
        if real == root or not real.is_relative_to(root):
            raise ValueError(
                f"{target.as_posix()} leads to {real.as_posix()}, outside {folder.as_posix()} (a symlink on the "
                f"way); this tool writes only inside {folder.as_posix()}: remove the link, or move it away, and run "
                "again (nothing was written)"
            )


def _renamed(stem: str) -> str:
    """A lecture name close to ``stem``: ``08-new topic`` -> ``08_new_topic.ipynb``."""
    words = re.sub(r"[^0-9A-Za-z]+", "_", stem).strip("_") or "topic"
    return f"{words}.ipynb" if LECTURE_RE.match(f"{words}.ipynb") else f"NN_{words}.ipynb"


def lecture_name_problems(src_dir: Path) -> list[str]:
    """The notebooks of ``src_dir`` that get no copy (not ``NN_topic.ipynb``) or share a number with another."""
    problems = [
        f"{path.as_posix()}: not named NN_topic.ipynb (digits, an underscore, a topic), so it gets no student copy "
        f"and no assignment; rename it (for example {_renamed(path.stem)}) or move it out of the lecture folder"
        for path in sorted(Path(src_dir).glob("*.ipynb"))
        if not LECTURE_RE.match(path.name) and not path.name.startswith(".") and not path.is_dir()
    ]
    by_number: dict[int, list[Path]] = {}
    for path in lecture_notebooks(src_dir):
        by_number.setdefault(notebook_number(path), []).append(path)
    for number, paths in sorted(by_number.items()):
        if len(paths) > 1:
            problems.append(f"{', '.join(p.as_posix() for p in paths)}: {len(paths)} lectures with the number "
                            f"{number}, so their exercises share the labels {number}.k; renumber all but one")
    return problems
