"""The student's code drives the lesson: yours when its check says correct, the reference otherwise.

Introduced in notebook 02 and used in every notebook after an exercise. A
downstream cell never dies on an unfinished exercise, and never silently runs
the library's answer instead of the student's: one printed line says which ran.

    window_chunks = fb.checks.yours_or_reference(window_chunks, fb.checks.check_window_chunks, fb.window_chunks)
    BCPolicy = fb.checks.yours_or_reference(fb.checks.from_notebook(3, "BCPolicy"),
                                            fb.checks.check_bc_policy, fb.BCPolicy)

:func:`from_notebook` brings a class or function a student wrote in an earlier
notebook into a later one: it runs that notebook's cell which defines it, as
the notebook was last saved, next to the notebook that asks.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from flappy.checks.result import CheckResult

# What an exercise cell may use without importing it: the names every notebook's set-up cell imports.
SETUP = "import math\nimport numpy as np\nimport torch\nfrom torch import nn\nimport flappy as fb\n"


@dataclass(frozen=True)
class NotFound:
    """What :func:`from_notebook` returns when it cannot bring the student's object: the reason."""

    name: str
    reason: str

    def __repr__(self) -> str:
        return f"NotFound({self.name!r}: {self.reason})"


def _defines(source: str, name: str) -> bool:
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return False
    defs = (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)
    return any(isinstance(node, defs) and node.name == name for node in tree.body)


def from_notebook(number: int, name: str, folder: Path | str = ".") -> object:
    """The object ``name`` as defined in notebook ``number`` next to this one, or a :class:`NotFound`.

    Looks for ``NN_*.ipynb`` in ``folder`` (a running notebook's own folder,
    where the lecture or the student copies live), takes the last code cell
    that defines ``name`` at its top level, and runs that cell in a fresh
    namespace holding the set-up imports (``np``, ``torch``, ``nn``, ``fb``).

    Args:
        number: the notebook's number (3 for ``03_chunking_and_the_policy.ipynb``).
        name: the class or function to bring, e.g. ``"BCPolicy"``.
    """
    import nbformat

    paths = sorted(Path(folder).glob(f"{int(number):02d}_*.ipynb"))
    if not paths:
        return NotFound(name, f"no notebook {int(number):02d}_*.ipynb in {Path(folder).resolve()}")
    try:
        cells = nbformat.read(paths[0], as_version=4).cells
    except Exception as error:  # an unreadable file is a reason to report, not to stop the lesson
        return NotFound(name, f"{paths[0].name} cannot be read ({type(error).__name__})")
    sources = [c.source for c in cells if c.cell_type == "code" and _defines(c.source, name)]
    if not sources:
        return NotFound(name, f"{paths[0].name} has no cell that defines {name}")
    namespace: dict = {"__name__": f"notebook_{int(number):02d}"}
    try:
        exec(SETUP, namespace)  # noqa: S102
        exec(compile(sources[-1], f"<{paths[0].name}: {name}>", "exec"), namespace)  # noqa: S102
    except BaseException as error:  # noqa: BLE001  (the student's cell: anything may happen in it)
        if isinstance(error, KeyboardInterrupt):
            raise
        return NotFound(name, f"its cell in {paths[0].name} raised {type(error).__name__}: {error}")
    return namespace[name]


def yours_or_reference(
    yours: object, check: Callable[[object], CheckResult], reference: object, name: str | None = None
) -> object:
    """``yours`` if ``check(yours)`` says correct, else ``reference``; prints one line saying which.

    Args:
        yours: the student's class or function (or a :class:`NotFound` from :func:`from_notebook`).
        check: its checker, e.g. ``fb.checks.check_bc_policy``.
        reference: the library's answer, e.g. ``fb.BCPolicy``.
        name: what to call it in the line; by default the reference's ``__name__``.
    """
    label = name or getattr(reference, "__name__", repr(reference))
    if isinstance(yours, NotFound):
        print(f"Using the reference {label}: could not bring yours ({yours.reason}).")
        return reference
    result = check(yours)
    if result.status == "correct":
        print(f"Using your {label}: its check says correct.")
        return yours
    why = "it is not attempted yet" if result.status == "not_attempted" else "it is not correct yet"
    print(f"Using the reference {label}: yours is not used, {why} "
          "(see its check; run this cell again once it says correct).")
    return reference
