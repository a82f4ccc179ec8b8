"""How long collecting expert demonstrations takes: the course's 500 hard episodes.

    python benchmarks/bench_demos.py
    python benchmarks/bench_demos.py --quick   # a smoke run: 2 episodes a mode, once
"""

from __future__ import annotations

import argparse
import time

import flappy as fb


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run: 2 episodes a mode, once (no timing)")
    quick = parser.parse_args().quick
    runs = [("easy", 2), ("hard", 2)] if quick else [
        ("easy", fb.recipes.DEMO_EPISODES), ("hard", fb.recipes.DEMO_EPISODES), ("hard", 500)]
    repeats = 1 if quick else 3
    for difficulty, episodes in runs:
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            demos = fb.collect_demos(difficulty, episodes=episodes, seed=0)
            best = min(best, time.perf_counter() - start)
        print(f"{difficulty:<5} {episodes:4d} episodes -> {len(demos):7d} pairs in {best:6.2f} s (best of {repeats})")


if __name__ == "__main__":
    main()
