"""The benchmarks the README quotes still run: each once, in its quick form (timings are not tested)."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


# Each smoke run (--quick) took at most 55 s, 20 s of CPU, on a busy 2-core machine: 10x headroom.
SMOKE_TIMEOUT = 600


@pytest.mark.slow
@pytest.mark.parametrize("script", ["bench_bc.py", "bench_flow.py", "bench_demos.py", "bench_widgets.py"])
def test_a_benchmark_runs_to_the_end(script):
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), "--quick"], capture_output=True, text=True,
                          timeout=SMOKE_TIMEOUT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip(), f"{script} printed nothing"


def test_the_live_deck_walk_names_what_it_can_present():
    """benchmarks/bench_live_deck.py presents lectures in a browser (minutes: run by hand); a wrong name is refused
    before anything starts."""
    done = subprocess.run([sys.executable, str(BENCHMARKS / "bench_live_deck.py"), "99"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert "no lecture 99: choose from 01 02 03 04 05 06 07" in done.stderr
