"""Every slide of every lecture deck fits the 1280x720 projector, measured in headless Chromium.

The decks are ``make slides``'s, built here from the committed outputs (nothing
is executed) and opened from disk with every http(s) request refused, so this
also checks that they work offline. reveal.js is set to 1280x720 with no margin
and no scaling, then each slide and sub-slide is shown in turn and its
``section`` measured in reveal's own pixels.

Needs the ``playwright`` package and a system Chromium (``apt-get install chromium``;
Playwright's own browser download is not used). Without them the test is skipped
on a laptop, and fails in CI (``CI`` set), where ``.ci/run`` installs Chromium.
Run it alone with ``pytest tests/test_slides_browser.py`` or ``pytest -m browser``.
"""

import json

import pytest
from live_lab import APP_READY, KERNEL_IDLE, SHOWN, drag, launched_chromium, running_lab, stop_kernels

from flappy import slides

pytestmark = [pytest.mark.browser, pytest.mark.slow]  # about a minute: Chromium opens every deck

WIDTH, HEIGHT = slides.WIDTH, slides.HEIGHT
# How many vertical slides each horizontal slide holds (1 when it has no sub-slides).
STACKS = "Reveal.getHorizontalSlides().map(s => Math.max(1, s.querySelectorAll(':scope > section').length))"
# Show every slide (h, v) in turn, wait for MathJax to settle on it, then measure it and anything cut off
# inside it: one call for the whole deck (a call a slide spent more on the round trips than on the slides).
MEASURE_ALL = """async (stacks) => {
  const found = [];
  for (let h = 0; h < stacks.length; h++) {
    for (let v = 0; v < stacks[h]; v++) {
      Reveal.slide(h, v);
      if (window.MathJax && MathJax.Hub) { await new Promise(done => MathJax.Hub.Queue(done)); }
      const section = Reveal.getCurrentSlide();
      const heading = section.querySelector("h1, h2, h3, h4");
      let clipped = 0;
      for (const el of section.querySelectorAll("pre, table, .jp-OutputArea-output, .jp-RenderedHTMLCommon")) {
        clipped = Math.max(clipped, el.scrollWidth - el.clientWidth);
      }
      found.push({h, v, height: section.scrollHeight,
                  width: Math.max(section.scrollWidth, section.offsetWidth + clipped),
                  heading: heading ? heading.textContent.replace("\u00b6", "").trim() : "(no heading)"});
    }
  }
  return found;
}"""


# A deck opens and lays out in 1-2 s on a quiet 2-core machine and under 10 s on a busy one (a deck's whole
# test: 5-10 s); Playwright's own default for one step is 30 s.
PAGE_TIMEOUT_MS = 120_000


@pytest.fixture(scope="module")
def browser():
    with launched_chromium() as chromium:
        yield chromium


@pytest.fixture(scope="module")
def decks(tmp_path_factory):
    out = tmp_path_factory.mktemp("slides")
    return {path.name.removesuffix(".slides.html"): path for path in slides.build(out=out)}


def _offline_page(browser, url):
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    refused = []

    def route(r):
        if r.request.url.startswith(("http://", "https://")):
            refused.append(r.request.url)
            r.abort()
        else:
            r.continue_()

    context.route("**/*", route)
    page = context.new_page()
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    # a file the deck asks for and does not have (a font, a script): file:// fails the request
    page.on("requestfailed", lambda r: None if r.url.startswith(("about:", "data:")) else refused.append(r.url))
    page.goto(url)
    page.wait_for_function("window.Reveal && Reveal.isReady()")
    page.evaluate(f"Reveal.configure({{width: {WIDTH}, height: {HEIGHT}, margin: 0, minScale: 1, maxScale: 1,"
                  " transition: 'none', center: false}); Reveal.layout()")
    return context, page, refused


@pytest.mark.parametrize("name", [path.stem for path in slides.lectures()])
def test_every_slide_fits_1280x720(browser, decks, name):
    context, page, refused = _offline_page(browser, decks[name].as_uri())
    try:
        stacks = page.evaluate(STACKS)
        overflow = []
        for m in page.evaluate(MEASURE_ALL, stacks):
            over_h, over_w = m["height"] - HEIGHT, m["width"] - WIDTH
            if over_h > 0 or over_w > 0:
                what = ", ".join(f"{over} px too {word}" for over, word in ((over_h, "tall"), (over_w, "wide"))
                                 if over > 0)
                overflow.append(f"slide {m['h']}.{m['v']} {m['heading']!r}: {m['height']}x{m['width']} px, {what}")
        page.wait_for_timeout(300)  # the last slide's fonts
        assert not refused, f"{name}: the deck asked the network, or its folder, for what is not there: {refused}"
        assert stacks, f"{name}: reveal.js found no slides"
        assert not overflow, f"{name}: {len(overflow)} slide(s) overflow {WIDTH}x{HEIGHT}:\n  " + "\n  ".join(overflow)
    finally:
        context.close()


# --------------------------------------------------------------------------- the live deck in JupyterLab

# A lecture's widgets on slides, as the lecture notebooks hold them (a title, "-" cells, a notes
# cell); a stand-in policy keeps the chunking widget from training one.
DEMO_CELLS = [
    ("markdown", "slide", "# Widgets in the deck\n\nA title slide."),
    ("code", "skip", "import numpy as np\nimport flappy as fb\nfrom flappy import widgets"),
    ("markdown", "slide", "## The PD controller"),
    ("code", "-", "widgets.pd_controller_widget()"),
    ("markdown", "notes", "Drag the target."),
    ("markdown", "slide", "## Two modes"),
    ("code", "-", "widgets.bimodal_mse_widget()"),
    ("markdown", "slide", "## Chunking"),
    ("code", "-", "half = lambda s: np.full((len(s), fb.ACTION_CHUNK), 0.5, dtype=np.float32)\n"
                  "widgets.chunking_widget(half, steps=200)"),
    ("markdown", "slide", "## The player"),
    ("code", "-", "flight = fb.evaluate_expert(fb.Expert('hard'), episodes=1, record=True).episodes[0]\n"
                  "widgets.episode_player(flight)"),
    ("markdown", "slide", "## The end"),
]
READOUTS = ("() => [...document.querySelectorAll('.jp-Deck .jp-deck-mod-visible .widget-readout')]"
            ".map(r => r.textContent)")
PICTURE = "() => document.querySelector('.jp-Deck .jp-deck-mod-visible .widget-image').src"


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab with the series' deck (tests/live_lab.py) on DEMO_CELLS, in a temporary folder."""
    import nbformat

    root = tmp_path_factory.mktemp("lab")
    notebooks = root / "notebooks"
    notebooks.mkdir()
    nb = nbformat.v4.new_notebook(metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                           "language": "python"}})
    make = {"markdown": nbformat.v4.new_markdown_cell, "code": nbformat.v4.new_code_cell}
    nb.cells = [make[kind](source, metadata={"slideshow": {"slide_type": slide}}) for kind, slide, source in DEMO_CELLS]
    nbformat.write(nb, notebooks / "deck.ipynb")
    try:
        with running_lab(root, notebooks) as url:
            yield url, notebooks / "deck.ipynb"
    except RuntimeError as error:
        pytest.fail(str(error))


def _open(context, url):
    page = context.new_page()
    page.goto(f"{url}/lab/tree/deck.ipynb")
    page.wait_for_function(APP_READY, timeout=60_000)
    page.wait_for_function(KERNEL_IDLE, timeout=60_000)
    return page


# How long a step of the deck is waited for before the test fails: in the browser a key press takes effect
# in milliseconds and a slider's picture in 0.03-0.4 s on a quiet machine (benchmarks/bench_live_deck.py);
# CI's busy workers have shown 2 s. Time is never what is tested here: the benchmarks measure it.
STEP_MS = 30_000
# Pictures after letting go of a slider, at most: the draw in flight when the last value arrived, one already
# sent but not yet shown on a loaded machine, and the latest. A widget that queued every value of the drag
# would show one per value, and every drag here goes through more values than this (checked).
AFTER_MAX = 3


def _until(page, condition: str, failure: str, timeout_ms: int = STEP_MS) -> None:
    """Wait until the JavaScript ``condition`` holds; fail with ``failure`` if it does not within the timeout."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.wait_for_function(condition, timeout=timeout_ms)
    except PlaywrightTimeout:
        pytest.fail(f"{failure} (not within {timeout_ms / 1000:.0f} s)")


def test_the_live_deck_with_a_clicker(browser, lab):
    """Run All, then present as a lecturer does: a remote's keys, Play, every slider; nothing saved changes.

    Then the notebook reopened on a fresh kernel shows its widgets' pictures (not their text) with the
    deck off, and a second window (the notes) shows the live widgets and follows the projector.
    """

    url, path = lab
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page = _open(context, url)
        page.evaluate("jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function("document.querySelectorAll('.jp-Notebook .widget-image').length === 4", timeout=120_000)
        page.wait_for_function(KERNEL_IDLE, timeout=120_000)
        page.click(".jp-Notebook .jp-Cell >> nth=0")
        page.keyboard.press("Escape")
        page.keyboard.press("Alt+r")  # "Toggle Deck", which saves the notebook with Run All's outputs
        page.wait_for_function("document.body.dataset.jpDeckMode === 'presenting'")
        page.wait_for_function("!jupyterapp.shell.currentWidget.context.model.dirty", timeout=20_000)
        saved = path.read_text()

        notes = _open(context, url)  # the second window: the notebook, outside the deck
        # the deck, saved as on, opens there too and is switched off as the window starts
        notes.wait_for_function("document.body.dataset.jpDeckMode !== 'presenting'", timeout=15_000)
        page.bring_to_front()

        slides, blank = [], "document.getElementById('flappy-deck-blank').classList.contains('flappy-deck-mod-shown')"
        for key in ["PageDown", "ArrowRight", "PageDown", "PageDown", "PageUp", "PageDown"]:
            before = page.evaluate(SHOWN)
            page.keyboard.press(key)
            _until(page, f"({SHOWN})() !== {before!r}", f"{key} changed nothing on screen: {slides} then {before}")
            slides.append(page.evaluate(SHOWN))
        page.keyboard.press("b")
        assert page.evaluate(blank), "B (a remote's blank-screen key) blacks the screen out"
        page.keyboard.press("b")
        assert not page.evaluate(blank) and page.evaluate("jupyterapp.shell.currentWidget.content.widgets.length") == \
            len(DEMO_CELLS), "B inserted a cell"
        for key in ["a", "x", "d", "d", "m", "Enter", "z"]:  # stray keys: nothing edits the slide
            page.keyboard.press(key)
        assert page.evaluate("jupyterapp.shell.currentWidget.content.widgets.length") == len(DEMO_CELLS)
        assert page.evaluate("document.body.dataset.jpDeckMode") == "presenting"

        # the player: a real click on Play plays, and the output stays whole
        readout = "() => document.querySelector('.jp-Deck .jp-deck-mod-visible .widget-play')" \
                  ".parentElement.querySelector('.widget-readout').textContent"
        step = int(page.evaluate(readout))
        page.locator(".jp-Deck .jp-deck-mod-visible .widget-play button").first.click()
        _until(page, f"Number(({readout})()) > {step}", f"Play did not play: the frame stayed at {step}")
        assert page.evaluate("document.querySelectorAll('.jp-mod-outputsScrolled').length") == 0

        # back through every widget slide, dragging each slider
        finals = {}
        for _ in range(3):
            before = page.evaluate(SHOWN)
            page.keyboard.press("PageUp")
            _until(page, f"({SHOWN})() !== {before!r}", f"PageUp changed nothing on screen ({before})")
        current = page.evaluate("jupyterapp.shell.currentWidget.content.activeCellIndex")
        notes.wait_for_function(f"jupyterapp.shell.currentWidget.content.activeCellIndex === {current}",
                                timeout=15_000)  # the notes window follows the projector's (a timeout fails)
        for _ in range(3):
            handles = page.locator(".jp-Deck .jp-deck-mod-visible .widget-slider .noUi-handle")
            for i in range(handles.count()):
                finals[f"{page.evaluate(SHOWN)}/{i}"] = drag(page, handles.nth(i), 60, PICTURE, watch_s=1.0,
                                                             values=READOUTS)
            if handles.count():  # arrows move the slider just dragged, not the slide
                where, values = page.evaluate(SHOWN), page.evaluate(READOUTS)
                page.keyboard.press("ArrowLeft")
                as_js = json.dumps(values, separators=(",", ":"), ensure_ascii=False)  # as JSON.stringify writes it
                _until(page, f"JSON.stringify(({READOUTS})()) !== {json.dumps(as_js)}",
                       f"ArrowLeft after a drag did not move the slider (readouts {values})")
                assert page.evaluate(SHOWN) == where, "ArrowLeft after a drag changed the slide"
            before = page.evaluate(SHOWN)
            page.keyboard.press("PageDown")
            _until(page, f"({SHOWN})() !== {before!r}", f"PageDown changed nothing on screen ({before})")
        assert len(finals) == 7, finals
        assert all(d.redrew for d in finals.values()), f"a drag left the picture as it was: {finals}"
        assert all(d.values > AFTER_MAX for d in finals.values()), f"a drag too short to tell a queue: {finals}"
        assert all(d.after <= AFTER_MAX for d in finals.values()), f"a drag queued its values: {finals}"
        errors = notes.evaluate("[...document.querySelectorAll('.jp-OutputArea-output')]"
                                ".filter(o => o.textContent.includes('model not found')).length")
        assert errors == 0, "the notes window shows the widgets"

        page.reload()
        page.wait_for_function(APP_READY, timeout=60_000)
        page.wait_for_timeout(1000)
        assert path.read_text() == saved, "presenting changed the saved notebook"
        assert '"scrolled"' not in saved

        # a fresh kernel (the next lecture, before Run All): the deck is off, every widget shows its picture
        stop_kernels(url)
        notes.close()
        page.reload()
        page.wait_for_function(APP_READY, timeout=60_000)
        page.wait_for_function("document.querySelectorAll('.flappy-deck-picture').length === 4", timeout=30_000)
        assert page.evaluate("document.body.dataset.jpDeckMode") != "presenting", "the deck reopened by itself"
    finally:
        context.close()
