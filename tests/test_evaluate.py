"""evaluate: chunked receding-horizon rollouts of every episode in lockstep, checked at every query."""

import json

import numpy as np
import pytest
from torch import nn
from tutorial import evaluate_one_at_a_time

import flappy as fb
from flappy.physics import CRASH_CAUSES


@pytest.fixture(scope="module")
def hard_run():
    """A hard-mode BC policy trained briefly: its episodes reach the first pipes, and it trains in a second."""
    return fb.recipes.bc_recipe("hard", seed=0, epochs=3, eval_episodes=None)


def test_batched_evaluation_equals_one_episode_at_a_time(hard_run):
    result = fb.evaluate(hard_run.policy, "hard", episodes=12, seed=1000)
    lengths, causes = evaluate_one_at_a_time(hard_run.policy, "hard", 12, 1000)
    np.testing.assert_array_equal(result.lengths, lengths)
    assert result.crash_causes == {cause: causes.count(cause) for cause in CRASH_CAUSES}


def test_eval_result_summarises_and_records(hard_run):
    result = fb.evaluate(hard_run.policy, "hard", episodes=6, seed=1000, record=True)
    assert result.mean == pytest.approx(result.lengths.mean()) and result.std == pytest.approx(result.lengths.std())
    assert set(result.crash_causes) == set(CRASH_CAUSES)
    assert sum(result.crash_causes.values()) + round(result.success_rate * 6) == 6
    episode = result.episodes[0]
    assert episode.length == result.lengths[0]
    assert episode.chunks.shape == (len(episode.chunk_steps), 20)
    np.testing.assert_array_equal(episode.chunk_steps, np.arange(0, episode.length, 10))
    np.testing.assert_allclose(episode.actions[:10], episode.chunks[0, :10])  # the first 10 were executed
    assert set(json.loads(json.dumps(result.as_dict()))) >= {"mean", "std", "lengths", "success_rate", "crash_causes"}


def test_the_expert_is_scored_under_the_same_protocol_by_evaluate_expert():
    result = fb.evaluate_expert(fb.Expert("easy", seed=0), episodes=10)
    assert result.difficulty == "easy" and result.mean == 1000 and result.success_rate == 1.0


def test_evaluate_sends_an_expert_to_evaluate_expert():
    with pytest.raises(ValueError, match="evaluate_expert"):
        fb.evaluate(fb.Expert("hard", seed=0), "hard")


@pytest.mark.parametrize("policy, match", [
    (lambda s: np.full((len(s), 1), 0.5), r"returned shape \(50, 1\), expected \(50, 20\)"),
    (lambda s: np.full((len(s), 20), 1.5), r"\[1.500, 1.500\].*must lie in \[0, 1\]"),
    (lambda s: np.full((len(s), 20), np.nan), "NaN or infinite"),
    (nn.Linear(4, 20), r"must lie in \[0, 1\]"),
    (fb.BCPolicy, r"not the class: BCPolicy\(\)"),
    ("policy", "torch module or a callable"),
])
def test_evaluate_reports_a_broken_policy(policy, match):
    with pytest.raises(ValueError, match=match):
        fb.evaluate(policy, "easy", episodes=50)


@pytest.mark.parametrize("kwargs, match", [
    ({"difficulty": "medium"}, "difficulty must be 'easy' or 'hard', got 'medium'"),
    ({"execute": 30}, "execute must be at most chunk"),
    ({"execute": 2.5}, "execute must be a positive integer, got 2.5"),
    ({"episodes": 0}, "episodes must be a positive integer"),
    ({"max_steps": 0}, "max_steps must be a positive integer, got 0"),
    ({"max_steps": -5}, "max_steps must be a positive integer, got -5"),
    ({"seed": -1}, r"seed must be an integer in \[0, 2\*\*32\)"),
])
def test_evaluate_names_the_bad_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fb.evaluate(fb.BCPolicy(), **{"difficulty": "easy", **kwargs})
