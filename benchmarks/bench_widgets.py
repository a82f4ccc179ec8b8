"""Kernel CPU per widget redraw: each slider set to 20 values in turn, as a drag would (median, ms).

    python benchmarks/bench_widgets.py           # the chunking widget trains its policy first (~5 s)
    python benchmarks/bench_widgets.py --quick   # 5 values per slider

Counts the CPU time of the whole process (``time.process_time``, every thread) from
setting the slider to the new picture being ready, so it is what the kernel spends
per value a drag delivers. Every value is new (no kept picture is reused). The
players are timed per frame.
"""

from __future__ import annotations

import argparse
import statistics
import time

import ipywidgets as W
import numpy as np

import flappy as fb
from flappy import widgets


def _parts(box: W.Widget, kind: type) -> list:
    found = [box] if isinstance(box, kind) else []
    for child in getattr(box, "children", ()):
        found += _parts(child, kind)
    return found


def per_value(slider: W.Widget, values) -> list[float]:
    """CPU ms to show each of ``values`` on ``slider`` (the widget draws in the foreground outside a kernel)."""
    spent = []
    for value in values:
        start = time.process_time()
        slider.value = value
        spent.append(1000 * (time.process_time() - start))
    return spent


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 values per slider")
    count = 5 if parser.parse_args(argv).quick else 20
    rows = []
    box = widgets.pd_controller_widget()
    for slider in _parts(box, W.FloatSlider):
        rows.append((f"PD controller ({slider.description})",
                     per_value(slider, np.linspace(slider.min, slider.max, count + 2)[1:-1].round(2).tolist())))
    box = widgets.bimodal_mse_widget()
    for slider in _parts(box, W.FloatSlider):
        rows.append((f"bimodal MSE ({slider.description})",
                     per_value(slider, np.linspace(slider.min, slider.max, count + 2)[1:-1].round(2).tolist())))
    box = widgets.chunking_widget()
    (executed,) = _parts(box, W.IntSlider)
    values = [v for v in range(1, fb.ACTION_CHUNK + 1) if v != executed.value][:count]
    rows.append(("chunking (executed)", per_value(executed, values)))
    episode = fb.evaluate(widgets.default_policy(), "easy", 1, record=True).episodes[0]
    player = widgets.episode_player(episode)
    (step,) = _parts(player, W.IntSlider)
    rows.append(("episode player (a frame)", per_value(step, list(range(0, min(episode.length, 2 * count), 2)))))
    print(f"{'widget (slider)':<34} {'median':>8} {'max':>8}  (kernel CPU per redraw, ms, {count} values)")
    for name, spent in rows:
        print(f"{name:<34} {statistics.median(spent):8.0f} {max(spent):8.0f}")


if __name__ == "__main__":
    main()
