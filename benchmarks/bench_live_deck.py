"""Present every lecture in the live deck as a lecturer with a clicker does, and time the widgets.

    python benchmarks/bench_live_deck.py                 # all seven lectures (4.5 minutes, quiet 2-core machine)
    python benchmarks/bench_live_deck.py 03 05           # some of them
    python benchmarks/bench_live_deck.py --notes 01      # with the speaker's notes window open too

Each lecture notebook is copied to a temporary folder (the repository's file is
never opened by JupyterLab) and served with the series' deck (tests/live_lab.py)
to Debian's Chromium at 1280x720. Then, as in class: Run All; Alt+R starts the
deck; PageDown steps through every slide and fragment to the end; on each slide,
every Play button is clicked (it must advance the frame) and every slider is
dragged 60 px by the mouse, timing from letting go to the last new picture
(wall time, kernel and browser together) and counting the pictures that arrive
after letting go (a widget that queued every value of a drag would show dozens);
``b`` twice (a remote's blank-screen key) and stray keys must not add a cell;
finally the page reloads and the saved notebook must be byte for byte what the
deck saved when it started, with no ``"scrolled"`` anywhere. With ``--notes`` a
second window on the same notebook (README, "Speaker notes, live") is open
through the walk, as a lecturer's laptop screen: it must follow the projector
and show the live widgets, and every picture is then drawn in both windows.

Prints one row per lecture and exits 1 when anything of the above fails. The
kernel's own CPU per redraw is benchmarks/bench_widgets.py's.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from live_lab import APP_READY, CHROMIUM_ARGS, KERNEL_IDLE, REPO, SHOWN, drag, running_lab, stop_kernels  # noqa: E402

WIDTH, HEIGHT = 1280, 720  # the projector (flappy.slides.WIDTH, HEIGHT)
ON_SCREEN = ".jp-Deck .jp-deck-mod-visible.jp-deck-mod-onscreen"
PICTURES = f"() => [...document.querySelectorAll('{ON_SCREEN} .widget-image')].map(i => i.src).join('|')"
# Run All has finished: every code cell has run (an execution count) and the kernel is idle again.
ALL_RAN = ("(() => { const nb = jupyterapp.shell.currentWidget.content;"
           " return nb.widgets.filter(c => c.model.type === 'code').every(c => c.model.executionCount !== null); })()")
CELLS = "jupyterapp.shell.currentWidget.content.widgets.length"
WIDGET = "application/vnd.jupyter.widget-view+json"
# a live widget's picture: an ipywidgets Image (the demos), or the game's canvas (fb.widgets.fly)
LIVE = ".widget-image, .flappy-fly-canvas"
WIDGET_CELLS = (f"() => [...document.querySelectorAll('.jp-Deck .jp-Cell')].flatMap((c, i) =>"
                f" c.matches('{ON_SCREEN}') && c.querySelector('{LIVE}') ? [i] : [])")


def present(browser, url: str, path: Path, notes: bool = False) -> dict:
    """One lecture, as the module docstring says; returns its row (``problems`` lists what failed)."""
    problems: list[str] = []
    shown = [cell for cell in json.loads(path.read_text())["cells"]  # the deck leaves skip and notes cells out
             if cell.get("metadata", {}).get("slideshow", {}).get("slide_type") not in ("skip", "notes")]
    widget_cells = sum(any(WIDGET in output.get("data", {}) for output in cell.get("outputs", [])) for cell in shown)
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page = context.new_page()
        page.set_default_timeout(120_000)
        # a workspace of its own: the default one would reopen the previous lecture beside this one
        page.goto(f"{url}/lab/workspaces/{path.stem}/tree/{path.name}?reset")
        page.wait_for_function(APP_READY, timeout=120_000)
        page.wait_for_function(KERNEL_IDLE, timeout=120_000)
        # the committed outputs' execution counts would make Run All look finished before it starts
        page.evaluate("jupyterapp.commands.execute('notebook:clear-all-cell-outputs')")
        page.wait_for_function(f"!{ALL_RAN}")
        started = time.monotonic()
        page.evaluate("jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function(f"{ALL_RAN} && {KERNEL_IDLE}", timeout=900_000, polling=500)
        run_all = time.monotonic() - started
        cells = page.evaluate(CELLS)
        # the first cell active, in command mode, the notebook focused: where a lecturer starts the deck
        # (after Run All the first cell is scrolled out of the page, so it is not clicked)
        page.evaluate("(() => { const nb = jupyterapp.shell.currentWidget.content; nb.activeCellIndex = 0;"
                      " nb.mode = 'command'; nb.node.focus(); })()")
        page.keyboard.press("Alt+r")  # starts the deck and saves the notebook with Run All's outputs
        page.wait_for_function("document.body.dataset.jpDeckMode === 'presenting'")
        page.wait_for_function("!jupyterapp.shell.currentWidget.context.model.dirty", timeout=30_000)
        saved = path.read_bytes()
        if notes:  # the laptop's window: the same notebook, out of the deck, following the projector
            second = context.new_page()
            second.goto(f"{url}/lab/workspaces/{path.stem}-notes/tree/{path.name}?reset")
            second.wait_for_function(APP_READY, timeout=120_000)
            second.wait_for_function("document.body.dataset.jpDeckMode !== 'presenting'", timeout=30_000)
            page.bring_to_front()

        seen, dragged, played, settles, afters, unchanged = set(), set(), 0, [], [], 0
        pictured: set[int] = set()  # cells whose live widget picture was on screen
        while unchanged < 2:
            shown = page.evaluate(SHOWN)
            seen.add(shown)
            pictured.update(page.evaluate(WIDGET_CELLS))
            for i in range(page.locator(f"{ON_SCREEN} .widget-play").count()):
                key = ("play", shown.split(",")[-1], i)
                if key in dragged:
                    continue
                dragged.add(key)
                player = page.locator(f"{ON_SCREEN} .widget-play").nth(i)
                readout = player.locator("xpath=..").locator(".widget-readout").first
                before = int(readout.text_content())
                player.locator("button").first.click()  # Play
                page.wait_for_timeout(800)
                if int(readout.text_content()) <= before:
                    problems.append(f"Play did not play (cells {shown})")
                player.locator("button").nth(1).click()  # Pause
                played += 1
            handles = page.locator(f"{ON_SCREEN} .widget-slider .noUi-handle")
            for i in range(handles.count()):
                key = ("slider", shown.split(",")[-1], i)
                if key in dragged or not handles.nth(i).is_visible():
                    continue
                dragged.add(key)
                dragged_by = drag(page, handles.nth(i), 60, PICTURES, watch_s=1.5, redraw_s=10)  # past 0.3 s
                settles.append(dragged_by.settle_s)
                afters.append(dragged_by.after)
                if not dragged_by.redrew:
                    problems.append(f"dragging slider {i} left the picture as it was (cells {shown})")
            page.keyboard.press("PageDown")
            page.wait_for_timeout(300)
            unchanged = unchanged + 1 if page.evaluate(SHOWN) == shown else 0
        if notes:
            where = page.evaluate("jupyterapp.shell.currentWidget.content.activeCellIndex")
            try:
                second.wait_for_function(f"jupyterapp.shell.currentWidget.content.activeCellIndex === {where}",
                                         timeout=15_000)
            except Exception:  # playwright's TimeoutError
                problems.append("the notes window did not follow the projector")
            missing = second.evaluate("[...document.querySelectorAll('.jp-OutputArea-output')]"
                                      ".filter(o => o.textContent.includes('model not found')).length")
            if missing:
                problems.append(f"the notes window shows {missing} widget(s) as 'model not found'")
        if len(pictured) < widget_cells:
            problems.append(f"{widget_cells} cells hold a widget, {len(pictured)} showed one live")
        if page.locator(".jp-mod-outputsScrolled").count():
            problems.append("an output collapsed into a scroll box")
        for key in ["b", "b", "a", "x", "d", "d", "m", "Enter", "z"]:
            page.keyboard.press(key)
        if page.evaluate(CELLS) != cells:
            problems.append(f"keys changed the notebook's cells: {cells} -> {page.evaluate(CELLS)}")
        page.reload()
        page.wait_for_function(APP_READY, timeout=120_000)
        page.wait_for_timeout(1000)
        if path.read_bytes() != saved:
            problems.append("presenting changed the saved notebook")
        if b'"scrolled"' in saved:
            problems.append('the saved notebook holds "scrolled"')
        if any(after > 2 for after in afters):
            problems.append(f"a drag queued its values: {afters} pictures after letting go")
    finally:
        context.close()
        stop_kernels(url)  # this lecture's kernel
    return {"lecture": path.stem, "run_all_s": run_all, "views": len(seen), "players": played,
            "sliders": len(settles), "settle_median_s": statistics.median(settles) if settles else 0.0,
            "settle_max_s": max(settles, default=0.0), "pictures_after_max": max(afters, default=0),
            "problems": problems}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("lectures", nargs="*", help="two-digit numbers, such as 03 05 (default: all)")
    parser.add_argument("--notes", action="store_true",
                        help="open the speaker's notes window (a second window on the notebook) too")
    parser.add_argument("--chromium", default="/usr/bin/chromium", help="the browser (default: %(default)s)")
    args = parser.parse_args(argv)
    lectures = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    known = {p.name[:2] for p in lectures}
    unknown = [n for n in args.lectures if n not in known]
    if unknown:
        parser.error(f"no lecture {', '.join(unknown)}: choose from {' '.join(sorted(known))}")
    if not Path(args.chromium).exists():
        parser.error(f"no browser at {args.chromium}: apt-get install chromium, or pass --chromium PATH")
    chosen = [p for p in lectures if not args.lectures or p.name[:2] in args.lectures]
    from playwright.sync_api import sync_playwright

    root = Path(tempfile.mkdtemp(prefix="flappy-live-deck-"))
    rows = []
    try:
        notebooks = root / "notebooks"
        notebooks.mkdir()
        for lecture in chosen:
            shutil.copy2(lecture, notebooks / lecture.name)
        with running_lab(root, notebooks) as url, sync_playwright() as p:
            browser = p.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
            print(f"{'lecture':30} {'Run All':>8} {'views':>5} {'Play':>4} {'sliders':>7} "
                  f"{'settle median / max':>20} {'after':>5}  problems")
            for lecture in chosen:
                row = present(browser, url, notebooks / lecture.name, notes=args.notes)
                rows.append(row)
                print(f"{row['lecture']:30} {row['run_all_s']:7.0f}s {row['views']:5d} {row['players']:4d} "
                      f"{row['sliders']:7d} {row['settle_median_s']:9.2f} s / {row['settle_max_s']:4.2f} s "
                      f"{row['pictures_after_max']:5d}  {'; '.join(row['problems']) or 'none'}", flush=True)
            browser.close()
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return 1 if any(row["problems"] for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
