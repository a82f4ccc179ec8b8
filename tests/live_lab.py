"""JupyterLab serving a folder with the series' live deck, for tests/test_slides_browser.py and
benchmarks/bench_live_deck.py.

The deck is jupyterlab-slideshow with this checkout's ``flappy/labextension``
(linked into a private ``JUPYTER_PATH``) and the deck's file manager, which
``make setup`` configures for the environment. Settings and workspaces are the
caller's own folders, so nothing of the user's JupyterLab is read or written.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

REPO = Path(__file__).resolve().parents[1]
LABEXTENSION = REPO / "flappy" / "labextension"
# Debian's Chromium on this closed network: without the background-networking flags it keeps dialling out.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
# The indices of the deck's cells on screen now, as "3,4": what a key press changed, or did not.
SHOWN = ("() => [...document.querySelectorAll('.jp-Deck .jp-Cell')].flatMap((c, i) =>"
         " c.classList.contains('jp-deck-mod-visible') && c.classList.contains('jp-deck-mod-onscreen') ? [i] : [])"
         ".join(',')")
# The page's JupyterLab (expose_app_in_browser), its notebook shown, and that notebook's kernel idle.
APP_READY = "window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell')"
KERNEL_IDLE = ("(() => { const w = jupyterapp.shell.currentWidget; const k = w && w.sessionContext"
               " && w.sessionContext.session && w.sessionContext.session.kernel;"
               " return !!k && k.status === 'idle'; })()")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def running_lab(root: Path, notebooks: Path, startup_s: float = 60.0) -> Iterator[str]:
    """Start JupyterLab on ``notebooks`` with its private folders under ``root``; yield its URL; stop it
    and the kernels it started. Raises RuntimeError with the server's log when it does not start."""
    extensions = root / "share" / "jupyter" / "labextensions"
    extensions.mkdir(parents=True, exist_ok=True)
    link = extensions / "flappy-deck"
    if not link.exists():
        link.symlink_to(LABEXTENSION, target_is_directory=True)
    env = {**os.environ, "JUPYTER_PATH": str(root / "share" / "jupyter"), "TQDM_DISABLE": "1",
           "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    port, log = _free_port(), root / "server.log"
    server = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", f"--port={port}",
         "--IdentityProvider.token=", "--ServerApp.password=", "--ServerApp.disable_check_xsrf=True",
         f"--ServerApp.root_dir={notebooks}", f"--LabApp.user_settings_dir={root / 'settings'}",
         f"--LabApp.workspaces_dir={root / 'workspaces'}", "--LabApp.expose_app_in_browser=True"],
        env=env, stdout=subprocess.DEVNULL, stderr=log.open("w"), start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + startup_s
        while True:
            try:
                urllib.request.urlopen(f"{url}/api/status", timeout=1)
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError("JupyterLab did not start:\n" + log.read_text()[-3000:]) from None
                time.sleep(0.5)
        yield url
    finally:
        # a throwaway server: its kernels first (each exits when told, or when its parent is gone), then itself
        try:
            stop_kernels(url)
        except OSError:
            pass
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=3)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait(timeout=10)


def stop_kernels(url: str) -> None:
    """Stop every kernel of the server at ``url``, and the sessions that tie them to notebooks (so a notebook
    opened next starts on a fresh kernel)."""
    for kind in ("sessions", "kernels"):
        with urllib.request.urlopen(f"{url}/api/{kind}", timeout=5) as answer:
            for item in json.load(answer):
                urllib.request.urlopen(urllib.request.Request(f"{url}/api/{kind}/{item['id']}", method="DELETE"),
                                       timeout=30)


class Drag(NamedTuple):
    """What a drag of a slider showed: seconds from letting go to the last new picture, how many new pictures
    came after letting go, whether the picture at the end differs from the one before the drag, and how many
    values the hand went through (distinct ``values`` seen during the moves; 0 when not asked)."""

    settle_s: float
    after: int
    redrew: bool
    values: int


def drag(page, handle, dx: float, pictures: str, watch_s: float, moves: int = 30,
         quiet_s: float = 0.5, redraw_s: float = 60.0, values: str | None = None) -> Drag:
    """Drag a slider's ``handle`` by ``dx`` px as a hand does (``moves`` mouse moves 25 ms apart), then watch
    the JavaScript ``pictures`` (a function returning what is drawn) for at least ``watch_s``, until nothing
    new came for ``quiet_s`` and the picture differs from the one before the drag (at most ``watch_s +
    redraw_s`` s, so a slow machine is waited for, not failed). A widget that queued every value of the drag
    would show about one picture per value after letting go; ``values`` (JavaScript returning the slider's
    readouts) counts those values. The seconds are wall time, for a benchmark to report, not to test."""
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    before = page.evaluate(pictures)
    page.mouse.move(x, y)
    page.mouse.down()
    seen = set()
    for i in range(1, moves + 1):
        page.mouse.move(x + dx * i / moves, y)
        page.wait_for_timeout(25)
        if values:
            seen.add(str(page.evaluate(values)))
    page.mouse.up()
    let_go, last, final, after = time.monotonic(), page.evaluate(pictures), 0.0, 0
    while True:
        elapsed = time.monotonic() - let_go
        if elapsed >= watch_s + redraw_s or (elapsed >= watch_s and elapsed - final >= quiet_s and last != before):
            break
        page.wait_for_timeout(20)
        now = page.evaluate(pictures)
        if now != last:
            last, final, after = now, time.monotonic() - let_go, after + 1
    return Drag(round(final, 2), after, last != before, len(seen))


def chromium_executable() -> str | None:
    """The system's Chromium (Debian's ``chromium``), or None."""
    for candidate in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and os.path.exists(candidate):
            return candidate
    return None


def missing(reason: str) -> None:
    """A browser test without its browser: skipped on a laptop, failed in CI (.ci/run installs chromium)."""
    import pytest

    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser test, but {reason} (.ci/run installs chromium)")
    pytest.skip(f"{reason}: install chromium (apt-get install chromium) and `pip install playwright`")


@contextmanager
def launched_chromium() -> Iterator[object]:
    """Playwright driving the system's Chromium, for a browser test's module-scoped fixture."""
    executable = chromium_executable()
    if executable is None:
        missing("no chromium executable was found")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("the playwright package is not installed")
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()
