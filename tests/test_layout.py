"""The package's layout: data flows one way, every module stays readable in one sitting."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "flappy"
BENCHMARKS = PACKAGE.parent / "benchmarks"
MAX_LINES = 320


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """The flappy modules ``path`` imports when it runs (imports under ``if TYPE_CHECKING:`` left out)."""
    tree = ast.parse(path.read_text())
    skipped = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.dump(node.test)
               for n in ast.walk(node)}
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("flappy"):
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names if (PACKAGE.parent / node.module.replace(
                ".", "/") / f"{a.name}.py").exists()}
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("flappy")}
    return found


GRAPH = {module_name(p): imports(p) for p in PACKAGE.rglob("*.py")}


def test_no_module_imports_itself_back_through_a_circle():
    state: dict[str, str] = {}

    def visit(name: str, path: list[str]) -> None:
        if state.get(name) == "done":
            return
        assert state.get(name) != "open", "import circle: " + " -> ".join([*path, name])
        state[name] = "open"
        for other in GRAPH.get(name, ()):
            if other != "flappy" and other in GRAPH:
                visit(other, [*path, name])
        state[name] = "done"

    for name in GRAPH:
        visit(name, [])


@pytest.mark.parametrize("module, forbidden", [
    ("flappy.chunking", set(GRAPH) - {"flappy.chunking"}),
    ("flappy.plots.screen", set(GRAPH) - {"flappy", "flappy.physics"}),
    ("flappy.env", set(GRAPH) - {"flappy", "flappy.arguments", "flappy.physics", "flappy.plots.screen",
                                 "flappy.world"}),
    ("flappy.policies", {"flappy.data", "flappy.flow", "flappy.train"}),
    ("flappy.flow", {"flappy.data", "flappy.train"}),
    ("flappy.losses", {"flappy.flow", "flappy.train"}),
    ("flappy.evaluate", {"flappy.flow", "flappy.train"}),
    ("flappy.train", {"flappy.evaluate", "flappy.flow"}),
    ("flappy.plots.losses", {"flappy.train"}),
    # a flight file is read by the env alone; pooling flights into demos and training on them is the classroom's
    ("flappy.flights", {m for m in GRAPH if m.startswith(("flappy.plots.", "flappy.widgets", "flappy.fly"))
                        and m != "flappy.plots.screen"} | {"flappy.train", "flappy.recipes", "flappy.classroom"}),
    ("flappy.classroom", {"flappy.widgets", "flappy.fly", "flappy.cli", "flappy.controls"}),
])
def test_lower_layers_know_nothing_of_the_ones_above(module, forbidden):
    assert not GRAPH[module] & forbidden


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_reads_in_one_sitting(path):
    assert len(path.read_text().splitlines()) <= MAX_LINES


def test_benchmarks_do_not_import_each_other():
    scripts = {p.stem for p in BENCHMARKS.glob("bench_*.py")}
    for path in BENCHMARKS.glob("*.py"):
        tree = ast.parse(path.read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert not names & scripts, f"{path.name} imports another benchmark script"


def test_no_module_imports_a_private_name_of_another():
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("flappy"):
                private = [a.name for a in node.names if a.name.startswith("_") and not a.name.endswith("__")]
                assert not private, f"{module_name(path)} imports {private} from {node.module}: give it a public home"


def test_a_name_is_shared_across_folders_only_by_a_module_and_its_picture_or_check():
    """``flappy.flow`` may have ``flappy.plots.flow`` (its picture) and ``flappy.checks.flow`` (its check)."""
    by_name: dict[str, list[str]] = {}
    for name in GRAPH:
        if name.count(".") and not name.endswith("__main__"):
            by_name.setdefault(name.rsplit(".", 1)[1], []).append(name)
    for short, names in by_name.items():
        if len(names) > 1:
            assert f"flappy.{short}" in names, f"{names}: modules named alike in different folders"
            others = set(names) - {f"flappy.{short}"}
            assert others <= {f"flappy.plots.{short}", f"flappy.checks.{short}"}, names


def _loaded_after(code: str) -> str:
    """Which of torch, gymnasium and matplotlib a fresh interpreter has loaded after running ``code``."""
    probe = f"import sys; {code}; print(sorted(m for m in ('torch', 'gymnasium', 'matplotlib') if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120,
                          cwd=PACKAGE.parent)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_tools_that_need_neither_torch_nor_gymnasium_load_neither():
    # one interpreter for all of them: if together they load none, none of them does
    assert _loaded_after("import flappy, flappy.exercises.__main__, flappy.slides, flappy.live_deck") == "[]"


def test_the_envs_draw_without_a_plotting_library():
    assert _loaded_after("import flappy.vector_env") == "['gymnasium']"


def test_every_name_of_the_package_is_found_in_its_home():
    import flappy

    for name, home in flappy._HOMES.items():
        module = __import__(f"flappy.{home}", fromlist=[name])
        assert getattr(flappy, name) is getattr(module, name), name
    assert callable(flappy.train) and callable(flappy.evaluate) and callable(flappy.dagger)
