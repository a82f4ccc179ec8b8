"""The experts and their demonstrations: survival, commitment, windowing, multimodality."""

import numpy as np
import pytest

import flappy as fb
from flappy.data import run_expert
from flappy.expert import LOWER, UPPER, commit_mask


@pytest.mark.parametrize("difficulty", ["easy", "hard"])
def test_expert_survives_1000_steps_in_at_least_99_of_100_episodes(difficulty):
    episodes = run_expert(fb.Expert(difficulty, seed=0), 100, seed=0)
    assert sum(e.length == fb.MAX_STEPS for e in episodes) >= 99


def test_deterministic_expert_survives_and_always_takes_the_upper_gap():
    episodes = run_expert(fb.DeterministicExpert("hard"), 30, seed=0)
    assert all(e.length == fb.MAX_STEPS for e in episodes)
    chosen = np.concatenate([e.commitment for e in episodes])
    assert (chosen == UPPER).any() and not (chosen == LOWER).any()


def test_stochastic_expert_commits_to_both_gaps_about_equally():
    episodes = run_expert(fb.Expert("hard", seed=0), 40, seed=0)
    choices = []
    for e in episodes:  # one choice per pipe: where the commitment starts
        c = e.commitment.astype(int)
        starts = np.flatnonzero((c[1:] >= 0) & (c[:-1] < 0)) + 1
        choices.extend(c[starts])
    choices = np.array(choices)
    assert len(choices) > 150
    assert 0.4 < (choices == UPPER).mean() < 0.6


def test_single_observation_and_batched_forms_agree():
    env = fb.FlappyBirdEnv("hard")
    single = fb.DeterministicExpert("hard")
    batched = fb.DeterministicExpert("hard")
    batched.reset(num_envs=1)
    obs, _ = env.reset(seed=3)
    for _ in range(500):
        a = single.act(obs)
        assert a == batched.act_batch(obs[None])[0]
        obs, *_ = env.step(a)


def test_expert_rejects_the_wrong_shapes():
    expert = fb.Expert("easy")
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        expert.act(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        expert.act_batch(np.zeros(4))
    with pytest.raises(ValueError, match="difficulty"):
        fb.Expert("impossible")


def test_window_chunks_keeps_only_full_windows():
    actions = np.arange(25, dtype=np.float32)
    chunks = fb.window_chunks(actions, 20)
    assert chunks.shape == (6, 20) and chunks.dtype == np.float32
    np.testing.assert_array_equal(chunks[0], np.arange(20))
    np.testing.assert_array_equal(chunks[-1], np.arange(5, 25))
    assert fb.window_chunks(actions[:10], 20).shape == (0, 20)
    with pytest.raises(ValueError, match=r"\(T,\)"):
        fb.window_chunks(np.zeros((3, 4)))


def test_demos_have_the_documented_shapes_and_pair_up_with_the_episodes():
    demos = fb.collect_demos("easy", episodes=3, seed=0)
    assert demos.states.shape == (3 * 981, 4) and demos.states.dtype == np.float32
    assert demos.actions.shape == (3 * 981, fb.ACTION_CHUNK) and demos.actions.dtype == np.float32
    np.testing.assert_array_equal(np.bincount(demos.episode_ids), [981] * 3)
    for row in [0, 500, 2000, len(demos) - 1]:
        episode = demos.episodes[demos.episode_ids[row]]
        t = demos.steps[row]
        np.testing.assert_array_equal(demos.states[row], episode.obs[t])
        np.testing.assert_array_equal(demos.actions[row], episode.actions[t : t + 20])
    first = demos.episodes[0]
    assert first.obs.shape == (1001, 4) and first.bird_y.shape == (1001,) and first.gaps.shape[1] == 2


@pytest.mark.slow  # 4 s: collects the demos twice (measured with --durations on a busy 2-core machine)
def test_demos_are_deterministic_per_seed():
    a, b = fb.collect_demos("hard", 4, seed=5), fb.collect_demos("hard", 4, seed=5)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.actions, b.actions)
    c = fb.collect_demos("hard", 4, seed=6)
    assert not np.array_equal(a.actions[:100], c.actions[:100])


@pytest.mark.slow  # 6 s: hundreds of expert episodes (measured with --durations on a busy 2-core machine)
def test_the_multimodality_is_in_the_hard_demos():
    """At double-gap states just inside the commit distance, chunks end near either gap."""
    demos = fb.collect_demos("hard", episodes=100, seed=0)
    mask = commit_mask(demos.states)
    end = demos.actions[mask, -1]
    gap1, gap2 = demos.states[mask, 1], demos.states[mask, 2]
    near1 = np.abs(end - gap1) < 0.05
    near2 = np.abs(end - gap2) < 0.05
    assert mask.sum() > 1000
    assert 0.35 < near1.mean() < 0.65 and 0.35 < near2.mean() < 0.65
    assert (near1 | near2).mean() > 0.95  # almost nothing in between
    easy = fb.collect_demos("easy", episodes=5, seed=0)
    assert not commit_mask(easy.states).any()


@pytest.mark.parametrize("difficulty", ["easy", "hard"])
def test_the_moving_average_starts_at_the_first_raw_target_not_at_the_bird(difficulty):
    env, expert = fb.FlappyBirdEnv(difficulty), fb.Expert(difficulty, seed=0)
    obs, _ = env.reset(seed=1)
    first = expert.act(obs)
    raw = obs[1] if difficulty == "easy" else (obs[1] + obs[2]) / 2  # far from pipe 0: a double's midpoint
    assert first == float(raw) and first != float(obs[3])
    obs, *_ = env.step(first)
    assert expert.act(obs) == first  # same raw target: the average stays on it from the start


@pytest.mark.parametrize("chunk", [0, -1, 2.5, "3"])
def test_window_chunks_names_a_chunk_that_is_not_a_positive_integer(chunk):
    with pytest.raises(ValueError, match=f"chunk must be a positive integer, got {chunk!r}"):
        fb.window_chunks(np.arange(30.0), chunk=chunk)
