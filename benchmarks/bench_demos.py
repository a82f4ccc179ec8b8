"""How long collecting expert demonstrations takes: the course's 500 hard episodes.

    python benchmarks/bench_demos.py
"""

from __future__ import annotations

import time

import flappy as fb


def main() -> None:
    for difficulty, episodes in [("easy", fb.recipes.DEMO_EPISODES), ("hard", fb.recipes.DEMO_EPISODES), ("hard", 500)]:
        best = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            demos = fb.collect_demos(difficulty, episodes=episodes, seed=0)
            best = min(best, time.perf_counter() - start)
        print(f"{difficulty:<5} {episodes:4d} episodes -> {len(demos):7d} pairs in {best:6.2f} s (best of 3)")


if __name__ == "__main__":
    main()
