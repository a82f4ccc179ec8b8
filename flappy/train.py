"""One training loop for every loss: minibatch gradient descent with Adam.

Introduced in notebook 04. The nets here are tiny, so the loop is written for
speed on a CPU: each epoch's minibatches are slices of two shuffled tensors
(no DataLoader); torch runs on one thread inside the call, with denormal
floats flushed to zero (:func:`flush_denormals`); Adam is one fused kernel
call a step (:class:`FusedAdam`); and the series' own ``BCPolicy`` with
``mse_loss`` is backpropagated by hand (:mod:`flappy.backprop`), bitwise as
autograd would.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from flappy import backprop
from flappy.data import Demos

# Chosen so that easy-mode BC reaches the 1000-step cap reliably from 5 demo
# episodes (about 4900 pairs, 77 steps an epoch); more epochs change nothing
# on hard mode, where the mean of two modes is what MSE converges to anyway.
DEFAULT_EPOCHS = 30

LossFn = Callable[[nn.Module, torch.Tensor, torch.Tensor], torch.Tensor]


@dataclass
class History:
    """What :func:`train` did: the mean training loss of every epoch."""

    losses: list[float] = field(default_factory=list)
    seconds: float = 0.0  # wall time, kept out of repr so that printed output is reproducible

    @property
    def final_loss(self) -> float:
        return self.losses[-1]

    def __repr__(self) -> str:
        return f"History({len(self.losses)} epochs, loss {self.losses[0]:.4f} -> {self.losses[-1]:.4f})"


@contextmanager
def single_thread() -> Iterator[None]:
    """Run torch on one thread, then restore the caller's setting.

    For nets this small, waking up a thread pool costs more than the arithmetic.
    """
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _flushing_denormals() -> bool:
    """Whether this thread's CPU treats float32 values below ~1.2e-38 as zero."""
    return torch.tensor(1e-39, dtype=torch.float32).item() == 0.0


@contextmanager
def flush_denormals() -> Iterator[None]:
    """Treat denormal floats (below ~1.2e-38) as zero on this thread, then restore.

    Training makes some: Adam's running mean of squared gradients for weights
    whose gradient has all but vanished. On x86 CPUs each arithmetic step on one
    costs a slow microcode assist; flushing them takes a third off BC's training
    time here. Nothing the nets learn moves: with eps = 1e-8 in Adam's
    denominator those values are ~1e-30 below anything that changes a weight,
    and the trained weights are bitwise those of a run without flushing
    (``tests/test_train_fast_path.py``). A no-op where the CPU cannot flush.
    torch sets and restores the two x86 flags (flush-to-zero, denormals-are-zero)
    together, for the calling thread only: with one torch thread inside
    :func:`train`, that is where all the arithmetic runs.
    """
    before = _flushing_denormals()
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(before)


def reinitialise(policy: nn.Module, seed: int) -> None:
    """Redraw every layer's parameters from ``seed`` (layers with ``reset_parameters``)."""
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        for module in policy.modules():
            if module is not policy and hasattr(module, "reset_parameters"):
                module.reset_parameters()


def check_demos(demos: Demos) -> tuple[torch.Tensor, torch.Tensor]:
    """The demos as ``(N, 4)`` and ``(N, T)`` float32 tensors, or a ValueError naming the mismatch."""
    states, actions = np.asarray(demos.states), np.asarray(demos.actions)
    if states.ndim != 2 or actions.ndim != 2:
        raise ValueError(
            f"demos need states (N, 4) and actions (N, chunk), got {states.shape} and {actions.shape}"
        )
    if len(states) != len(actions):
        raise ValueError(f"demos have {len(states)} states but {len(actions)} action chunks; they must pair up")
    if len(states) == 0:
        raise ValueError("demos are empty: collect at least one episode of 20 steps or more")
    for name, array in (("states", states), ("actions", actions)):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"demos {name} hold NaN or infinite values")
    return torch.as_tensor(states, dtype=torch.float32), torch.as_tensor(actions, dtype=torch.float32)


def _check_loss(loss: object, loss_fn: LossFn) -> torch.Tensor:
    name = getattr(loss_fn, "__name__", repr(loss_fn))
    if not isinstance(loss, torch.Tensor):
        raise ValueError(f"{name} must return a scalar torch tensor, got {type(loss).__name__}")
    if loss.ndim != 0:
        raise ValueError(
            f"{name} must return a scalar tensor, got shape {tuple(loss.shape)}; reduce it with .mean()"
        )
    if not loss.requires_grad:
        raise ValueError(
            f"{name} returned a tensor without a gradient: it must be computed from policy(s_batch), "
            "without .detach(), .item() or torch.no_grad()"
        )
    return loss


def _fused_adam_kernel() -> Callable | None:
    """torch's fused Adam kernel (private API), if this torch has one that takes our call."""
    kernel = getattr(torch, "_fused_adam_", None)
    if kernel is None:
        return None
    probe = [torch.zeros(1)]
    try:  # a moved signature fails while parsing the arguments, before any update
        _call_fused_adam(kernel, probe, [torch.zeros(1)], [torch.zeros(1)], [torch.zeros(1)], [torch.ones(())],
                         lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    except (TypeError, RuntimeError):
        return None
    return kernel


def _call_fused_adam(kernel: Callable, params, grads, exp_avgs, exp_avg_sqs, steps, lr, betas, eps) -> None:
    kernel(params, grads, exp_avgs, exp_avg_sqs, [], steps, amsgrad=False, lr=lr, beta1=betas[0], beta2=betas[1],
           weight_decay=0.0, eps=eps, maximize=False, grad_scale=None, found_inf=None)


class FusedAdam:
    """Adam's update exactly as ``torch.optim.Adam(fused=True)`` makes it, one kernel call a step.

    Calling the fused kernel directly skips the Optimizer's bookkeeping (about
    0.1 ms a step, as much as the update itself for these nets) and the ~0.9 s
    that constructing the first ``torch.optim`` optimizer of a process spends
    importing ``torch._dynamo``: the lecturer's first retrain in a fresh kernel.
    Bitwise equal to ``torch.optim.Adam(fused=True)``
    (``tests/test_train_fast_path.py``), parameters without a gradient skipped
    as it skips them. Where this torch has no such kernel, or one with another
    signature, it is torch's default ``torch.optim.Adam`` (equal up to rounding).
    """

    def __init__(self, params: list[nn.Parameter], lr: float, betas=(0.9, 0.999), eps: float = 1e-8):
        if not params:
            raise ValueError(
                "the policy has no parameters to train: did its __init__ call super().__init__() "
                "and assign its layers to self?"
            )
        self.params, self.lr, self.betas, self.eps = params, lr, betas, eps
        self.exp_avg = [torch.zeros_like(p) for p in params]
        self.exp_avg_sq = [torch.zeros_like(p) for p in params]
        self.steps = [torch.zeros((), dtype=torch.float32) for _ in params]
        self.kernel = _fused_adam_kernel()
        self.fallback = None if self.kernel is not None else torch.optim.Adam(params, lr=lr, betas=betas, eps=eps)

    def step(self) -> None:
        if self.fallback is not None:
            self.fallback.step()
            return
        live = [i for i, p in enumerate(self.params) if p.grad is not None]
        if not live:  # nothing got a gradient this step: torch.optim does nothing either
            return
        steps = [self.steps[i] for i in live]
        torch._foreach_add_(steps, 1)
        _call_fused_adam(
            self.kernel,
            [self.params[i] for i in live],
            [self.params[i].grad for i in live],
            [self.exp_avg[i] for i in live],
            [self.exp_avg_sq[i] for i in live],
            steps,
            lr=self.lr,
            betas=self.betas,
            eps=self.eps,
        )


def train(
    policy: nn.Module,
    loss_fn: LossFn,
    demos: Demos,
    epochs: int = DEFAULT_EPOCHS,
    batch_size: int = 64,
    lr: float = 1e-3,
    seed: int = 0,
    progress: bool = True,
    reinit: bool = True,
) -> History:
    """Fit ``policy`` to the demos by minimising ``loss_fn`` with Adam.

    Each epoch visits every (state, chunk) pair once in a shuffled order, in
    minibatches of ``batch_size``. The result depends on ``seed`` alone: with
    ``reinit=True`` the policy's parameters are first redrawn from it, and it
    seeds the shuffling and any randomness inside ``loss_fn``.

    Args:
        policy: the network to train, in place.
        loss_fn: ``loss_fn(policy, s_batch (B, 4), a_batch (B, T)) -> scalar tensor``.
        demos: the dataset (:class:`~flappy.data.Demos`).
        epochs, batch_size, lr: the usual.
        seed: the seed of initialisation, shuffling and the loss's noise.
        progress: show a progress bar.
        reinit: redraw the parameters from ``seed`` first; ``False`` fine-tunes.

    Returns:
        :class:`History` with the mean loss of each epoch.
    """
    if epochs < 1 or batch_size < 1 or lr <= 0:
        raise ValueError(f"need epochs >= 1, batch_size >= 1 and lr > 0, got {epochs}, {batch_size}, {lr}")
    states, actions = check_demos(demos)  # (N, 4), (N, T)
    history = History()
    start = time.perf_counter()
    with single_thread(), flush_denormals(), torch.random.fork_rng():
        if reinit:
            reinitialise(policy, seed)
        torch.manual_seed(seed)
        generator = torch.Generator().manual_seed(seed)
        params = list(policy.parameters())
        optimizer = FusedAdam(params, lr)
        by_hand = backprop.bc_mse_gradients(policy) if backprop.applies(policy, loss_fn) else None
        policy.train()
        bar = tqdm(range(epochs), desc="train", disable=not progress, leave=False)
        for epoch in bar:
            order = torch.randperm(len(states), generator=generator)
            shuffled_states, shuffled_actions = states[order], actions[order]  # batches are slices of these
            total = 0.0
            for first in range(0, len(states), batch_size):
                s_batch = shuffled_states[first : first + batch_size]
                a_batch = shuffled_actions[first : first + batch_size]
                if by_hand is not None:
                    loss = by_hand(s_batch, a_batch)
                else:
                    loss = _check_loss(loss_fn(policy, s_batch, a_batch), loss_fn)
                    for p in params:
                        p.grad = None
                    loss.backward()
                optimizer.step()
                total += loss.item() * len(s_batch)
            history.losses.append(total / len(states))
            if not np.isfinite(history.losses[-1]):
                raise FloatingPointError(f"the training loss became {history.losses[-1]} at epoch {epoch + 1}")
            bar.set_postfix(loss=f"{history.losses[-1]:.4f}")
        policy.eval()
    history.seconds = time.perf_counter() - start
    return history
