"""fb.widgets.fly in a real JupyterLab and in its live deck, flown by real pointer moves in headless Chromium.

A notebook makes ``fb.widgets.fly("hard", folder=...)``; the test clicks the canvas to
start, moves the pointer up and down over it (``page.mouse.move``) until the bird
crashes, and checks that the flight file saved at the crash replays
(``fb.flights.load``) to the step shown on screen. Then the same in the deck (Alt+R),
where the widget's keys (Space, Up/Down) must not also step the slides.

JupyterLab is tests/live_lab.py's; Chromium is the system's (``apt-get install
chromium``) driven by the ``playwright`` package, as in tests/test_slides_browser.py:
skipped without them on a laptop, failed in CI. Nothing is timed: every wait has a
timeout that names the step (the pace is benchmarks/bench_fly.py's).
"""

import re
from pathlib import Path

import pytest
from live_lab import APP_READY, KERNEL_IDLE, SHOWN, launched_chromium, running_lab, stop_kernels

import flappy as fb

pytestmark = [pytest.mark.browser, pytest.mark.slow]

WIDTH, HEIGHT = 1280, 720
CANVAS = ".flappy-fly-canvas"
STEP = f"Number(document.querySelector('{CANVAS}').dataset.step)"
DONE = f"document.querySelector('{CANVAS}').dataset.done === '1'"
STATUS = "document.querySelector('.flappy-fly-status').textContent"
STEP_MS = 60_000  # a step of the page (a click, a reply): milliseconds on a quiet machine, seconds on a busy one
FLIGHT_MS = 600_000  # a whole flight: about 300 steps, at 10-30 a second (a flight of 1000 steps is 35-100 s)


@pytest.fixture(scope="module")
def browser():
    with launched_chromium() as chromium:
        yield chromium


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab on a two-slide notebook (a title, then the widget), saving flights into ``flights``."""
    import nbformat

    root = tmp_path_factory.mktemp("lab")
    notebooks, flights = root / "notebooks", root / "flights"
    notebooks.mkdir()
    nb = nbformat.v4.new_notebook(metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                           "language": "python"}})
    nb.cells = [
        nbformat.v4.new_markdown_cell("# Fly it yourself", metadata={"slideshow": {"slide_type": "slide"}}),
        nbformat.v4.new_code_cell(f"import flappy as fb\nfb.widgets.fly('hard', seed=0, folder={str(flights)!r})",
                                  metadata={"slideshow": {"slide_type": "slide"}}),
    ]
    nbformat.write(nb, notebooks / "fly.ipynb")
    try:
        with running_lab(root, notebooks) as url:
            yield url, flights
    except RuntimeError as error:
        pytest.fail(str(error))


def _until(page, condition: str, failure: str, timeout_ms: int = STEP_MS) -> None:
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.wait_for_function(condition, timeout=timeout_ms)
    except PlaywrightTimeout:
        pytest.fail(f"{failure} (not within {timeout_ms / 1000:.0f} s)")


def _run_all(context, url):
    page = context.new_page()
    page.goto(f"{url}/lab/tree/fly.ipynb")
    _until(page, APP_READY, "JupyterLab did not show the notebook")
    _until(page, KERNEL_IDLE, "the notebook's kernel did not start")
    page.evaluate("jupyterapp.commands.execute('notebook:run-all-cells')")
    _until(page, f"document.querySelector('{CANVAS}')", "Run All did not show the game's canvas")
    _until(page, KERNEL_IDLE, "Run All did not finish")
    return page


def _fly(page, flights: Path) -> tuple[int, Path]:
    """Click the canvas, move the pointer up and down until the bird crashes; (step shown, file saved)."""
    canvas = page.locator(CANVAS)
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    x, middle = box["x"] + box["width"] * 0.4, box["y"] + box["height"] / 2
    start = page.evaluate(STEP) if not page.evaluate(DONE) else 0
    page.mouse.click(x, middle)
    _until(page, f"{STEP} > {start} && !({DONE})", "a click on the canvas did not start a flight")
    assert page.evaluate("document.activeElement.classList.contains('flappy-fly-canvas')"), \
        "the click did not give the canvas the keyboard"
    moves = 0
    deadline_ms = FLIGHT_MS
    while not page.evaluate(DONE):
        wave = 0.22 if moves % 160 < 80 else -0.22  # up and down, as a hand aims at the next gap
        y = middle + box["height"] * wave * ((moves % 80) / 80)
        page.mouse.move(x, y)
        target = page.evaluate(f"Number(document.querySelector('{CANVAS}').dataset.target)")
        assert abs(target - (y - box["y"]) / box["height"]) < 2e-3, "the pointer's height is not the target"
        page.wait_for_timeout(30)
        moves += 1
        deadline_ms -= 30
        if deadline_ms < 0:
            pytest.fail(f"the bird neither crashed nor reached 1000 steps in {FLIGHT_MS / 1000:.0f} s "
                        f"(step {page.evaluate(STEP)} on screen)")
    shown = page.evaluate(f"document.querySelector('{CANVAS}').getAttribute('aria-label')")
    step = int(re.search(r"(?:at step|reached) (\d+)", shown).group(1))
    assert step == page.evaluate(STEP)
    _until(page, f"{STATUS}.startsWith('saved to ')", f"the flight that crashed at step {step} was not saved")
    path = Path(page.evaluate(STATUS).removeprefix("saved to "))
    assert path.parent == flights and path.exists()
    return step, path


def test_fly_in_jupyterlab(browser, lab):
    url, flights = lab
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page = _run_all(context, url)
        label = page.evaluate(f"document.querySelector('{CANVAS}').getAttribute('aria-label')")
        assert label.startswith("step 0") and "click or press Space to fly" in label, label
        step, path = _fly(page, flights)
        flight = fb.flights.load(path)
        assert flight.episode.length == step, f"{path.name} replays to {flight.episode.length}, the screen said {step}"
        assert flight.seed == 0 and path.name == "pilot-hard-seed0-000.flight"
        # the keys move the target by a small step; after a crash Space starts the next seed
        before = page.evaluate(f"Number(document.querySelector('{CANVAS}').dataset.target)")
        page.keyboard.press("ArrowUp")
        page.keyboard.press("w")
        after = page.evaluate(f"Number(document.querySelector('{CANVAS}').dataset.target)")
        assert after == pytest.approx(max(0.0, before - 0.04), abs=1e-4), "Up and W move the target up"
        page.keyboard.press(" ")
        _until(page, f"{STEP} > 0 && !({DONE})", "Space on the finished picture did not start the next flight")
        assert "seed 1" in page.evaluate(f"document.querySelector('{CANVAS}').getAttribute('aria-label')")
    finally:
        context.close()
        stop_kernels(url)  # the deck's test starts on a fresh kernel


def test_fly_in_the_live_deck(browser, lab):
    url, flights = lab
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page = _run_all(context, url)
        page.evaluate("(() => { const nb = jupyterapp.shell.currentWidget.content; nb.activeCellIndex = 0;"
                      " nb.mode = 'command'; nb.node.focus(); })()")
        page.keyboard.press("Alt+r")  # "Toggle Deck"
        _until(page, "document.body.dataset.jpDeckMode === 'presenting'", "Alt+R did not start the deck")
        before = page.evaluate(SHOWN)
        page.keyboard.press("PageDown")
        _until(page, f"({SHOWN})() !== {before!r}", "PageDown did not step to the widget's slide")
        _until(page, f"!!document.querySelector('.jp-Deck .jp-deck-mod-visible {CANVAS}')",
               "the deck does not show the game")
        step, path = _fly(page, flights)
        assert fb.flights.load(path).episode.length == step
        slide = page.evaluate(SHOWN)
        for key in ["ArrowUp", "ArrowDown", "s", " "]:  # the canvas has the keyboard: the deck stays
            page.keyboard.press(key)
        _until(page, f"{STEP} > 0 && !({DONE})", "Space on the finished picture did not start the next flight")
        assert page.evaluate(SHOWN) == slide, "a key meant for the game also stepped the deck"
        assert page.evaluate("document.body.dataset.jpDeckMode") == "presenting"
    finally:
        context.close()
