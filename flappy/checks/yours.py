"""The student's code drives the lesson: yours when its check says correct, the reference otherwise.

Introduced in notebook 02 and used in every notebook after an exercise. A
downstream cell never dies on an unfinished exercise, and never silently runs
the library's answer instead of the student's: one printed line says which ran.

    window_chunks = fb.checks.yours_or_reference(window_chunks, fb.checks.check_window_chunks, fb.window_chunks)
    BCPolicy = fb.checks.yours_or_reference(fb.checks.from_notebook(3, "BCPolicy"),
                                            fb.checks.check_bc_policy, fb.BCPolicy)

:func:`from_notebook` brings a class or function a student wrote in an earlier
notebook into a later one: it runs that notebook's cell which defines it, as
the notebook was last saved, next to the notebook that asks, together with what
that cell needs from its notebook: every import of the cells up to it, and the
functions, classes and constants of earlier cells it uses. When it cannot, the
banner says why. Under nbgrader (``NBGRADER_EXECUTION`` set) an assignment is
graded alone, with no earlier notebook beside it: the banner says that grading
uses the reference there, with no path.
"""

from __future__ import annotations

import ast
import builtins
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from flappy.checks.result import CheckResult
from flappy.grading import grading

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


_BROUGHT: dict[int, str] = {}  # id of an object from_notebook brought -> its notebook's file name


def _loads(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}


def _binds(node: ast.stmt) -> set[str]:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return {node.name}
    if isinstance(node, (ast.Assign, ast.AnnAssign)):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        return {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
    return set()


def _cheap(node: ast.stmt) -> bool:
    """A definition to bring: a def or class, or a constant computed without calling anything."""
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return True
    return isinstance(node, (ast.Assign, ast.AnnAssign)) and not any(isinstance(n, ast.Call) for n in ast.walk(node))


def _needs(sources: list[str], target: str) -> tuple[list[str], list[str]]:
    """What the cell ``target`` needs from the cells before it: their imports, and the definitions it uses.

    Returns the import statements (of every cell up to ``target``, in order) and the earlier definitions
    it uses, directly or through each other (in notebook order), as source texts.
    """
    imports: list[str] = []
    defined: dict[str, tuple[int, ast.stmt, str]] = {}  # name -> its last cheap definition before target
    order = 0
    for source in sources:
        tree = _parse(source)
        for node in tree.body if tree else []:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                imports.append(ast.get_source_segment(source, node) or ast.unparse(node))
            elif _cheap(node):
                for bound in _binds(node):
                    defined[bound] = (order, node, ast.get_source_segment(source, node) or ast.unparse(node))
            order += 1
    tree = _parse(target)
    wanted = _loads(tree) if tree else set()
    own = {bound for node in (tree.body if tree else []) for bound in _binds(node)}
    chosen: dict[int, str] = {}
    todo = sorted(wanted - own - set(dir(builtins)))
    while todo:
        name = todo.pop()
        if name not in defined or defined[name][0] in chosen:
            continue
        index, node, text = defined[name]
        chosen[index] = text
        todo += sorted(_loads(node) - _binds(node) - set(dir(builtins)))
    return imports, [chosen[k] for k in sorted(chosen)]


def _parse(source: str) -> ast.Module | None:
    try:
        return ast.parse(source)
    except SyntaxError:
        return None


def from_notebook(number: int, name: str, folder: Path | str = ".") -> object:
    """The object ``name`` as defined in notebook ``number`` next to this one, or a :class:`NotFound`.

    Looks for ``NN_*.ipynb`` in ``folder`` (a running notebook's own folder,
    where the lecture or the student copies live), takes the last code cell
    that defines ``name`` at its top level, and runs that cell in a fresh
    namespace holding the set-up imports (``np``, ``torch``, ``nn``, ``fb``), the
    imports of every cell up to it (``import torch.nn.functional as F``), and the
    functions, classes and call-free constants of earlier cells that it uses.

    Args:
        number: the notebook's number (4 for ``04_the_policy_network.ipynb``).
        name: the class or function to bring, e.g. ``"BCPolicy"``.
    """
    import nbformat

    # the notebook the series names before any duplicate Jupyter made of it ("04_x-Copy1.ipynb" sorts first)
    paths = sorted(Path(folder).glob(f"{int(number):02d}_*.ipynb"),
                   key=lambda p: (re.search(r"-Copy\d+$", p.stem) is not None, p.name))
    if not paths:
        return NotFound(name, f"no notebook {int(number):02d}_*.ipynb beside this one")
    try:
        cells = nbformat.read(paths[0], as_version=4).cells
    except Exception as error:  # an unreadable file is a reason to report, not to stop the lesson
        return NotFound(name, f"{paths[0].name} cannot be read ({type(error).__name__})")
    code = [c.source for c in cells if c.cell_type == "code"]
    defining = [k for k, source in enumerate(code) if _defines(source, name)]
    if not defining:
        return NotFound(name, f"{paths[0].name} has no cell that defines {name}")
    target = code[defining[-1]]
    imports, definitions = _needs(code[: defining[-1]] + [target], target)
    namespace: dict = {"__name__": f"notebook_{int(number):02d}"}
    exec(SETUP, namespace)  # noqa: S102
    failed = []
    for statement in imports + definitions:
        try:
            exec(compile(statement, f"<{paths[0].name}>", "exec"), namespace)  # noqa: S102
        except KeyboardInterrupt:
            raise
        except BaseException as error:  # noqa: BLE001  (the student's notebook: anything may happen in it)
            failed.append(f"`{statement.splitlines()[0]}` raised {type(error).__name__}")
    try:
        exec(compile(target, f"<{paths[0].name}: {name}>", "exec"), namespace)  # noqa: S102
    except BaseException as error:  # noqa: BLE001  (the student's cell: anything may happen in it)
        if isinstance(error, KeyboardInterrupt):
            raise
        why = f"its cell in {paths[0].name} raised {type(error).__name__}: {error}"
        if isinstance(error, NameError) and not failed:
            why += (" (it is defined in none of that notebook's imports and earlier definitions: define it "
                    "in the same cell, or in a cell before it that computes nothing)")
        return NotFound(name, why + (f"; bringing its needs, {'; '.join(failed)}" if failed else ""))
    found = namespace[name]
    _BROUGHT[id(found)] = paths[0].name
    return found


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
        if grading():
            print(f"Grading uses the reference {label} here: each assignment is graded on its own exercises, "
                  "so yours from the earlier notebook is not brought.")
        else:
            print(f"Using the reference {label}: could not bring yours ({yours.reason}).")
        return reference
    result = check(yours)
    if result.status == "correct":
        print(f"Using your {label}: its check says correct.")
        return yours
    brought = _BROUGHT.get(id(yours))
    if brought is not None and "NameError" in result.message:
        print(f"Using the reference {label}: yours, brought from {brought}, uses a name that neither its cell "
              f"nor that notebook's imports define here ({result.message.split('NameError: ')[-1].split('.')[0]}"
              "): import or define it in the cell of your answer, save the notebook and run this cell again.")
        return reference
    if brought is not None:
        why = "it is not attempted yet" if result.status == "not_attempted" else "it is not correct yet"
        print(f"Using the reference {label}: yours, as {brought} was last saved, is not used, {why} (its "
              f"check says: {result.message.split('. ')[0]}). Fix it there, save, and run this cell again.")
        return reference
    why = "it is not attempted yet" if result.status == "not_attempted" else "it is not correct yet"
    print(f"Using the reference {label}: yours is not used, {why} "
          "(see its check; run this cell again once it says correct).")
    return reference
