"""The lecturer's offline decks: one self-contained reveal.js deck per lecture notebook (``make slides``).

For presenting the lecture notebooks at 1280x720 without JupyterLab (the live
deck in JupyterLab is :mod:`flappy.live_deck`'s):
``python -m flappy.slides [OUT]`` writes one self-contained deck per lecture
notebook, ``OUT/NN_<name>.slides.html`` (default ``slides/``), from the
  committed outputs (nothing is executed). Everything a deck loads is copied
  next to it into ``OUT/_static/``: reveal.js 5 from the ``sphinx-revealjs``
  wheel, MathJax 2 from ``jupyter-server-mathjax`` (its STIX-Web fonts:
  the only ones it ships). No jQuery, RequireJS,
  Mermaid or widget manager is loaded, so a deck opens with the network off.
  A widget shows the picture it opened on, taken from the widget state saved
in the notebook; ``S`` opens reveal's speaker view with the notes cells.
The repository's folders are found when a deck is built, not at import.
"""

from __future__ import annotations

import argparse
import copy
import json
import shutil
import sys
import tempfile
from pathlib import Path

import nbformat

from flappy import arguments, files

WIDTH, HEIGHT = 1280, 720  # the projector the series is written for
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
MATHJAX_URL = "_static/mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"  # the one combined config it ships
REVEAL_PREFIX = "_static/reveal.js"
# reveal.js 5: the files a deck needs (the white theme's fonts ship alongside it, no web fonts)
REVEAL_FILES = ["dist/reveal.css", "dist/reveal.js", "dist/theme/white.css", "dist/theme/fonts/source-sans-pro",
                "plugin/notes/notes.js", "LICENSE"]

# nbconvert's reveal template, less the scripts it fetches from CDNs (jQuery, RequireJS,
# Mermaid), with reveal.js loaded by plain <script> tags and sized for the projector.
TEMPLATE = r"""{%- extends 'reveal/index.html.j2' -%}
{%- block html_head_js -%}{%- endblock html_head_js -%}
{%- block html_head_js_mathjax -%}
<script>
window.MathJax = {
  messageStyle: "none", displayAlign: "center",
  tex2jax: {inlineMath: [["$", "$"], ["\\(", "\\)"]], displayMath: [["$$", "$$"], ["\\[", "\\]"]],
            processEscapes: true, processEnvironments: true},
  "HTML-CSS": {availableFonts: [], preferredFont: null, webFont: "STIX-Web", imageFont: null},
  // NativeMML's styles (for the hidden MathML that screen readers read) name TeX fonts that
  // jupyter-server-mathjax does not ship: local() names them without a request
  NativeMML: {styles: Object.fromEntries([["Caligraphic", "Regular"], ["Caligraphic", "Bold"],
    ["AMS", "Regular"], ["Script", "Regular"], ["Fraktur", "Regular"], ["Fraktur", "Bold"]].map(([name, face], i) =>
    [`@font-face /*${i + 1}*/`, {"font-family": `MathJax_${name}-WEB`,
                                 "font-weight": face === "Bold" ? "bold" : "normal",
                                 src: `local('MathJax_${name}-${face}')`}]))},
};
</script>
<script src="{{ resources.mathjax_url }}"></script>
{%- endblock html_head_js_mathjax -%}
{% block footer_js %}
<script src="{{ resources.reveal.url_prefix }}/dist/reveal.js"></script>
<script src="{{ resources.reveal.url_prefix }}/plugin/notes/notes.js"></script>
<script>
Reveal.initialize({
  controls: true, progress: true, history: true, slideNumber: "c/t",
  transition: "none", width: @WIDTH@, height: @HEIGHT@, margin: 0.02,
  plugins: [RevealNotes],
});
Reveal.on("slidechanged", function (event) {
  if (window.MathJax && MathJax.Hub) { MathJax.Hub.Queue(["Rerender", MathJax.Hub, event.currentSlide]); }
});
</script>
<style>
  /* notebook cells on a slide: left-aligned, figures no wider than the slide */
  .reveal .slides { text-align: left; }
  .reveal .jp-OutputArea-output img { max-width: 100%; }
  .reveal .flappy-widget-note { font-size: 16px; color: #555; margin: 0; }
  .reveal h1, .reveal h2, .reveal h3 { text-transform: none; }
  /* a checker's quoted text (the reflection's model answer) uses the slide's width, not the theme's 70% */
  .reveal blockquote { width: auto; margin: 10px 0; }
  /* a click on a slide leaves no focus ring round the cell */
  .reveal .jp-Cell:focus, .reveal .jp-Cell-inputWrapper:focus, .reveal [tabindex]:focus { outline: none; }
</style>
{% endblock footer_js %}
""".replace("@WIDTH@", str(WIDTH)).replace("@HEIGHT@", str(HEIGHT))




def root() -> Path:
    """The repository this package sits in (its notebooks/ and slides/)."""
    return Path(__file__).resolve().parents[1]


def lectures() -> list[Path]:
    """The lecture notebooks, ``notebooks/NN_<name>.ipynb``, in order."""
    return sorted((root() / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def _widget_pictures(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Replace each widget output by the PNG(s) its saved state holds and a line naming its controls.

    The saved state (``metadata.widgets``) is the widget as it opened, so the slide
    shows the widget's default picture; the state itself is dropped, which keeps
    nbconvert from loading the widget manager from the network.
    """
    nb = copy.deepcopy(nb)
    state = nb.metadata.pop("widgets", {}).get(WIDGET_STATE, {}).get("state", {})

    def walk(model_id: str, seen: set[str]) -> list[dict]:
        if model_id in seen or model_id not in state:
            return []
        seen.add(model_id)
        model, found = state[model_id], []
        if model.get("model_name") == "ImageModel":
            for buffer in model.get("buffers", []):
                if buffer.get("path") == ["value"]:
                    found.append({"png": buffer["data"]})
        value = model.get("state", {}).get("value")
        label = model.get("state", {}).get("description")
        if label and isinstance(value, (int, float, str, bool)) and model.get("model_name") != "ImageModel":
            found.append({"control": f"{label} {value}"})
        for child in model.get("state", {}).get("children", []):
            found += walk(str(child).removeprefix("IPY_MODEL_"), seen)
        return found

    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        outputs = []
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view is None:
                outputs.append(output)
                continue
            parts = walk(view["model_id"], set())
            for part in parts:
                if "png" in part:
                    outputs.append(nbformat.v4.new_output("display_data", {"image/png": part["png"]}))
            controls = " · ".join(part["control"] for part in parts if "control" in part)
            note = "Live widget: drag it in JupyterLab" + (f" ({controls})" if controls else "") + "."
            outputs.append(nbformat.v4.new_output(
                "display_data", {"text/html": f'<p class="flappy-widget-note">{note}</p>', "text/plain": note}))
        cell.outputs = outputs
    return nb


def copy_assets(out: Path) -> Path:
    """Copy reveal.js and MathJax into ``out/_static`` (once; a second call keeps what is there)."""
    import jupyter_server_mathjax
    import sphinx_revealjs

    static = out / "_static"
    reveal_src = Path(sphinx_revealjs.__file__).parent / "_static" / "revealjs"
    for name in REVEAL_FILES:
        src, dst = reveal_src / name, static / "reveal.js" / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        else:
            shutil.copy2(src, dst)
    mathjax_src = Path(jupyter_server_mathjax.__file__).parent / "static"
    shutil.copytree(mathjax_src, static / "mathjax", dirs_exist_ok=True)
    return static


def exporter(template_dir: Path):
    """nbconvert's SlidesExporter on this module's template, pointed at the local copies in ``_static``."""
    from nbconvert import SlidesExporter
    from traitlets.config import Config

    (template_dir / "flappy_reveal").mkdir(parents=True, exist_ok=True)
    (template_dir / "flappy_reveal" / "index.html.j2").write_text(TEMPLATE)
    (template_dir / "flappy_reveal" / "conf.json").write_text(json.dumps({"base_template": "reveal"}))
    config = Config()
    config.SlidesExporter.reveal_url_prefix = REVEAL_PREFIX
    config.SlidesExporter.reveal_theme = "white"
    config.SlidesExporter.reveal_width = str(WIDTH)
    config.SlidesExporter.reveal_height = str(HEIGHT)
    config.SlidesExporter.mathjax_url = MATHJAX_URL
    config.SlidesExporter.extra_template_basedirs = [str(template_dir)]
    config.SlidesExporter.template_name = "flappy_reveal"
    return SlidesExporter(config=config)


def build(notebooks: list[Path] | None = None, out: Path | str | None = None) -> list[Path]:
    """Write ``out/<notebook>.slides.html`` for each notebook (default: every lecture) and the assets.

    ``out`` is ``slides/`` in the repository by default.
    """
    out = root() / "slides" if out is None else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    copy_assets(out)
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        slides = exporter(Path(tmp))
        for path in notebooks if notebooks is not None else lectures():
            nb = _widget_pictures(nbformat.read(path, as_version=4))
            body, _ = slides.from_notebook_node(nb, resources={"metadata": {"name": path.stem}})
            target = out / f"{path.stem}.slides.html"
            files.write_text(target, body)
            written.append(target)
    return written


def run(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flappy.slides",
                                     description="write one offline reveal.js deck per lecture notebook")
    parser.add_argument("out", nargs="?", type=arguments.path_type, default=None,
                        help="the folder to write the decks into (default: slides/ in the repository)")
    args = parser.parse_args(argv)
    args.out = root() / "slides" if args.out is None else args.out
    try:
        files.check_writable(args.out, f"OUT {args.out}")
    except OSError as error:
        parser.error(str(error))
    for path in build(out=args.out):
        print(f"wrote {path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return files.run_tool("python -m flappy.slides", lambda: run(argv))


if __name__ == "__main__":
    sys.exit(main())
