"""DAgger: roll the policy out, ask the expert what it should have done, retrain.

Introduced in notebook 07. BC learns only the states the expert visited; DAgger
adds the states the *policy* visits, each labelled with the chunk the expert
would fly from there, and retrains on everything collected so far. Every state
of the dataset, the demonstrations' own included, carries the relabeller's
label: one teacher for the whole dataset.

DAgger fixes distribution shift, not multimodality. With the stochastic
:class:`~flappy.expert.Expert` as relabeller, the states in front of a double
gap are labelled half "up" and half "down", MSE averages them into the wall
again and DAgger stays trapped. With :class:`~flappy.expert.DeterministicExpert`
every state gets one answer (the upper gap), so the data becomes unimodal and
the trap disappears: the fix comes from the relabeller, not from DAgger.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from torch import nn

from flappy import arguments
from flappy import physics as ph
from flappy.chunking import ACTION_CHUNK
from flappy.data import Demos
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult, evaluate
from flappy.expert import DeterministicExpert, Expert
from flappy.grading import grading_size
from flappy.losses import mse_loss
from flappy.rollout import Episode
from flappy.train import DEFAULT_LR, History, LossFn, train

RELABELERS = ("deterministic", "stochastic")
ROLLOUT_SEED = 2000  # DAgger's own rollouts are seeded 2000, 2001, ...: never the evaluation's 1000 + i

# Measured on the course's task from the BC recipe, training seeds 0-4 (`python -m flappy dagger --env hard
# --relabeler deterministic --seeds 0-4`): relabelling every state, the demos' included, the deterministic
# relabeller ends at 985-1000 on every seed and the stochastic one at 252 (the wall of pipe 0) on every seed.
# Keeping the demos' own coin-flip labels instead (relabel_demos=False) leaves two teachers in one dataset:
# the rounds swing and end anywhere from 263 to 943 (notebook 07 shows both).
DAGGER_ROUNDS = 4
DAGGER_ROLLOUT_EPISODES = 10
DAGGER_EPOCHS = 5
DAGGER_BATCH_SIZE = 256


def make_relabeler(relabeler: str | Expert, difficulty: str, seed: int = 0) -> Expert:
    """The expert that labels visited states: ``"deterministic"``, ``"stochastic"`` or an Expert."""
    if isinstance(relabeler, Expert):
        if relabeler.difficulty != difficulty:
            raise ValueError(f"the relabeler is for {relabeler.difficulty!r}, not {difficulty!r}")
        return relabeler
    if relabeler == "deterministic":
        return DeterministicExpert(difficulty)
    if relabeler == "stochastic":
        return Expert(difficulty, seed=seed)
    raise ValueError(
        f"relabeler must be 'deterministic' (always the upper gap), 'stochastic' (a coin flip per "
        f"state, the control) or an Expert, got {relabeler!r}"
    )


def expert_chunks(expert: Expert, episodes: list[Episode], chunk: int = ACTION_CHUNK) -> Demos:
    """Label every state the episodes visited with the chunk the expert would fly from there.

    The expert's raw target depends only on the pipes and the step (through the
    observation's ``dist_to_pipe``, ``gap1_y``, ``gap2_y``), and its action is an
    exponential moving average of that target. So the chunk from step ``t``
    needs no simulation of the bird: feed a fresh expert, for
    ``k = 0 .. chunk - 1``, the observation of the pipes at step ``t + k``
    (``physics.observe`` on the episode's gaps), with its moving average
    starting from the target executed at ``t - 1`` (at ``t = 0`` from its
    first raw target, as the expert itself starts). That start is the expert's
    own memory when it flies: relabelling an expert's episode gives back its
    chunks exactly. Starting every label afresh instead would teach the policy
    the first steps of a fresh expert at every query, not what the expert flies.

    All visited states of all episodes are labelled in one batch, each by its
    own fresh copy of the expert (its own coin flip, for the stochastic expert).

    Args:
        expert: the relabeller; it is reset (its memory is per state).
        episodes: recorded rollouts (``evaluate(..., record=True).episodes``).
        chunk: chunk length (20).

    Returns:
        :class:`~flappy.data.Demos` with ``states (N, 4)`` the visited
        observations and ``actions (N, chunk)`` the expert's chunks,
        ``N = sum of the episode lengths``.
    """
    if not episodes:
        raise ValueError("no episodes to relabel: pass the recorded episodes of at least one rollout")
    future_obs, starts, ids, steps = [], [], [], []
    for i, episode in enumerate(episodes):
        t = np.arange(episode.length)  # (T,)
        y = episode.bird_y[: episode.length]  # (T,) px
        starts.append(np.concatenate([[np.nan], episode.actions[:-1]]))  # (T,) NaN: starts at its first raw target
        gaps = np.broadcast_to(episode.gaps, (episode.length, *episode.gaps.shape))  # (T, P, 2)
        future_obs.append(np.stack([ph.observe(y, gaps, t + k) for k in range(chunk)], axis=1))  # (T, chunk, 4)
        ids.append(np.full(episode.length, i, dtype=np.int64))
        steps.append(t)
    obs = np.concatenate(future_obs)  # (N, chunk, 4)
    expert.reset(num_envs=len(obs))
    expert.smoothed[:] = np.concatenate(starts)
    actions = np.stack([expert.act_batch(obs[:, k]) for k in range(chunk)], axis=1)  # (N, chunk)
    return Demos(
        states=obs[:, 0].astype(np.float32),
        actions=actions.astype(np.float32),
        episode_ids=np.concatenate(ids),
        steps=np.concatenate(steps),
        episodes=list(episodes),
        difficulty=expert.difficulty,
    )


def aggregate(old: Demos, new: Demos) -> Demos:
    """``old`` and ``new`` in one dataset; the new episode ids continue after the old ones."""
    if old.difficulty != new.difficulty:
        raise ValueError(f"cannot aggregate {old.difficulty!r} demos with {new.difficulty!r} ones")
    return Demos(
        states=np.concatenate([old.states, new.states]),
        actions=np.concatenate([old.actions, new.actions]),
        episode_ids=np.concatenate([old.episode_ids, new.episode_ids + len(old.episodes)]),
        steps=np.concatenate([old.steps, new.steps]),
        episodes=old.episodes + new.episodes,
        difficulty=old.difficulty,
    )


@dataclass
class DaggerResult:
    """What :func:`dagger` did.

    Attributes:
        policy: the policy after the last round.
        results: the evaluation after each round; ``results[0]`` is the starting
            BC policy, ``results[k]`` the policy after ``k`` rounds.
        demos: the aggregated dataset of the last round.
        histories: the training history of each round (``histories[k - 1]`` for round ``k``).
        relabeler: ``"deterministic"``, ``"stochastic"`` or the relabeller's repr.
    """

    policy: nn.Module
    results: list[EvalResult]
    demos: Demos
    histories: list[History] = field(default_factory=list)
    relabeler: str = ""

    @property
    def means(self) -> list[float]:
        """Mean episode length after each round (round 0 is BC)."""
        return [r.mean for r in self.results]

    @property
    def result(self) -> EvalResult:
        """The evaluation of the final policy."""
        return self.results[-1]

    @property
    def history(self) -> History:
        """The training history of the last round."""
        return self.histories[-1]

    def __repr__(self) -> str:
        curve = " -> ".join(f"{m:.0f}" for m in self.means)
        return f"DaggerResult({self.relabeler}, {len(self.results) - 1} rounds, mean length {curve})"


def check_dagger_arguments(relabeler: object, rounds: int, rollout_episodes: int, epochs: int, batch_size: int,
                           lr: float, seed: int, eval_episodes: int, eval_seed: int) -> None:
    """:func:`dagger`'s arguments, each by its own name, before any rollout or training."""
    if not isinstance(relabeler, Expert) and relabeler not in RELABELERS:
        make_relabeler(relabeler, "easy")  # its message names the allowed values
    rounds = arguments.positive_int("rounds", rounds)
    rollout_episodes = arguments.positive_int("rollout_episodes", rollout_episodes)
    arguments.positive_int("epochs", epochs)
    arguments.positive_int("batch_size", batch_size)
    arguments.positive_float("lr", lr)
    arguments.seed("seed", seed, room=rounds)  # round k trains with seed + k
    arguments.seed("eval_seed", eval_seed, room=arguments.positive_int("eval_episodes", eval_episodes) - 1)
    if ROLLOUT_SEED + rounds * rollout_episodes - 1 > arguments.MAX_SEED:
        raise ValueError(f"rounds * rollout_episodes must leave the rollout seeds below 2**32, got {rounds} * "
                         f"{rollout_episodes}")


def dagger(
    policy: nn.Module,
    demos: Demos,
    relabeler: str | Expert = "deterministic",
    rounds: int = DAGGER_ROUNDS,
    rollout_episodes: int = DAGGER_ROLLOUT_EPISODES,
    epochs: int = DAGGER_EPOCHS,
    batch_size: int = DAGGER_BATCH_SIZE,
    lr: float = DEFAULT_LR,
    reinit: bool = False,
    relabel_demos: bool = True,
    seed: int = 0,
    eval_episodes: int = EVAL_EPISODES,
    eval_seed: int = EVAL_SEED,
    progress: bool = False,
    loss_fn: LossFn = mse_loss,
) -> DaggerResult:
    """DAgger from a trained policy: roll out, relabel, aggregate, retrain, ``rounds`` times.

    Round 0 is ``policy`` as given, evaluated. With ``relabel_demos`` the
    demos' states are first labelled by the relabeller. Round ``k = 1 .. rounds``: run
    the current policy for ``rollout_episodes`` episodes (seeded
    ``ROLLOUT_SEED + (k - 1) * rollout_episodes + i``), label every visited
    state with the relabeller's chunk (:func:`expert_chunks`), add them to the
    dataset, retrain with MSE, evaluate.

    Args:
        policy: the trained BC policy to start from (copied, never changed).
        demos: the data it learned from; their ``difficulty`` is DAgger's.
        relabeler: ``"deterministic"`` (:class:`DeterministicExpert`, always the
            upper gap), ``"stochastic"`` (:class:`Expert`, a coin flip: the
            control that stays trapped) or an Expert instance.
        rounds: relabelling rounds (>= 1).
        rollout_episodes: policy episodes rolled out and relabelled per round.
        epochs, batch_size, lr: training of each round on the aggregated data.
        reinit: retrain from scratch each round; ``False`` fine-tunes the last
            round's policy.
        relabel_demos: label the demos' states with the relabeller too, before
            round 1, so that one teacher labels the whole dataset; ``False``
            keeps the demonstrator's own labels beside the relabeller's (a control).
        seed: seeds each round's training (``seed + k``) and the stochastic relabeller.
        eval_episodes, eval_seed: the evaluation after each round.
        progress: show training progress bars.
        loss_fn: the loss of each round's training (notebook 07 passes the student's ``mse_loss``).

    Returns:
        :class:`DaggerResult` with the final policy and ``rounds + 1`` evaluations.
    """
    if not isinstance(demos, Demos):
        raise ValueError(f"demos must be the Demos the policy learned from, got {type(demos).__name__}")
    difficulty = demos.difficulty
    check_dagger_arguments(relabeler, rounds, rollout_episodes, epochs, batch_size, lr, seed, eval_episodes, eval_seed)
    arguments.policy_module("policy", policy)
    rounds, rollout_episodes = grading_size("rounds", rounds), grading_size("rollout_episodes", rollout_episodes)
    expert = make_relabeler(relabeler, difficulty, seed)
    policy = copy.deepcopy(policy)
    if relabel_demos:
        demos = expert_chunks(expert, demos.episodes)
    results, histories = [evaluate(policy, difficulty, episodes=eval_episodes, seed=eval_seed)], []
    for k in range(1, rounds + 1):
        rollout_seed = ROLLOUT_SEED + (k - 1) * rollout_episodes
        visited = evaluate(policy, difficulty, episodes=rollout_episodes, seed=rollout_seed, record=True)
        demos = aggregate(demos, expert_chunks(expert, visited.episodes))
        histories.append(train(policy, loss_fn, demos, epochs=epochs, batch_size=batch_size, lr=lr, seed=seed + k,
                               progress=progress, reinit=reinit))
        results.append(evaluate(policy, difficulty, episodes=eval_episodes, seed=eval_seed))
    name = relabeler if isinstance(relabeler, str) else repr(relabeler)
    return DaggerResult(policy=policy, results=results, demos=demos, histories=histories, relabeler=name)
