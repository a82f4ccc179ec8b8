"""Fly it yourself, in the browser: environment steps a second, pointer-to-screen latency, kernel CPU per step.

    python benchmarks/bench_fly.py               # three flights on hard (about a minute)
    python benchmarks/bench_fly.py --flights 1

A notebook making ``fb.widgets.fly("hard")`` is served by JupyterLab (tests/live_lab.py)
to Debian's Chromium, Run All, and the bird is flown by real pointer moves over the
canvas (``page.mouse.move`` every 20 ms, a slow wave up and down, as a hand does)
from a click to its crash, then a click restarts it on the next seed. The front end
logs into ``window.flappyFlyTrace`` (set here; the widget only writes to it when it
exists) each pointer move, each message sent and reply received, and each animation
frame it draws (one a frame, with the line and the latest reply). From that log:

- pace: environment steps a second during each flight (steps / seconds from the
  start's reply to the crash's), against the goal of at least 20;
- line: pointer move (the event's timestamp) -> the animation frame that draws the target line there;
- bird: pointer move -> the frame that draws the reply to the first step sent after that
  move (with that target, or a newer one): the bird on screen has been stepped with it.

- a step's three legs (medians): the browser sends -> the kernel's handler has it, the handler,
  the handler has sent -> the page has the reply (one wall clock: the kernel's
  ``time.time()`` and the page's ``performance.timeOrigin + performance.now()``). The widget
  has at most two steps in flight, so the pace is at most 2 / round trip.

Kernel CPU: ``time.process_time`` around the widget's message handler (its ``cpu_s``),
and the kernel process's whole CPU over the flights (comm, ipykernel, zmq) per step.
The machine's yardstick is printed beside: the load average, and the README's plain
Python loop (``for i in range(20_000_000): s += i``) timed in this process.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from live_lab import APP_READY, CHROMIUM_ARGS, KERNEL_IDLE, running_lab  # noqa: E402

CANVAS = ".flappy-fly-canvas"
DONE = f"document.querySelector('{CANVAS}').dataset.done === '1'"
# Run code in the notebook's kernel (beside the widget, between its messages); its printed text.
KERNEL = """async (code) => {
  const kernel = jupyterapp.shell.currentWidget.sessionContext.session.kernel;
  let out = "";
  const future = kernel.requestExecute({code, store_history: false});
  future.onIOPub = (msg) => { if (msg.header.msg_type === "stream") out += msg.content.text; };
  await future.done;
  return out;
}"""


# In the kernel: its CPU from here on, and the wall clock as each message is handled (the browser's is
# performance.timeOrigin + performance.now(): one clock, the machine's).
TIMED = """import time
_t0, _clock, _handle = time.process_time(), [], box.canvas.handle
def _timed(content):
    received = time.time()
    _handle(content)
    _clock.append((received, time.time()))
box.canvas.handle = _timed
"""


def split(trace: list[dict], clock: list[list[float]], origin: float) -> tuple[float, float, float]:
    """Median ms of a step's three legs: browser sends -> kernel has it, kernel handles, kernel sent -> reply in."""
    sent = [e for e in trace if e["kind"] == "sent"]
    replies = [e for e in trace if e["kind"] == "reply"]  # one per message sent, in order
    legs = [(1000 * a - origin - s["t"], 1000 * (z - a), origin + r["t"] - 1000 * z)
            for s, r, (a, z) in zip(sent, replies, clock)]
    return tuple(statistics.median(leg[i] for leg in legs) for i in range(3))


def yardstick() -> str:
    start = time.perf_counter()
    s = 0
    for i in range(20_000_000):
        s += i
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return f"plain loop {time.perf_counter() - start:.2f} s (README: 1.52 s on the slow day), load average {load}"


def notebook(folder: Path) -> Path:
    import nbformat

    nb = nbformat.v4.new_notebook(metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                           "language": "python"}})
    nb.cells = [nbformat.v4.new_code_cell("import flappy as fb\nbox = fb.widgets.fly('hard', seed=0)\nbox")]
    path = folder / "fly.ipynb"
    nbformat.write(nb, path)
    return path


def fly_once(page, box: dict, phase: float) -> None:
    """Click the canvas, then move the pointer in a slow wave until the flight ends."""
    x = box["x"] + box["width"] * 0.4
    page.mouse.click(x, box["y"] + box["height"] / 2)
    i = 0
    while not page.evaluate(DONE) or i < 5:
        y = box["y"] + box["height"] * (0.5 + 0.22 * math.sin(phase + i / 15))
        page.mouse.move(x, y)
        page.wait_for_timeout(20)
        i += 1


def percentiles(values: list[float]) -> str:
    values = sorted(values)
    p95 = values[min(len(values) - 1, int(0.95 * len(values)))]
    return f"median {statistics.median(values):5.0f}   95% {p95:5.0f}   max {values[-1]:5.0f}   ({len(values)} moves)"


def analyse(trace: list[dict]) -> dict:
    """Pace per flight, and the two latencies of every pointer move (ms), from the front end's log.

    The log's events: ``move`` (a pointer event, its timestamp), ``sent`` (a message out), ``reply``
    (a scene in), ``drawn`` (an animation frame that drew the picture; ``moved`` if the line moved).
    """
    moves = [e for e in trace if e["kind"] == "move"]
    sent = [e for e in trace if e["kind"] == "sent"]
    replies = [e for e in trace if e["kind"] == "reply"]
    drawn = [e for e in trace if e["kind"] == "drawn"]
    line, bird = [], []
    for move in moves:
        painted = next((d for d in drawn if d["moved"] and d["t"] >= move["t"]), None)
        if painted:
            line.append(painted["t"] - move["t"])
        step = next((s for s in sent if s["t"] >= move["t"] and s.get("target") is not None), None)
        reply = step and next((r for r in replies if r["t"] >= step["t"] and r["step"] == step["step"] + 1), None)
        shown = reply and next((d for d in drawn if d["t"] >= reply["t"]), None)
        if shown:
            bird.append(shown["t"] - move["t"])
    flights: list[list[dict]] = []
    for r in replies:  # a flight: its step-0 scene (the start's reply), then one scene per step
        if r["step"] == 0:
            flights.append([r])
        elif flights and r["step"] == flights[-1][-1]["step"] + 1:
            flights[-1].append(r)
    flights = [(f[-1]["step"], (f[-1]["t"] - f[0]["t"]) / 1000) for f in flights if len(f) > 1]
    return {"line": line, "bird": bird, "flights": flights}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=3, help="flights to fly (each to its crash)")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        root = Path(tmp)
        (root / "notebooks").mkdir()
        path = notebook(root / "notebooks")
        with running_lab(root, path.parent) as url:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            page.set_default_timeout(120_000)
            page.goto(f"{url}/lab/tree/{path.name}")
            page.wait_for_function(APP_READY)
            page.wait_for_function(KERNEL_IDLE)
            page.evaluate("jupyterapp.commands.execute('notebook:run-all-cells')")
            page.wait_for_selector(CANVAS)
            page.wait_for_function(KERNEL_IDLE)
            page.locator(CANVAS).scroll_into_view_if_needed()
            box = page.locator(CANVAS).bounding_box()
            page.evaluate(KERNEL, TIMED)
            page.evaluate("window.flappyFlyTrace = []")
            for n in range(args.flights):
                fly_once(page, box, phase=n)
            trace = page.evaluate("window.flappyFlyTrace")
            kernel = json.loads(page.evaluate(KERNEL, (
                "import json, time; _cpu = box.canvas.cpu_s; _steps = sum(f.length for f in box.game.flights)\n"
                "print(json.dumps({'handler': sorted(_cpu), 'whole': (time.process_time() - _t0) / _steps,"
                " 'steps': _steps, 'clock': _clock}))")))
            origin = page.evaluate("performance.timeOrigin")
            browser.close()
    found = analyse(trace)
    print(f"fly: {args.flights} flights on hard, {kernel['steps']} steps; {yardstick()}")
    for steps, seconds in found["flights"]:
        print(f"  a flight of {steps:4d} steps in {seconds:5.1f} s: {steps / seconds:5.1f} steps/s (goal >= 20)")
    print(f"pointer move -> target line painted, ms:  {percentiles(found['line'])}")
    print(f"pointer move -> bird stepped with it, ms: {percentiles(found['bird'])}   (goal <= 100)")
    handler = [1000 * s for s in kernel["handler"]]
    legs = split(trace, kernel["clock"], origin)
    print(f"a step's round trip, medians, ms: browser -> kernel {legs[0]:.0f}, in the kernel {legs[1]:.1f}, "
          f"kernel -> the page has the reply {legs[2]:.0f}")
    print(f"kernel CPU per step, ms: the handler median {statistics.median(handler):.2f}, max {max(handler):.2f}; "
          f"the whole kernel process {1000 * kernel['whole']:.2f}")


if __name__ == "__main__":
    main()
