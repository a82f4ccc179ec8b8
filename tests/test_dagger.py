"""DAgger: relabelling visited states, aggregation, the loop, and its two outcomes on hard mode."""

import json

import numpy as np
import pytest
from trained_once import in_the_group

import flappy as fb
from flappy import figures
from flappy.cli import build_parser
from flappy.cli import main as cli_main
from flappy.dagger import (
    DAGGER_EPOCHS,
    DAGGER_ROLLOUT_EPISODES,
    DAGGER_ROUNDS,
    ROLLOUT_SEED,
    aggregate,
    expert_chunks,
    make_relabeler,
)
from flappy.recipes import dagger_recipe


def rows_of(demos: fb.Demos, episode: int, count: int) -> np.ndarray:
    return np.flatnonzero(demos.episode_ids == episode)[:count]


@pytest.mark.parametrize("expert", [fb.DeterministicExpert("hard"), fb.Expert("easy", seed=3)])
def test_relabelling_an_experts_own_episodes_gives_back_its_chunks(expert):
    demos = fb.collect_demos(expert.difficulty, episodes=3, seed=0, expert=expert)
    labels = expert_chunks(fb.DeterministicExpert(expert.difficulty), demos.episodes)
    assert len(labels) == sum(e.length for e in demos.episodes)  # every visited state, not only full windows
    for i in range(3):
        ours, theirs = rows_of(labels, i, 10**6), np.flatnonzero(demos.episode_ids == i)
        ours = ours[: len(theirs)]
        np.testing.assert_array_equal(labels.states[ours], demos.states[theirs])
        np.testing.assert_allclose(labels.actions[ours], demos.actions[theirs], atol=1e-6)
        np.testing.assert_array_equal(labels.steps[ours], demos.steps[theirs])


def test_the_relabellers_disagree_exactly_where_the_expert_splits():
    visited = fb.collect_demos("hard", episodes=4, seed=0).episodes
    deterministic = expert_chunks(make_relabeler("deterministic", "hard"), visited)
    stochastic = expert_chunks(make_relabeler("stochastic", "hard", seed=0), visited)
    at = fb.expert.commit_mask(deterministic.states)
    states, end = deterministic.states[at], deterministic.actions[at, -1]
    assert np.all(np.abs(end - states[:, 1]) < np.abs(end - states[:, 2]))  # always towards the upper gap
    end = stochastic.actions[at, -1]
    upper = np.abs(end - states[:, 1]) < np.abs(end - states[:, 2])
    assert 0.3 < upper.mean() < 0.7  # a coin flip per visited state
    far = ~fb.expert.commit_mask(deterministic.states, window=0.3)  # long before any double pipe
    far &= deterministic.states[:, 0] > 0.5
    np.testing.assert_allclose(deterministic.actions[far], stochastic.actions[far])


def test_aggregate_keeps_everything_and_renumbers_the_new_episodes():
    old = fb.collect_demos("easy", episodes=2, seed=0)
    new = expert_chunks(fb.DeterministicExpert("easy"), fb.collect_demos("easy", episodes=1, seed=9).episodes)
    both = aggregate(old, new)
    assert len(both) == len(old) + len(new) and len(both.episodes) == 3
    assert set(np.unique(both.episode_ids)) == {0, 1, 2}
    with pytest.raises(ValueError, match="cannot aggregate 'easy' demos with 'hard'"):
        aggregate(old, fb.collect_demos("hard", episodes=1, seed=0))


@pytest.fixture(scope="module")
def bc_start():
    return fb.recipes.bc_recipe("hard", seed=0, epochs=2, eval_episodes=None)


def test_a_small_dagger_runs_and_leaves_the_given_policy_alone(bc_start):
    before = [p.detach().clone() for p in bc_start.policy.parameters()]
    run = fb.dagger(bc_start.policy, bc_start.demos, "deterministic", rounds=2, rollout_episodes=2, epochs=1,
                    eval_episodes=3)
    assert len(run.results) == 3 and len(run.histories) == 2
    assert run.result is run.results[-1] and run.history is run.histories[-1]
    assert all(len(r.lengths) == 3 for r in run.results)
    assert len(run.demos) > len(bc_start.demos)
    assert run.policy is not bc_start.policy
    for p, q in zip(before, bc_start.policy.parameters()):
        assert (p == q).all()
    assert "2 rounds" in repr(run) and len(run.means) == 3


def test_dagger_is_reproducible(bc_start):
    runs = [fb.dagger(bc_start.policy, bc_start.demos, "stochastic", rounds=1, rollout_episodes=2, epochs=1,
                      eval_episodes=3) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].demos.actions, runs[1].demos.actions)
    np.testing.assert_array_equal(runs[0].result.lengths, runs[1].result.lengths)


@pytest.mark.parametrize("kwargs, match", [
    ({"relabeler": "oracle"}, "relabeler must be 'deterministic'.*got 'oracle'"),
    ({"relabeler": fb.DeterministicExpert("easy")}, "relabeler is for 'easy', not 'hard'"),
    ({"rounds": 0}, "rounds must be a positive integer"),
    ({"rounds": 1.5}, "rounds must be a positive integer"),
    ({"rollout_episodes": 0}, "rollout_episodes must be a positive integer"),
])
def test_dagger_rejects_bad_arguments_before_doing_any_work(bc_start, kwargs, match):
    with pytest.raises(ValueError, match=match):
        fb.dagger(bc_start.policy, bc_start.demos, **kwargs)


def test_dagger_needs_the_demos_the_policy_learned_from(bc_start):
    with pytest.raises(ValueError, match="demos must be the Demos"):
        fb.dagger(bc_start.policy, "hard")


def test_relabelling_nothing_is_an_error():
    with pytest.raises(ValueError, match="no episodes to relabel"):
        expert_chunks(fb.DeterministicExpert("hard"), [])


def test_rollouts_never_use_the_evaluation_seeds():
    last = ROLLOUT_SEED + DAGGER_ROUNDS * DAGGER_ROLLOUT_EPISODES
    assert ROLLOUT_SEED > 1000 + 50 and last > ROLLOUT_SEED


def test_command_line_defaults_are_the_recipe(capsys):
    args = build_parser().parse_args(["dagger", "--env", "hard"])
    assert (args.relabeler, args.rounds, args.rollout_episodes, args.epochs) == (
        "deterministic", DAGGER_ROUNDS, DAGGER_ROLLOUT_EPISODES, DAGGER_EPOCHS)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["dagger", "--env", "hard", "--relabeler", "oracle"])
    assert "invalid choice: 'oracle'" in capsys.readouterr().err


@pytest.mark.slow  # 3 s: DAgger through the command line (measured with --durations on a busy 2-core machine)
def test_command_line_prints_json_with_the_rounds(tmp_path, capsys):
    code = cli_main(["dagger", "--env", "easy", "--relabeler", "stochastic", "--rounds", "1", "--episodes", "1",
                     "--rollout-episodes", "1", "--epochs", "1", "--eval-episodes", "2", "--json",
                     "--results-dir", str(tmp_path)])
    assert code == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed["method"] == "dagger" and printed["relabeler"] == "stochastic" and printed["rounds"] == 1
    (row,) = printed["per_seed"]
    assert len(row["round_means"]) == 2 and len(row["lengths"]) == 2
    (written,) = tmp_path.glob("dagger-stochastic_easy_seed0_*.json")
    assert json.loads(written.read_text()) == printed
    assert "mean per round" in written.with_suffix(".txt").read_text()


# The recipe: each run is a few seconds per round.


@pytest.mark.slow
@in_the_group
def test_dagger_with_the_deterministic_relabeller_escapes_the_trap():
    run = dagger_recipe("hard", relabeler="deterministic")
    _, bc, _ = figures.runs()  # bc_recipe("hard", seed=0, record=True), trained once (tests/trained_once.py)
    _, shared, _ = figures.escape_runs()  # what the figures and the other tests of the group take for the recipe
    for ours, theirs in zip(run.results, shared.results, strict=True):
        np.testing.assert_array_equal(ours.lengths, theirs.lengths)
    np.testing.assert_array_equal(run.results[0].lengths, bc.result.lengths)  # round 0 is the BC recipe
    assert run.results[0].mean <= 500
    assert run.result.mean >= 800, run


@pytest.mark.slow
def test_dagger_with_the_stochastic_relabeller_stays_trapped(tmp_path, capsys):
    code = cli_main(["dagger", "--env", "hard", "--relabeler", "stochastic", "--json", "--results-dir",
                     str(tmp_path)])
    assert code == 0
    (row,) = json.loads(capsys.readouterr().out.splitlines()[-1])["per_seed"]
    assert len(row["round_means"]) == DAGGER_ROUNDS + 1
    assert row["mean"] <= 400, row["round_means"]
    assert row["crash_causes"]["between_gaps"] == 50, "the pure trap: every episode in the wall"
