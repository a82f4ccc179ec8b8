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
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LABEXTENSION = REPO / "flappy" / "labextension"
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
            with urllib.request.urlopen(f"{url}/api/kernels", timeout=5) as answer:
                for kernel in json.load(answer):
                    urllib.request.urlopen(urllib.request.Request(f"{url}/api/kernels/{kernel['id']}",
                                                                  method="DELETE"), timeout=5)
        except OSError:
            pass
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=3)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait(timeout=10)


def drag(page, handle, dx: float, pictures: str, moves: int = 30, quiet_s: float = 1.0) -> tuple[float, int]:
    """Drag a slider's ``handle`` by ``dx`` px as a hand does (``moves`` mouse moves 25 ms apart), then watch
    the JavaScript ``pictures`` (a function returning what is drawn) until nothing new came for ``quiet_s``
    (at most 5 s): (seconds from letting go to the last new picture, how many pictures came after letting go).
    A widget that queued every value of the drag would show dozens after letting go."""
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, moves + 1):
        page.mouse.move(x + dx * i / moves, y)
        page.wait_for_timeout(25)
    page.mouse.up()
    let_go, last, final, after = time.monotonic(), page.evaluate(pictures), 0.0, 0
    while time.monotonic() - let_go < 5.0 and time.monotonic() - let_go - final < quiet_s:
        page.wait_for_timeout(20)
        now = page.evaluate(pictures)
        if now != last:
            last, final, after = now, time.monotonic() - let_go, after + 1
    return round(final, 2), after
