"""BC end to end, both modes: the series' fast path against the tutorial-style loop.

    python benchmarks/bench_bc.py              # the README's figures, on a quiet machine
    python benchmarks/bench_bc.py --busy-core  # the same while one other process keeps a core busy
    python benchmarks/bench_bc.py --quick      # fewer epochs, for a smoke run

The same work both ways: 5 expert episodes per mode, 30 epochs of batch 64 with
Adam 1e-3, then 50 evaluation episodes with 20 predicted / 10 executed.

- fast path: what ``fb.recipes.bc_recipe`` runs (batches sliced from a shuffled copy,
  one torch thread inside train and evaluate, BCPolicy + MSE backpropagated by
  hand and one fused Adam kernel call a step, all 50 episodes in lockstep with
  one batched query per 10 steps);
- tutorial loop: the notes' loop, a DataLoader with shuffle, torch's default
  threads, ``torch.optim.Adam``, autograd, one episode at a time with a batch-1
  query every 10 steps.

Each method runs in a fresh Python process of its own, one after the other, and
is timed from after its imports. "warm" first runs one small training and
evaluation of the same method, so that one-off costs (torch importing
``torch._dynamo`` the first time a ``torch.optim`` optimizer is built, about
0.9 s here) are left out; "cold" is a lecturer's first run in a fresh kernel.
The last line is the floor under any single-core implementation of the same
training (``bench_step.py`` takes one step apart).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import subprocess
import sys
import time

MODES = ("easy", "hard")
METHODS = {"fast": "fast path (flappy)", "tutorial": "tutorial loop"}


def _fast(difficulty: str, epochs: int, eval_episodes: int, clock: dict) -> float:
    """``bc_recipe`` itself, with its evaluation run as a separate, timed call."""
    import flappy as fb

    start = time.perf_counter()
    run = fb.recipes.bc_recipe(difficulty, epochs=epochs, eval_episodes=None)  # demos, then train
    clock["demos"] += time.perf_counter() - start - run.history.seconds
    clock["train"] += run.history.seconds
    start = time.perf_counter()
    result = fb.evaluate(run.policy, difficulty, episodes=eval_episodes, seed=1000)
    clock["eval"] += time.perf_counter() - start
    return result.mean


def tutorial_training(loader, epochs: int):
    """The notes' training loop: torch.optim.Adam over a DataLoader, autograd, torch's default threads."""
    import torch

    import flappy as fb

    policy = fb.BCPolicy()
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    for _ in range(epochs):
        for s_batch, a_batch in loader:
            loss = fb.mse_loss(policy, s_batch, a_batch)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    return policy


def _tutorial(difficulty: str, epochs: int, eval_episodes: int, clock: dict) -> float:
    """The notes' loop, line for line in spirit."""
    import numpy as np
    import torch
    from torch.utils.data import DataLoader, TensorDataset

    import flappy as fb
    from flappy.evaluate import evaluate_one_at_a_time

    start = time.perf_counter()
    torch.manual_seed(0)
    demos = fb.collect_demos(difficulty, episodes=5, seed=0)
    dataset = TensorDataset(torch.as_tensor(demos.states), torch.as_tensor(demos.actions))
    loader = DataLoader(dataset, batch_size=64, shuffle=True)
    clock["demos"] += time.perf_counter() - start
    start = time.perf_counter()
    policy = tutorial_training(loader, epochs)
    clock["train"] += time.perf_counter() - start
    start = time.perf_counter()
    lengths, _ = evaluate_one_at_a_time(policy, difficulty, episodes=eval_episodes, seed=1000)
    clock["eval"] += time.perf_counter() - start
    return float(np.mean(lengths))


def _training_floor(epochs: int) -> dict:
    """The arithmetic no implementation of the training can skip: matrix products and Adam, one core."""
    import torch
    from bench_step import BATCH, floor_per_step

    import flappy as fb

    matmul, update = floor_per_step(2000)
    pairs = [len(fb.collect_demos(d, episodes=5, seed=0).states) for d in MODES]
    steps = sum(epochs * -(-n // BATCH) for n in pairs)
    return {"train": steps * (matmul + update), "torch": torch.__version__}


def worker(method: str, epochs: int, warm: bool) -> dict:
    """One method, both modes, in this process; what the parent prints."""
    import torch

    if method == "floor":
        return _training_floor(epochs)
    run = {"fast": _fast, "tutorial": _tutorial}[method]
    if warm:
        run("easy", 1, 2, {"demos": 0.0, "train": 0.0, "eval": 0.0})
    clock = {"demos": 0.0, "train": 0.0, "eval": 0.0}
    start = time.perf_counter()
    means = {d: run(d, epochs, 50, clock) for d in MODES}
    return {"seconds": time.perf_counter() - start, "means": means, **clock, "threads": torch.get_num_threads(),
            "torch": torch.__version__}


def _spin(seconds: float) -> None:
    """Keep one core busy, as a browser, a video call or a projector driver does on a lecturer's laptop."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def _in_fresh_process(method: str, epochs: int, warm: bool) -> dict:
    command = [sys.executable, __file__, "--worker", method, "--epochs", str(epochs)] + (["--warm"] if warm else [])
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 epochs instead of 30")
    parser.add_argument("--busy-core", action="store_true", help="keep one core busy in another process")
    parser.add_argument("--worker", choices=[*METHODS, "floor"], help=argparse.SUPPRESS)
    parser.add_argument("--epochs", type=int, default=30, help=argparse.SUPPRESS)
    parser.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker, args.epochs, args.warm)))
        return
    epochs = 3 if args.quick else 30
    busy = None
    if args.busy_core:
        busy = multiprocessing.Process(target=_spin, args=(3600.0,), daemon=True)
        busy.start()
    try:
        rows = {(m, w): _in_fresh_process(m, epochs, w) for w in (True, False) for m in METHODS}
        floor = _in_fresh_process("floor", epochs, False)
    finally:
        if busy is not None:
            busy.terminate()
    info = rows[("tutorial", True)]
    load = "one core busy elsewhere" if busy else "quiet machine"
    print(f"torch {info['torch']}, {info['threads']} default threads, {epochs} epochs, {load}, "
          "each method in a fresh process")
    print(f"\n{'method':<20} {'start':<5} {'both modes (s)':>14} {'demos':>6} {'train':>6} {'eval':>6}"
          f" {'easy mean':>10} {'hard mean':>10}")
    for (method, warm), r in rows.items():
        print(f"{METHODS[method]:<20} {'warm' if warm else 'cold':<5} {r['seconds']:14.2f} {r['demos']:6.2f}"
              f" {r['train']:6.2f} {r['eval']:6.2f} {r['means']['easy']:10.0f} {r['means']['hard']:10.0f}")
    for warm in (True, False):
        fast, tutorial = rows[("fast", warm)]["seconds"], rows[("tutorial", warm)]["seconds"]
        print(f"speed-up, {'warm' if warm else 'cold'}: {tutorial / fast:.1f}x")
    fast = rows[("fast", True)]
    best = floor["train"] + fast["demos"] + fast["eval"]
    print(f"\nfloor: the matrix products and Adam updates of both trainings take {floor['train']:.2f} s on one core"
          f" at full speed; with the fast path's demos and evaluation, {best:.2f} s in all, at most"
          f" {rows[('tutorial', True)]['seconds'] / best:.1f}x the tutorial loop (warm)")


if __name__ == "__main__":
    main()
