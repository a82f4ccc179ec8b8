"""BC end to end, both modes: the series' code against the tutorial-style loop.

    python benchmarks/bench_bc.py              # the README's figures, on a quiet machine
    python benchmarks/bench_bc.py --busy-core  # the same while one other process keeps a core busy
    python benchmarks/bench_bc.py --quick      # a smoke run: 2 demo episodes, 1 epoch, 3 evaluation episodes, cold

The same work both ways: the BC recipe's 10 expert episodes per mode, 15 epochs
of batch 256 with Adam 1e-3, then 50 evaluation episodes with 20 predicted / 10
executed.

- series: what ``fb.recipes.bc_recipe`` runs: ``fb.train`` (batches sliced
  from a copy shuffled once an epoch, ``torch.optim.Adam``, one torch thread
  and denormals flushed inside the call) and ``fb.evaluate`` (all 50 episodes
  in lockstep, one batched query per 10 steps);
- tutorial loop (``tutorial.py``): the notes' loop, a DataLoader with shuffle,
  torch's default threads, ``torch.optim.Adam``, one episode at a time with a
  batch-1 query every 10 steps.

Each method runs in a fresh Python process of its own, one after the other, and
is timed from after its imports. "warm" first runs one small training and
evaluation of the same method, so that one-off costs (torch importing
``torch._dynamo`` the first time a ``torch.optim`` optimizer is built, about
0.9 s here) are left out; "cold" is a lecturer's first run in a fresh kernel.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import subprocess
import sys
import time

from flappy.evaluate import EVAL_EPISODES  # the protocol's 50 episodes; each method is timed in its own process
from flappy.recipes import DEMO_EPISODES

MODES = ("easy", "hard")
METHODS = {"series": "series (flappy)", "tutorial": "tutorial loop"}


def _series(difficulty: str, epochs: int, eval_episodes: int, demo_episodes: int, clock: dict) -> float:
    """``bc_recipe`` itself, with its evaluation run as a separate, timed call."""
    import flappy as fb

    start = time.perf_counter()
    run = fb.recipes.bc_recipe(difficulty, demo_episodes=demo_episodes, epochs=epochs, eval_episodes=None)
    clock["demos"] += time.perf_counter() - start - run.history.seconds
    clock["train"] += run.history.seconds
    start = time.perf_counter()
    result = fb.evaluate(run.policy, difficulty, episodes=eval_episodes, seed=1000)
    clock["eval"] += time.perf_counter() - start
    return result.mean


def _tutorial(difficulty: str, epochs: int, eval_episodes: int, demo_episodes: int, clock: dict) -> float:
    """The notes' loop, line for line in spirit."""
    import numpy as np
    import torch
    from torch.utils.data import DataLoader, TensorDataset
    from tutorial import evaluate_one_at_a_time, tutorial_training

    import flappy as fb
    from flappy.train import DEFAULT_BATCH_SIZE

    start = time.perf_counter()
    torch.manual_seed(0)
    demos = fb.collect_demos(difficulty, episodes=demo_episodes, seed=0)
    dataset = TensorDataset(torch.as_tensor(demos.states), torch.as_tensor(demos.actions))
    loader = DataLoader(dataset, batch_size=DEFAULT_BATCH_SIZE, shuffle=True)
    clock["demos"] += time.perf_counter() - start
    start = time.perf_counter()
    policy = tutorial_training(loader, epochs)
    clock["train"] += time.perf_counter() - start
    start = time.perf_counter()
    lengths, _ = evaluate_one_at_a_time(policy, difficulty, episodes=eval_episodes, seed=1000)
    clock["eval"] += time.perf_counter() - start
    return float(np.mean(lengths))


def worker(method: str, epochs: int, warm: bool, eval_episodes: int, demo_episodes: int) -> dict:
    """One method, both modes, in this process; what the parent prints."""
    import torch

    run = {"series": _series, "tutorial": _tutorial}[method]
    if warm:
        run("easy", 1, 2, demo_episodes, {"demos": 0.0, "train": 0.0, "eval": 0.0})
    clock = {"demos": 0.0, "train": 0.0, "eval": 0.0}
    start = time.perf_counter()
    means = {d: run(d, epochs, eval_episodes, demo_episodes, clock) for d in MODES}
    return {"seconds": time.perf_counter() - start, "means": means, **clock, "threads": torch.get_num_threads(),
            "torch": torch.__version__}


def _spin(seconds: float) -> None:
    """Keep one core busy, as a browser, a video call or a projector driver does on a lecturer's laptop."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def _in_fresh_process(method: str, epochs: int, warm: bool, eval_episodes: int, demo_episodes: int) -> dict:
    command = [sys.executable, __file__, "--worker", method, "--epochs", str(epochs), "--eval-episodes",
               str(eval_episodes), "--demo-episodes", str(demo_episodes)] + (["--warm"] if warm else [])
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 2 demo episodes, 1 epoch, 3 evaluation episodes, cold (no timing)")
    parser.add_argument("--busy-core", action="store_true", help="keep one core busy in another process")
    parser.add_argument("--worker", choices=list(METHODS), help=argparse.SUPPRESS)
    parser.add_argument("--epochs", type=int, default=15, help=argparse.SUPPRESS)
    parser.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--eval-episodes", type=int, default=EVAL_EPISODES, help=argparse.SUPPRESS)
    parser.add_argument("--demo-episodes", type=int, default=DEMO_EPISODES, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker, args.epochs, args.warm, args.eval_episodes, args.demo_episodes)))
        return
    # The smoke run is small enough that the tutorial loop on torch's default threads finishes in seconds
    # even with every core busy elsewhere: 2 demo episodes (8 batches), 1 epoch, 3 one-at-a-time episodes a mode.
    epochs, eval_episodes, demo_episodes, starts = ((1, 3, 2, (False,)) if args.quick else
                                                    (15, EVAL_EPISODES, DEMO_EPISODES, (True, False)))
    busy = None
    if args.busy_core:
        busy = multiprocessing.Process(target=_spin, args=(3600.0,), daemon=True)
        busy.start()
    try:
        rows = {(m, w): _in_fresh_process(m, epochs, w, eval_episodes, demo_episodes) for w in starts for m in METHODS}
    finally:
        if busy is not None:
            busy.terminate()
    info = rows[("tutorial", starts[0])]
    load = "one core busy elsewhere" if busy else "quiet machine"
    print(f"torch {info['torch']}, {info['threads']} default threads, {epochs} epochs, {eval_episodes} evaluation "
          f"episodes, {load}, each method in a fresh process")
    print(f"\n{'method':<20} {'start':<5} {'both modes (s)':>14} {'demos':>6} {'train':>6} {'eval':>6}"
          f" {'easy mean':>10} {'hard mean':>10}")
    for (method, warm), r in rows.items():
        print(f"{METHODS[method]:<20} {'warm' if warm else 'cold':<5} {r['seconds']:14.2f} {r['demos']:6.2f}"
              f" {r['train']:6.2f} {r['eval']:6.2f} {r['means']['easy']:10.0f} {r['means']['hard']:10.0f}")
    for warm in starts:
        series, tutorial = rows[("series", warm)]["seconds"], rows[("tutorial", warm)]["seconds"]
        per_mode = series / len(MODES)
        print(f"{'warm' if warm else 'cold'}: the series takes {per_mode:.2f} s a mode (demos + train + "
              f"{eval_episodes}-episode evaluation), {tutorial / series:.1f}x faster than the tutorial loop")


if __name__ == "__main__":
    main()
