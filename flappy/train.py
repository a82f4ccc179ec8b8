"""One training loop for every loss: minibatch gradient descent with Adam.

Introduced in notebook 05, which shows this loop as it is. Each epoch shuffles
the (state, chunk) pairs once and walks through them in minibatches; each
minibatch is one call of the loss it is given, one ``backward()`` and one Adam
step. The only extras are a progress bar and the two CPU settings of
:mod:`flappy.cpu`.
"""

from __future__ import annotations

import copy
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from flappy import arguments
from flappy.cpu import small_net_cpu
from flappy.data import Demos
from flappy.grading import grading_size

# The BC recipe's training (flappy.recipes explains the choice): 15 passes over the demos in minibatches of 256.
DEFAULT_EPOCHS = 15
DEFAULT_BATCH_SIZE = 256
DEFAULT_LR = 1e-3  # Adam's step size, in every recipe

LossFn = Callable[[nn.Module, torch.Tensor, torch.Tensor], torch.Tensor]


@dataclass
class History:
    """What :func:`train` did: the mean training loss of every epoch."""

    losses: list[float] = field(default_factory=list)
    seconds: float = 0.0  # wall time, kept out of repr so that printed output is reproducible

    @property
    def final_loss(self) -> float:
        if not self.losses:
            raise ValueError("this History has no epochs yet: it is filled in by fb.train")
        return self.losses[-1]

    def __repr__(self) -> str:
        if not self.losses:
            return "History(no epochs yet)"
        return f"History({len(self.losses)} epochs, loss {self.losses[0]:.4f} -> {self.losses[-1]:.4f})"


def reinitialise(policy: nn.Module, seed: int) -> None:
    """Redraw every layer's parameters from ``seed`` (layers with ``reset_parameters``)."""
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        for module in policy.modules():
            if module is not policy and hasattr(module, "reset_parameters"):
                module.reset_parameters()


def demo_tensors(demos: Demos) -> tuple[torch.Tensor, torch.Tensor]:
    """The demos as ``(N, 4)`` and ``(N, T)`` float32 tensors, or a ValueError naming the mismatch."""
    states, actions = np.asarray(demos.states), np.asarray(demos.actions)
    if states.ndim != 2 or actions.ndim != 2:
        raise ValueError(f"demos need states (N, 4) and actions (N, chunk), got {states.shape} and {actions.shape}")
    if len(states) != len(actions):
        raise ValueError(f"demos have {len(states)} states but {len(actions)} action chunks; they must pair up")
    if len(states) == 0:
        raise ValueError("demos are empty: collect at least one episode of 20 steps or more")
    for name, array in (("states", states), ("actions", actions)):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"demos {name} hold NaN or infinite values")
    return torch.as_tensor(states, dtype=torch.float32), torch.as_tensor(actions, dtype=torch.float32)


def check_policy(policy: object, states: torch.Tensor, chunk: int) -> nn.Module:
    """``policy`` if it is a module with parameters that maps ``(B, 4)`` to ``(B, chunk)``; else a ValueError."""
    arguments.policy_module("policy", policy)
    if not any(p.requires_grad for p in policy.parameters()):
        raise ValueError("the policy has no parameters to train: did its __init__ call super().__init__() "
                         "and assign its layers to self?")
    with torch.no_grad():
        out = policy(states[:2])
    expected = (len(states[:2]), chunk)
    if not isinstance(out, torch.Tensor) or tuple(out.shape) != expected:
        shape = tuple(out.shape) if isinstance(out, torch.Tensor) else type(out).__name__
        raise ValueError(f"the policy must map states (B, 4) to chunks (B, {chunk}) like the demos' actions; "
                         f"given {expected[0]} states it returned {shape}, expected {expected}")
    return policy


def check_loss(loss: object, loss_fn: LossFn) -> torch.Tensor:
    """``loss`` if it is a scalar tensor with a gradient, else a ValueError that says which it is not."""
    name = getattr(loss_fn, "__name__", repr(loss_fn))
    if not isinstance(loss, torch.Tensor):
        raise ValueError(f"{name} must return a scalar torch tensor, got {type(loss).__name__}")
    if loss.ndim != 0:
        raise ValueError(f"{name} must return a scalar tensor, got shape {tuple(loss.shape)}; reduce it with .mean()")
    if not loss.requires_grad:
        raise ValueError(f"{name} returned a tensor without a gradient: it must be computed from policy(s_batch), "
                         "without .detach(), .item() or torch.no_grad()")
    return loss


def train(
    policy: nn.Module,
    loss_fn: LossFn,
    demos: Demos,
    epochs: int = DEFAULT_EPOCHS,
    batch_size: int = DEFAULT_BATCH_SIZE,
    lr: float = DEFAULT_LR,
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
        policy: the network to train, in place (an instance: ``BCPolicy()``).
        loss_fn: ``loss_fn(policy, s_batch (B, 4), a_batch (B, T)) -> scalar tensor``.
        demos: the dataset (:class:`~flappy.data.Demos`).
        epochs, batch_size: passes over the data, pairs per step (positive integers).
        lr: Adam's learning rate (a finite number > 0).
        seed: the seed of initialisation, shuffling and the loss's noise.
        progress: show a progress bar.
        reinit: redraw the parameters from ``seed`` first; ``False`` fine-tunes.

    Returns:
        :class:`History` with the mean loss of each epoch.
    """
    epochs = grading_size("epochs", arguments.positive_int("epochs", epochs))
    batch_size = arguments.positive_int("batch_size", batch_size)
    lr = arguments.positive_float("lr", lr)
    seed = arguments.seed("seed", seed)
    if not callable(loss_fn):
        raise ValueError(f"loss_fn must be a function loss_fn(policy, s_batch, a_batch), got {loss_fn!r}")
    if not isinstance(demos, Demos):
        raise ValueError(f"demos must be the Demos to learn from (fb.collect_demos(...)), got {type(demos).__name__}")
    states, actions = demo_tensors(demos)  # (N, 4), (N, T)
    history, start = History(), time.perf_counter()
    with small_net_cpu(), torch.random.fork_rng():
        check_policy(policy, states, actions.shape[1])
        before = copy.deepcopy(policy.state_dict())  # put back if the loss turns non-finite
        if reinit:
            reinitialise(policy, seed)
        torch.manual_seed(seed)
        shuffle = torch.Generator().manual_seed(seed)
        optimizer = torch.optim.Adam(policy.parameters(), lr=lr, fused=True)  # one kernel for all the weights
        policy.train()
        # TQDM_DISABLE (set by nbval and `make execute`) is read here: tqdm.notebook's bar ignores it.
        quiet = not progress or os.environ.get("TQDM_DISABLE", "").lower() in ("1", "true", "yes")
        bar = tqdm(range(epochs), desc="train", leave=False, disable=quiet)
        for epoch in bar:
            order = torch.randperm(len(states), generator=shuffle)
            epoch_states, epoch_actions = states[order], actions[order]  # minibatches are slices of these
            total = 0.0
            for first in range(0, len(states), batch_size):
                s_batch = epoch_states[first : first + batch_size]  # (B, 4)
                a_batch = epoch_actions[first : first + batch_size]  # (B, T)
                loss = check_loss(loss_fn(policy, s_batch, a_batch), loss_fn)
                if not torch.isfinite(loss):
                    policy.load_state_dict(before)  # the caller's weights, as they were given
                    raise FloatingPointError(
                        f"the training loss became {loss.item()} at epoch {epoch + 1}, step {first // batch_size + 1}; "
                        f"training stopped there and the policy keeps its weights from before the call (try a "
                        f"smaller lr than {lr})")
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                total += loss.item() * len(s_batch)
            history.losses.append(total / len(states))
            bar.set_postfix(loss=f"{history.losses[-1]:.4f}")
        policy.eval()
    history.seconds = time.perf_counter() - start
    return history
