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

import os
import shutil

import pytest

from flappy import slides

pytestmark = [pytest.mark.browser, pytest.mark.slow]  # about a minute: Chromium opens every deck

WIDTH, HEIGHT = slides.WIDTH, slides.HEIGHT
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]

# How many vertical slides each horizontal slide holds (1 when it has no sub-slides).
STACKS = "Reveal.getHorizontalSlides().map(s => Math.max(1, s.querySelectorAll(':scope > section').length))"
# Show slide (h, v), wait for MathJax to settle, then measure the slide and anything cut off inside it.
MEASURE = """async ([h, v]) => {
  Reveal.slide(h, v);
  if (window.MathJax && MathJax.Hub) { await new Promise(done => MathJax.Hub.Queue(done)); }
  const section = Reveal.getCurrentSlide();
  const heading = section.querySelector("h1, h2, h3, h4");
  let clipped = 0;
  for (const el of section.querySelectorAll("pre, table, .jp-OutputArea-output, .jp-RenderedHTMLCommon")) {
    clipped = Math.max(clipped, el.scrollWidth - el.clientWidth);
  }
  return {height: section.scrollHeight, width: Math.max(section.scrollWidth, section.offsetWidth + clipped),
          heading: heading ? heading.textContent.replace("¶", "").trim() : "(no heading)"};
}"""


def _chromium():
    for candidate in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and os.path.exists(candidate):
            return candidate
    return None


def _missing(reason):
    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser test, but {reason} (.ci/run installs chromium)")
    pytest.skip(f"{reason}: install chromium (apt-get install chromium) and `pip install playwright`")


# A deck opens and lays out in 1-2 s on a quiet 2-core machine and under 10 s on a busy one (a deck's whole
# test: 5-10 s); Playwright's own default for one step is 30 s.
PAGE_TIMEOUT_MS = 120_000


@pytest.fixture(scope="module")
def browser():
    executable = _chromium()
    if executable is None:
        _missing("no chromium executable was found")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("the playwright package is not installed")
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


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
        for h, count in enumerate(stacks):
            for v in range(count):
                m = page.evaluate(MEASURE, [h, v])
                over_h, over_w = m["height"] - HEIGHT, m["width"] - WIDTH
                if over_h > 0 or over_w > 0:
                    what = ", ".join(f"{over} px too {word}" for over, word in ((over_h, "tall"), (over_w, "wide"))
                                     if over > 0)
                    overflow.append(f"slide {h}.{v} {m['heading']!r}: {m['height']}x{m['width']} px, {what}")
        assert not refused, f"{name}: the deck asked the network for {refused}"
        assert stacks, f"{name}: reveal.js found no slides"
        assert not overflow, f"{name}: {len(overflow)} slide(s) overflow {WIDTH}x{HEIGHT}:\n  " + "\n  ".join(overflow)
    finally:
        context.close()
