"""One BC training step, taken apart: where the time goes, and the floor under it.

    python benchmarks/bench_step.py

Times, on one torch thread, a batch-64 Adam step of BCPolicy + MSE: flappy's
train() path, autograd with torch.optim.Adam with and without denormals
flushed, and the tutorial's DataLoader loop at torch's default threads; then the arithmetic no step can
avoid: the matrix products of the forward and backward pass and the fused
Adam kernel alone: the floor under any single-core implementation of the same
training built on these torch kernels (it leaves out the elementwise work, so
it is a little low). ``bench_bc.py`` turns it into the largest speed-up such an
implementation could reach over the tutorial loop.
"""

from __future__ import annotations

import argparse
import contextlib
import time

import torch
from bench_bc import tutorial_training
from torch.nn import functional as F
from torch.utils.data import DataLoader, TensorDataset

import flappy as fb
from flappy import backprop
from flappy.train import FusedAdam, flush_denormals, single_thread

BATCH = 64


def _per_call(fn, repeats: int) -> float:
    for _ in range(repeats // 10):
        fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats


def _train_step(demos, epochs: int) -> float:
    policy = fb.BCPolicy()
    history = fb.train(policy, fb.mse_loss, demos, epochs=epochs, progress=False)
    steps = epochs * -(-len(demos.states) // BATCH)
    return history.seconds / steps


def _autograd_step(demos, epochs: int, flush: bool) -> float:
    states, actions = torch.as_tensor(demos.states), torch.as_tensor(demos.actions)
    policy = fb.BCPolicy()
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3, fused=True)
    steps = 0
    start = time.perf_counter()
    with single_thread(), (flush_denormals() if flush else contextlib.nullcontext()):
        for _ in range(epochs):
            order = torch.randperm(len(states))
            for first in range(0, len(states), BATCH):
                idx = order[first : first + BATCH]
                loss = fb.mse_loss(policy, states[idx], actions[idx])
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                loss.item()
                steps += 1
    return (time.perf_counter() - start) / steps


def _tutorial_step(demos, epochs: int) -> float:
    loader = DataLoader(TensorDataset(torch.as_tensor(demos.states), torch.as_tensor(demos.actions)),
                        batch_size=BATCH, shuffle=True)
    start = time.perf_counter()
    tutorial_training(loader, epochs)
    return (time.perf_counter() - start) / (epochs * len(loader))


def floor_per_step(repeats: int) -> tuple[float, float]:
    """(matrix products of one step, the fused Adam kernel of one step), on one thread."""
    policy = fb.BCPolicy()
    first, _, second, _, third, _ = policy.net
    s, h, z3 = torch.rand(BATCH, 4), torch.rand(BATCH, 256), torch.rand(BATCH, 20)
    products = [
        lambda: F.linear(s, first.weight, first.bias),  # forward
        lambda: F.linear(h, second.weight, second.bias),
        lambda: F.linear(h, third.weight, third.bias),
        lambda: z3.t().mm(h),  # dL/dW3
        lambda: z3.mm(third.weight),  # dL/dh2
        lambda: h.t().mm(h),  # dL/dW2
        lambda: h.mm(second.weight),  # dL/dh1
        lambda: h.t().mm(s),  # dL/dW1
    ]
    params = list(policy.parameters())
    for p in params:
        p.grad = torch.randn_like(p) * 1e-3
    adam = FusedAdam(params, 1e-3)
    with single_thread(), flush_denormals(), torch.no_grad():
        matmul = sum(_per_call(fn, repeats) for fn in products)
        update = _per_call(adam.step, repeats)
    return matmul, update


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=30, help="30: denormals appear late in training")
    args = parser.parse_args()
    demos = fb.collect_demos("hard", episodes=5, seed=0)
    steps_per_mode = 30 * -(-len(demos.states) // BATCH)
    assert backprop.applies(fb.BCPolicy(), fb.mse_loss)
    rows = [
        ("fb.train (by hand, fused Adam kernel, 1 thread)", _train_step(demos, args.epochs)),
        ("autograd + torch.optim.Adam, 1 thread, flushed", _autograd_step(demos, args.epochs, True)),
        ("autograd + torch.optim.Adam, 1 thread", _autograd_step(demos, args.epochs, False)),
        ("tutorial: DataLoader, default threads", _tutorial_step(demos, args.epochs)),
    ]
    matmul, update = floor_per_step(2000)
    rows += [("floor: the 8 matrix products alone", matmul), ("floor: the fused Adam kernel alone", update),
             ("floor: both", matmul + update)]
    print(f"torch {torch.__version__}; one step = batch {BATCH}; {steps_per_mode} steps per mode at 30 epochs\n")
    print(f"{'':<50} {'ms/step':>8} {'train, both modes (s)':>22}")
    for name, seconds in rows:
        print(f"{name:<50} {seconds * 1e3:8.3f} {2 * steps_per_mode * seconds:22.2f}")


if __name__ == "__main__":
    main()
