"""The series' standard recipes: one call from nothing to a trained, evaluated policy.

Introduced in notebook 05 (BC); the command line (``python -m flappy``), the
figures and the tests use the same recipes, so every number in the series comes
from the same code.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from flappy import arguments
from flappy.dagger import (
    DAGGER_BATCH_SIZE,
    DAGGER_EPOCHS,
    DAGGER_ROLLOUT_EPISODES,
    DAGGER_ROUNDS,
    DaggerResult,
    check_dagger_arguments,
    dagger,
)
from flappy.data import Demos, collect_demos
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult, evaluate
from flappy.flow import SAMPLE_STEPS, FlowMatchingPolicy, PairFn, flow_matching_loss, flow_pair
from flappy.losses import mse_loss
from flappy.physics import check_difficulty
from flappy.policies import BCPolicy
from flappy.train import DEFAULT_EPOCHS, DEFAULT_LR, History, LossFn, train

# Ten expert episodes (9,810 pairs), 15 epochs of batch 256: about 580 Adam steps, a second or two on a
# laptop CPU. Over training seeds 0-4 on the course's task (measurements/controls.json): easy 902 +/- 16,
# hard 432 +/- 51 with 236 of 241 crashes in a wall. Fitting harder helps easy mode (50 episodes 961, the
# notes' 5 episodes x 30 epochs of 64: 944) and changes how hard mode fails: the bird drifts off the first
# double pipe's midpoint during the 219-step hover before it and crashes above or below both openings
# (50 episodes: 313, only 39 of 239 crashes in a wall). Notebook 06 shows both; this recipe keeps the trap
# the crash that students see first.
DEMO_EPISODES = 10


@dataclass
class Run:
    """A trained policy with the data it learned from and how it did."""

    policy: nn.Module
    demos: Demos
    history: History
    result: EvalResult | None


def _check(difficulty: str, demo_episodes: int, epochs: int, seed: int, eval_episodes: int | None,
           eval_seed: int, make_policy: object = BCPolicy) -> None:
    """The recipes' arguments, each by its own name, before any work."""
    check_difficulty(difficulty)
    arguments.positive_int("demo_episodes", demo_episodes)
    arguments.positive_int("epochs", epochs)
    arguments.seed("seed", seed, room=demo_episodes - 1)  # demo episode i is seeded seed + i
    if eval_episodes is not None:
        arguments.seed("eval_seed", eval_seed, room=arguments.positive_int("eval_episodes", eval_episodes) - 1)
    if not isinstance(make_policy, type) and isinstance(make_policy, nn.Module) or not callable(make_policy):
        raise ValueError(f"make_policy must make a new policy when called (a class like BCPolicy, without "
                         f"parentheses), got {make_policy!r}")


def _evaluated(run: Run, difficulty: str, eval_episodes: int | None, eval_seed: int, record: bool) -> Run:
    """``run`` with its evaluation over ``eval_episodes`` episodes filled in (none if None)."""
    if eval_episodes is not None:
        run.result = evaluate(run.policy, difficulty, episodes=eval_episodes, seed=eval_seed, record=record)
    return run


def bc_recipe(
    difficulty: str,
    demo_episodes: int = DEMO_EPISODES,
    epochs: int = DEFAULT_EPOCHS,
    seed: int = 0,
    eval_episodes: int | None = EVAL_EPISODES,
    eval_seed: int = EVAL_SEED,
    record: bool = False,
    progress: bool = False,
    make_policy: Callable[[], nn.Module] = BCPolicy,
    loss_fn: LossFn = mse_loss,
    window: Callable | None = None,
    demos: Demos | None = None,
) -> Run:
    """Behavior cloning with MSE: collect demos, train ``BCPolicy``, evaluate.

    Args:
        difficulty: ``"easy"`` or ``"hard"``.
        demo_episodes: expert episodes to learn from (seeded ``seed + i``).
        epochs: passes over the demos.
        seed: seeds the demos, the initialisation and the shuffling.
        eval_episodes: evaluation episodes (seeded ``eval_seed + i``); None skips it.
        record: keep the evaluation trajectories.
        make_policy, loss_fn, window: the policy class, the loss and the windowing
            function (:func:`flappy.data.window_chunks` by default); the notebooks
            pass the student's own when their checks say correct.
        demos: learn from these instead of collecting the expert's (a class's flights,
            :func:`flappy.flights.to_demos`); ``demo_episodes`` and ``window`` are then unused.
    """
    _check(difficulty, demo_episodes, epochs, seed, eval_episodes, eval_seed, make_policy)
    if demos is None:
        demos = collect_demos(difficulty, episodes=demo_episodes, seed=seed, window=window)
    elif not isinstance(demos, Demos) or demos.difficulty != difficulty:
        raise ValueError(f"demos must be a Demos of {difficulty!r} pairs, got {demos!r}")
    policy = make_policy()
    history = train(policy, loss_fn, demos, epochs=epochs, seed=seed, progress=progress)
    return _evaluated(Run(policy, demos, history, None), difficulty, eval_episodes, eval_seed, record)


# Flow matching needs more data than BC: the two modes are seen only at the
# double pipes, so 50 episodes (49,050 pairs, 300 coin flips of the expert)
# rather than BC's 10. Batch 512 with lr 3e-3; the loss sits near 0.15-0.17 for
# the first epochs, then falls. On the course's task (seed 0): hard 929 +/- 177
# with 8 of 50 episodes in the wall, easy 992.
FLOW_DEMO_EPISODES = 50
FLOW_EPOCHS = 30
FLOW_BATCH_SIZE = 512
FLOW_LR = 3e-3


def flow_recipe(
    difficulty: str,
    demo_episodes: int = FLOW_DEMO_EPISODES,
    epochs: int = FLOW_EPOCHS,
    batch_size: int = FLOW_BATCH_SIZE,
    lr: float = FLOW_LR,
    steps: int = SAMPLE_STEPS,
    seed: int = 0,
    eval_episodes: int | None = EVAL_EPISODES,
    eval_seed: int = EVAL_SEED,
    record: bool = False,
    progress: bool = False,
    pair: PairFn = flow_pair,
) -> Run:
    """Flow matching: collect demos, train ``FlowMatchingPolicy`` with the flow loss, evaluate.

    The same ``train`` loop and ``evaluate`` as BC; only the policy, the loss
    and the recipe's sizes differ.

    Args:
        difficulty: ``"easy"`` or ``"hard"``.
        demo_episodes: expert episodes to learn from (seeded ``seed + i``).
        epochs, batch_size, lr: the training.
        steps: Euler steps per sample (``flappy.flow.SAMPLE_STEPS``).
        seed: seeds the demos, the initialisation, the shuffling and the loss's noise.
        eval_episodes: evaluation episodes (seeded ``eval_seed + i``; the sampling
            noise is seeded ``eval_seed``); None skips it.
        record: keep the evaluation trajectories.
        pair: the ``(x_t, v_target)`` function of the loss; notebook 07 passes the student's ``flow_pair``.
    """
    _check(difficulty, demo_episodes, epochs, seed, eval_episodes, eval_seed)
    policy = FlowMatchingPolicy(steps=steps)
    demos = collect_demos(difficulty, episodes=demo_episodes, seed=seed)
    loss = functools.partial(flow_matching_loss, pair=pair)
    history = train(
        policy, loss, demos, epochs=epochs, batch_size=batch_size, lr=lr, seed=seed,
        progress=progress,
    )
    return _evaluated(Run(policy, demos, history, None), difficulty, eval_episodes, eval_seed, record)


def dagger_recipe(
    difficulty: str,
    relabeler: str = "deterministic",
    rounds: int = DAGGER_ROUNDS,
    rollout_episodes: int = DAGGER_ROLLOUT_EPISODES,
    demo_episodes: int = DEMO_EPISODES,
    epochs: int = DAGGER_EPOCHS,
    relabel_demos: bool = True,
    seed: int = 0,
    eval_episodes: int = EVAL_EPISODES,
    eval_seed: int = EVAL_SEED,
    progress: bool = False,
    make_policy: Callable[[], nn.Module] = BCPolicy,
    loss_fn: LossFn = mse_loss,
) -> DaggerResult:
    """:func:`bc_recipe`, then :func:`flappy.dagger.dagger` on its policy and demos.

    Round 0 is the BC recipe's policy, so it scores exactly what ``bc_recipe`` scores.

    Args:
        difficulty: ``"easy"`` or ``"hard"``.
        relabeler: ``"deterministic"`` (the fix) or ``"stochastic"`` (the control).
        rounds: relabelling rounds. rollout_episodes: policy episodes per round.
        demo_episodes: the BC start's expert episodes.
        epochs: fine-tuning epochs per round on the aggregated data.
        relabel_demos: the relabeller labels the demos' states too (``False``: the demos keep the
            demonstrator's labels, a control).
        seed: seeds the demos, the training and the stochastic relabeller.
        eval_episodes, eval_seed: the evaluation after every round.
        make_policy, loss_fn: the BC start's policy class and the loss of every training.
    Returns:
        :class:`~flappy.dagger.DaggerResult`: ``.policy``, ``.results`` (one
        :class:`EvalResult` per round, BC first), ``.result`` (the last), ``.demos``.
    """
    _check(difficulty, demo_episodes, epochs, seed, eval_episodes, eval_seed, make_policy)
    check_dagger_arguments(relabeler, rounds, rollout_episodes, epochs, DAGGER_BATCH_SIZE, DEFAULT_LR, seed,
                           eval_episodes, eval_seed)
    start = bc_recipe(difficulty, demo_episodes=demo_episodes, seed=seed, eval_episodes=None, progress=progress,
                      make_policy=make_policy, loss_fn=loss_fn)
    return dagger(
        start.policy, start.demos, relabeler, rounds=rounds, rollout_episodes=rollout_episodes, epochs=epochs,
        relabel_demos=relabel_demos, seed=seed, eval_episodes=eval_episodes, eval_seed=eval_seed, progress=progress,
        loss_fn=loss_fn,
    )
