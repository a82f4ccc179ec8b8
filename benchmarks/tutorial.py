"""The tutorial-style loops: what the series' code is benchmarked and tested against.

- :func:`tutorial_training`: the notes' training loop, ``torch.optim.Adam`` over
  a ``DataLoader`` with shuffling, at torch's default threads;
- :func:`evaluate_one_at_a_time`: one ``FlappyBirdEnv`` episode after another, a
  batch-1 query every ``execute`` steps. ``tests/test_evaluate.py`` holds
  ``fb.evaluate`` (all episodes in lockstep) equal to it, episode for episode.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

import flappy as fb
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED
from flappy.train import DEFAULT_LR


def tutorial_training(loader, epochs: int) -> nn.Module:
    """Train a fresh ``BCPolicy`` with MSE over ``loader``'s ``(s_batch, a_batch)`` for ``epochs`` epochs."""
    policy = fb.BCPolicy()
    optimizer = torch.optim.Adam(policy.parameters(), lr=DEFAULT_LR)
    for _ in range(epochs):
        for s_batch, a_batch in loader:
            loss = fb.mse_loss(policy, s_batch, a_batch)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    return policy


def evaluate_one_at_a_time(
    policy: nn.Module, difficulty: str, episodes: int = EVAL_EPISODES, seed: int = EVAL_SEED,
    execute: int = fb.EXECUTE_STEPS,
) -> tuple[np.ndarray, list[str | None]]:
    """Each episode in its own ``FlappyBirdEnv``, seeded ``seed + i``.

    Returns:
        ``lengths (episodes,)`` and the crash cause of each episode (None at the cap).
    """
    lengths, causes = [], []
    for i in range(episodes):
        env = fb.FlappyBirdEnv(difficulty)
        obs, info = env.reset(seed=seed + i)
        t, done = 0, False
        while not done:
            with torch.no_grad():
                chunk = policy(torch.as_tensor(obs).unsqueeze(0))[0].numpy()  # (1, 4) -> (20,)
            for target in chunk[:execute]:
                obs, _, terminated, truncated, info = env.step(target)
                t += 1
                done = terminated or truncated
                if done:
                    break
        lengths.append(t)
        causes.append(info.get("crash_cause"))
    return np.array(lengths), causes
