"""The decks without a browser: offline HTML, widgets as pictures, no nbval cells on slides, the deck's file manager."""

import asyncio
import re

import nbformat
import pytest

from flappy import live_deck, slides

NOTEBOOKS = slides.lectures()
REMOTE = re.compile(r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*[\"']?(?:https?:)?//", re.I)
LOCAL = re.compile(r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*[\"']([^\"'#?]+)", re.I)
TRUE_FALSE = re.compile(r"^\s*(True|False)\s*$")


def _shown_text_outputs(cell):
    for output in cell.get("outputs", []):
        if output.get("output_type") == "stream":
            yield output.get("text", "")
        elif "text/plain" in output.get("data", {}) and len(output["data"]) == 1:
            yield output["data"]["text/plain"]


@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    """One deck, from notebook 01's committed outputs (nothing executed), and the folder it lives in."""
    out = tmp_path_factory.mktemp("slides")
    (path,) = slides.build([NOTEBOOKS[0]], out)
    return path, path.read_text(encoding="utf-8")


def test_a_deck_loads_no_remote_script_or_stylesheet(deck):
    _, html = deck
    assert not REMOTE.findall(html), REMOTE.findall(html)[:3]
    assert "@import url(http" not in html


def test_every_local_file_a_deck_points_at_exists(deck):
    path, html = deck
    targets = set(LOCAL.findall(html))
    assert any("reveal.js" in t for t in targets) and any("MathJax.js" in t for t in targets), targets
    missing = [t for t in targets if not t.startswith("data:") and not (path.parent / t).exists()]
    assert not missing, missing


def test_widgets_become_their_saved_picture(deck):
    _, html = deck
    assert slides.WIDGET_VIEW not in html
    assert "unpkg.com" not in html and "@jupyter-widgets/html-manager" not in html
    assert "Live widget: drag it in JupyterLab (target (0 = top) 0.25" in html


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_slide_shows_an_output_of_only_true_false_lines(path):
    """Cells that exist for nbval (assertions printing True/False) are skipped on slides."""
    nb = nbformat.read(path, as_version=4)
    offenders = []
    for i, cell in enumerate(nb.cells):
        if cell.metadata.get("slideshow", {}).get("slide_type") in ("skip", "notes"):
            continue
        for text in _shown_text_outputs(cell):
            lines = [line for line in text.splitlines() if line.strip()]
            if lines and all(TRUE_FALSE.match(line) for line in lines):
                offenders.append(f"cell {i}: {cell.source.splitlines()[0] if cell.source else ''!r}")
    assert not offenders, f"{path.name}: True/False outputs on slides (give them slide_type 'skip'): {offenders}"


def test_the_deck_file_manager_hides_dash_and_writes_it_back(tmp_path):
    """The live deck hides slide_type '-' cells; the browser gets them without it, the file keeps it."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# t", metadata={"slideshow": {"slide_type": "slide"}}),
                nbformat.v4.new_code_cell("1", metadata={"slideshow": {"slide_type": "-"}})]
    nbformat.write(nb, tmp_path / "n.ipynb")
    manager = live_deck.DeckContentsManager(root_dir=str(tmp_path))

    model = asyncio.run(manager.get("n.ipynb"))
    kinds = [cell["metadata"]["slideshow"].get("slide_type") for cell in model["content"]["cells"]]
    assert kinds == ["slide", None]

    model["content"]["cells"].append({"cell_type": "markdown", "metadata": {}, "source": "new", "id": "abc"})
    asyncio.run(manager.save({"type": "notebook", "content": model["content"], "format": "json"}, "n.ipynb"))
    saved = nbformat.read(tmp_path / "n.ipynb", as_version=4)
    assert [cell.metadata.slideshow.slide_type for cell in saved.cells] == ["slide", "-", "-"]


def test_make_setup_turns_the_deck_file_manager_on():
    makefile = (slides.root() / "Makefile").read_text()
    assert '"contents_manager_class": "flappy.live_deck.DeckContentsManager"' in makefile


def test_make_slides_writes_one_deck_per_lecture():
    makefile = (slides.root() / "Makefile").read_text()
    assert "python -m flappy.slides slides" in makefile
    assert "/slides/" in (slides.root() / ".gitignore").read_text()
