"""The benchmarks the README quotes still run: each once, in its quick form (timings are not tested)."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.slow
@pytest.mark.parametrize("script, args", [("bench_bc.py", ["--quick"]), ("bench_flow.py", ["--quick"]),
                                          ("bench_demos.py", []), ("bench_widgets.py", ["--quick"])])
def test_a_benchmark_runs_to_the_end(script, args):
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip(), f"{script} printed nothing"
