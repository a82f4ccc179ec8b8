"""Complete answers left in a student copy or a course release, found by running them through their checkers.

A copy stubs every marked region, but a lecture may show an answer again
elsewhere, whole and reworded: the network with named layers, the function
written out once more. The line-by-line search of :mod:`flappy.exercises.leaks`
cannot see a rewrite; a checker can. The exercises come from the lecture
notebooks: a code cell with solution regions whose next code cell calls
``fb.checks.check_x(name)`` makes ``name`` an answer that ``check_x`` checks;
when that answer is a class deriving from ``nn.Module``, so is every such
class. Each top-level ``def`` or ``class`` of a copy so named (or so derived)
that is complete (it holds no ``NotImplementedError``) is run through its
checker, and one the checker calls correct is a leak.

The checkers run in a child Python (this tool never imports torch itself),
under a time limit, in an empty temporary folder, on the definitions alone
with the notebook's imports and literal constants: no other cell runs.
"""

from __future__ import annotations

import ast
import copy
import io
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

from nbformat import NotebookNode

from flappy.exercises.nbgrader_course import check_calls
from flappy.exercises.notebooks import read_notebook
from flappy.exercises.strip import has_markers

SECONDS_TO_START = 120  # a child that imports torch and flappy on a slow, busy machine
SECONDS_PER_DEFINITION = 60  # check_bc_policy takes about a second; a checker's own limit is far below this
_DEFINITIONS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)


@dataclass(frozen=True)
class Candidate:
    """One complete definition of a notebook, and the checker that could take it for an answer."""

    where: str  # "04_the_policy_network.ipynb: cell 24 (id acb149f4)"
    kind: str  # "class" or "function"
    name: str
    checker: str  # "check_bc_policy"
    answer: str  # the exercise's own name, "BCPolicy"
    setup: tuple[str, ...]  # the notebook's imports and literal constants, one statement each
    source: str


def _is_module(node: ast.AST) -> bool:
    return isinstance(node, ast.ClassDef) and any(ast.unparse(b).split(".")[-1] == "Module" for b in node.bases)


def _parse(source: str) -> ast.Module | None:
    try:
        return ast.parse(source)
    except SyntaxError:
        return None


def exercises_of(lectures: Iterable[NotebookNode]) -> dict[str, tuple[str, bool]]:
    """Every answer a checker reads: its name -> (the checker, whether the answer is an ``nn.Module`` class)."""
    found: dict[str, tuple[str, bool]] = {}
    for nb in lectures:
        code = [cell for cell in nb.cells if cell.cell_type == "code"]
        for cell, following in zip(code, code[1:]):
            tree = _parse(cell.source) if has_markers(cell) else None
            if tree is None:
                continue
            defined = {node.name: node for node in tree.body if isinstance(node, _DEFINITIONS)}
            try:
                calls = check_calls(following.source)
            except ValueError:
                continue
            for checker, call in calls:
                call_node = ast.parse(call, mode="eval").body
                args = call_node.args if isinstance(call_node, ast.Call) else []
                if args and isinstance(args[0], ast.Name) and args[0].id in defined:
                    found[args[0].id] = (checker, _is_module(defined[args[0].id]))
    return found


def _setup(nb: NotebookNode) -> tuple[str, ...]:
    """The notebook's top-level imports and ``NAME = <literal>`` lines: what a definition may need to be built."""
    kept = []
    for cell in nb.cells:
        tree = _parse(cell.source) if cell.cell_type == "code" else None
        for node in tree.body if tree else []:
            if isinstance(node, ast.Import | ast.ImportFrom):
                kept.append(ast.unparse(node))
            elif isinstance(node, ast.Assign) and all(isinstance(t, ast.Name) for t in node.targets):
                try:
                    ast.literal_eval(node.value)
                except ValueError:
                    continue
                kept.append(ast.unparse(node))
    return tuple(kept)


def candidates(nb: NotebookNode, name: str, exercises: dict[str, tuple[str, bool]]) -> list[Candidate]:
    """The complete definitions of ``nb`` that a checker of ``exercises`` could take for an answer."""
    modules = [(checker, answer) for answer, (checker, module) in exercises.items() if module]
    found: list[Candidate] = []
    setup = _setup(nb)
    for index, cell in enumerate(nb.cells):
        tree = _parse(cell.source) if cell.cell_type == "code" else None
        for node in tree.body if tree else []:
            if not isinstance(node, _DEFINITIONS) or "NotImplementedError" in ast.unparse(node):
                continue
            checks = [(exercises[node.name][0], node.name)] if node.name in exercises else []
            checks += [pair for pair in modules if _is_module(node) and pair not in checks]
            kind = "class" if isinstance(node, ast.ClassDef) else "function"
            where = f"{name}: cell {index} (id {cell.get('id', '?')})"
            found += [Candidate(where, kind, node.name, checker, answer, setup, ast.unparse(node))
                      for checker, answer in checks]
    return found


def released(nb: NotebookNode) -> NotebookNode:
    """A course source notebook as nbgrader releases it: each solution cell shows its ``metadata.flappy.stub``."""
    release = copy.deepcopy(nb)
    for cell in release.cells:
        stub = cell.get("metadata", {}).get("flappy", {}).get("stub")
        if stub is not None:
            cell.source = stub
    return release


def leaks(found: list[Candidate]) -> list[str]:
    """Run every candidate through its checker (in a child Python); one line per answer a checker accepts.

    A child that cannot start, fails or runs out of time is one problem line too: the check is then not done.
    """
    if not found:
        return []
    seconds = SECONDS_TO_START + SECONDS_PER_DEFINITION * len(found)
    names = ", ".join(sorted({c.name for c in found}))
    package_root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "MPLBACKEND": "Agg", "TQDM_DISABLE": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)}
    try:
        with tempfile.TemporaryDirectory(prefix="flappy-answers-") as folder:
            done = subprocess.run([sys.executable, "-m", "flappy.exercises.answers"], cwd=folder, env=env,
                                  input=json.dumps([asdict(c) for c in found]), capture_output=True, text=True,
                                  timeout=seconds)
        verdicts = json.loads(done.stdout) if done.returncode == 0 else None
        why = None if verdicts else f"it failed: {(done.stderr.strip().splitlines() or ['no output'])[-1]}"
    except subprocess.TimeoutExpired:
        verdicts, why = None, f"timed out after {seconds:.0f} s"
    except (OSError, ValueError) as err:
        verdicts, why = None, f"it could not start: {err}"
    if verdicts is None or len(verdicts) != len(found):
        return [f"could not run the checkers on the complete definitions {names} to see whether they give an "
                f"answer away ({why or 'it gave the wrong number of verdicts'}); the leak check is not done"]
    return [
        f"{c.where} defines {c.kind} {c.name}, a complete answer that fb.checks.{c.checker} accepts in place of "
        f"{c.answer}: it gives the exercise away; make it incomplete in the lecture notebook, or keep it out of the "
        "copy (tag its cell, and the cells that use it, 'lecturer')"
        for c, verdict in zip(found, verdicts) if verdict == "correct"
    ]


def copy_leaks(lectures: dict[str, NotebookNode], copies: dict[str, NotebookNode]) -> list[str]:
    """:func:`leaks` of the student copies (shown name -> notebook), the exercises read from ``lectures``."""
    exercises = exercises_of(lectures.values())
    return leaks([c for name, nb in copies.items() for c in candidates(nb, name, exercises)])


def course_leaks(lectures: Iterable[Path], sources: Iterable[Path]) -> list[str]:
    """:func:`leaks` of the releases of the course's ``sources``, the exercises read from ``lectures``."""
    exercises = exercises_of(read_notebook(p) for p in lectures)
    return leaks([c for p in sources for c in candidates(released(read_notebook(p)), p.as_posix(), exercises)])


def _judge(jobs: list[dict]) -> list[str]:
    """In the child: each definition built beside its notebook's imports, then the checker's status."""
    from flappy import checks

    verdicts = []
    for job in jobs:
        namespace: dict = {"__name__": "__answer__"}
        for statement in job["setup"]:
            try:
                exec(statement, namespace)  # noqa: S102 (the lecture's own imports and constants)
            except Exception:  # an import this machine lacks: the checker says what is missing
                pass
        try:
            exec(job["source"], namespace)  # noqa: S102 (a definition only: nothing of it runs yet)
            verdicts.append(getattr(checks, job["checker"])(namespace[job["name"]]).status)
        except Exception as err:  # a definition that cannot even be built is no answer
            verdicts.append(f"error: {type(err).__name__}")
    return verdicts


if __name__ == "__main__":
    _jobs, _out = json.load(sys.stdin), sys.stdout
    sys.stdout = io.StringIO()  # what a checker prints is not the verdicts
    _out.write(json.dumps(_judge(_jobs)))
