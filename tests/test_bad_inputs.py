"""One clear error per bad input, naming the argument and what is allowed, before any work; state as copies."""

from __future__ import annotations

import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch

import flappy as fb
from flappy import files
from flappy.recipes import bc_recipe, dagger_recipe


@pytest.fixture(scope="module")
def demos():
    return fb.collect_demos("easy", episodes=1, seed=0)


@pytest.mark.parametrize("action", ["abc", "0.5", True, np.True_, 0.5 + 1j, {"a": 1}, None, np.nan, [np.inf]])
def test_the_env_refuses_actions_that_are_not_real_numbers(action):
    env = fb.FlappyBirdEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be (a real number in \[0, 1\]|finite)"):
        env.step(action)


def test_a_tensor_with_a_gradient_is_a_valid_action():
    env = fb.FlappyBirdEnv()
    env.reset(seed=0)
    env.step(torch.tensor([0.5], requires_grad=True))


def test_render_follows_gymnasiums_conventions():
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        fb.FlappyBirdEnv(render_mode="rgb_array").render()
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        fb.FlappyBirdVectorEnv(2, render_mode="rgb_array").render()
    with pytest.raises(gym.error.ResetNeeded):
        fb.FlappyBirdEnv().step(0.5)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert fb.FlappyBirdVectorEnv(2).render() is None


def test_gym_make_has_one_step_cap():
    env = gym.make(fb.ENV_ID, max_episode_steps=1500)
    env.reset(seed=0)
    expert = fb.DeterministicExpert("easy")
    obs, t, done = env.reset(seed=0)[0], 0, False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        while not done:
            obs, _, terminated, truncated, _ = env.step(expert.act(obs))
            t, done = t + 1, terminated or truncated
    assert t == 1500 and truncated and not terminated
    env = gym.make(fb.ENV_ID)
    assert env.spec.max_episode_steps == 1000


def test_the_env_hands_out_copies_of_its_state():
    env = fb.FlappyBirdEnv("hard")
    env.reset(seed=0)
    env.gaps[:] = 0
    assert not np.all(np.nan_to_num(env.gaps) == 0)
    venv = fb.FlappyBirdVectorEnv(2)
    venv.reset(seed=0)
    venv.gaps[:] = 0
    assert not np.all(np.nan_to_num(venv.gaps) == 0)


@pytest.mark.parametrize("seed", [{"a": 1}, "7", -1, 2**32 - 1])
def test_the_vector_env_refuses_bad_seeds(seed):
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32"):
        fb.FlappyBirdVectorEnv(2).reset(seed=seed)


@pytest.mark.parametrize("seed", [-1, "abc", 1.5, True])
def test_expert_and_demos_refuse_bad_seeds(seed):
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32\)"):
        fb.Expert("hard", seed=seed)
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32\)"):
        fb.collect_demos("hard", episodes=1, seed=seed)


@pytest.mark.parametrize("episodes", [0, True, 1.5])
def test_collect_demos_refuses_bad_episode_counts(episodes):
    with pytest.raises(ValueError, match="episodes must be a positive integer"):
        fb.collect_demos("easy", episodes=episodes)


def test_reusing_an_expert_gives_the_same_demos():
    expert = fb.Expert("hard", seed=3)
    a = fb.collect_demos("hard", episodes=2, seed=0, expert=expert)
    b = fb.collect_demos("hard", episodes=2, seed=0, expert=expert)
    np.testing.assert_array_equal(a.actions, b.actions)


def test_the_expert_refuses_nan_observations():
    expert = fb.Expert("easy")
    with pytest.raises(ValueError, match="finite real numbers"):
        expert.act(np.array([0.5, np.nan, 0.5, 0.5]))


def test_train_refuses_what_is_not_demos_or_a_float32_policy(demos):
    with pytest.raises(ValueError, match="demos must be the Demos"):
        fb.train(fb.BCPolicy(), fb.mse_loss, None)
    with pytest.raises(ValueError, match=r"policy has torch.float64 parameters.*policy.float\(\)"):
        fb.train(fb.BCPolicy().double(), fb.mse_loss, demos, epochs=1, progress=False)
    with pytest.raises(ValueError, match=r"policy has torch.float64 parameters"):
        fb.evaluate(fb.BCPolicy().double(), "easy", episodes=1)


def test_a_loss_that_turns_nan_leaves_the_callers_weights_as_they_were(demos):
    policy = fb.BCPolicy()
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    calls = []

    def blows_up(policy, s, a):
        calls.append(1)
        loss = fb.mse_loss(policy, s, a)
        return loss * float("nan") if len(calls) == 3 else loss

    with pytest.raises(FloatingPointError, match="epoch 1, step 3.*weights from before the call"):
        fb.train(policy, blows_up, demos, epochs=2, reinit=False, progress=False)
    for key, value in policy.state_dict().items():
        torch.testing.assert_close(value, before[key], rtol=0, atol=0)


def test_losses_refuse_the_wrong_inputs(demos):
    with pytest.raises(ValueError, match="mse_loss takes torch tensors"):
        fb.mse_loss(fb.BCPolicy(), demos.states[:4], demos.actions[:4])
    with pytest.raises(ValueError, match="flow_matching_loss trains a FlowMatchingPolicy"):
        fb.flow_matching_loss(fb.BCPolicy(), torch.rand(4, 4), torch.rand(4, 20))


@pytest.mark.parametrize("steps", [2.5, "3", 0, True])
def test_flow_policy_steps_are_positive_integers(steps):
    with pytest.raises(ValueError, match="steps must be a positive integer"):
        fb.FlowMatchingPolicy(steps=steps)


@pytest.mark.parametrize("kwargs, words", [
    ({"demo_episodes": 0}, "demo_episodes must be a positive integer"),
    ({"epochs": 0}, "epochs must be a positive integer"),
    ({"eval_episodes": 0}, "eval_episodes must be a positive integer"),
    ({"make_policy": fb.BCPolicy()}, "make_policy must make a new policy"),
    ({"seed": 2**32 - 1}, r"seed must be an integer in \[0, 2\*\*32 - 9\)"),
])
def test_the_bc_recipe_names_each_argument(kwargs, words):
    with pytest.raises(ValueError, match=words):
        bc_recipe("easy", **kwargs)


@pytest.mark.parametrize("kwargs, words", [
    ({"eval_episodes": 0}, "eval_episodes must be a positive integer"),
    ({"epochs": 0}, "epochs must be a positive integer"),
    ({"lr": -1}, "lr must be a finite number > 0"),
    ({"seed": 2**32 - 2}, r"seed must be an integer in \[0, 2\*\*32 - \d\)"),
    ({"relabeler": "oracle"}, "relabeler must be 'deterministic'"),
])
def test_dagger_checks_everything_before_any_rollout(demos, monkeypatch, kwargs, words):
    monkeypatch.setattr(sys.modules["flappy.dagger"], "evaluate", lambda *a, **k: pytest.fail("rolled out first"))
    with pytest.raises(ValueError, match=words):
        fb.dagger(fb.BCPolicy(), demos, **kwargs)
    monkeypatch.setattr("flappy.recipes.collect_demos", lambda *a, **k: pytest.fail("worked before checking"))
    if "lr" not in kwargs:
        with pytest.raises(ValueError, match=words):
            dagger_recipe("easy", **kwargs)


def test_atomic_writes_leave_the_old_file_when_interrupted(tmp_path, monkeypatch):
    target = tmp_path / "result.json"
    target.write_text("old")

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(files.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        files.write_text(target, "new")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["result.json"]


def test_a_pair_lands_together_or_not_at_all(tmp_path, monkeypatch):
    a, b = tmp_path / "a.json", tmp_path / "a.txt"
    a.write_text("old a")
    real, calls = files.os.replace, []

    def second_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(dst))
        real(src, dst)

    monkeypatch.setattr(files.os, "replace", second_fails)
    with pytest.raises(OSError):
        files.write_together({a: b"new a", b: b"new b"})
    monkeypatch.setattr(files.os, "replace", real)
    assert a.read_text() == "old a" and not b.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_importing_figures_leaves_the_callers_backend():
    import matplotlib

    before = matplotlib.get_backend()
    import flappy.figures  # noqa: F401

    assert matplotlib.get_backend() == before


@pytest.mark.parametrize("seeds", [[1.9, 2], [True, 1], (1, None), np.array([1.5, 2.5])])
def test_a_rollout_refuses_seeds_that_are_no_seeds(seeds):
    """A list of seeds is checked seed by seed, not rounded: 1.9 is not episode 1's seed."""
    from flappy.rollout import rollout

    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32\)"):
        rollout(fb.Expert("easy"), "easy", 2, seeds)
