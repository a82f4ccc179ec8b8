"""Flow matching: the path, the loss, seeded sampling, and the fix on hard mode."""

import json

import numpy as np
import pytest
import torch
from trained_once import in_the_group

import flappy as fb
from flappy import figures
from flappy.checks import check_flow_pair
from flappy.cli import build_parser
from flappy.cli import main as cli_main
from flappy.flow import ACTION_SCALE, SAMPLE_STEPS, flow_pair, time_features
from flappy.recipes import FLOW_DEMO_EPISODES, FLOW_EPOCHS

GAP_HALF = 37.5 / 448  # an opening's half height, normalised


@pytest.fixture(scope="module")
def easy_demos():
    return fb.collect_demos("easy", episodes=2, seed=0)


def test_flow_pair_is_the_straight_path_and_its_constant_velocity():
    x0, x1 = torch.randn(5, 20), torch.rand(5, 20)
    t = torch.tensor([[0.0], [0.25], [0.5], [0.75], [1.0]])  # (5, 1)
    x_t, v = flow_pair(x0, x1, t)
    assert x_t.shape == v.shape == (5, 20)
    torch.testing.assert_close(x_t[0], x0[0])  # t = 0: the noise
    torch.testing.assert_close(x_t[-1], x1[-1])  # t = 1: the data
    torch.testing.assert_close(x_t[2], (x0[2] + x1[2]) / 2)
    torch.testing.assert_close(v, x1 - x0)
    # the velocity is d x_t / d t: a finite difference along the path agrees
    later, _ = flow_pair(x0, x1, t + 1e-3)
    torch.testing.assert_close((later - x_t) / 1e-3, v, rtol=1e-3, atol=1e-3)


def test_flow_pair_passes_its_checker():
    assert check_flow_pair(flow_pair).status == "correct"


def test_time_features_are_sinusoids_of_t():
    t = torch.tensor([[0.0], [0.3]])
    features = time_features(t, 8)
    assert features.shape == (2, 16)
    torch.testing.assert_close(features[0], torch.cat([torch.zeros(8), torch.ones(8)]))
    assert features.abs().max() <= 1.0


def test_policy_samples_chunks_in_range_with_the_documented_steps():
    policy = fb.FlowMatchingPolicy()
    assert policy.steps == SAMPLE_STEPS == 10
    states = torch.rand(7, 4)
    chunks = policy(states)
    assert chunks.shape == (7, 20) and chunks.dtype == torch.float32
    assert chunks.min() >= 0.0 and chunks.max() <= 1.0
    assert policy.velocity(torch.randn(7, 20), torch.rand(7, 1), states).shape == (7, 20)


def test_sampling_is_the_euler_integration_from_seeded_noise():
    policy = fb.FlowMatchingPolicy(steps=2)
    states = torch.rand(3, 4)
    with torch.no_grad():
        got = policy.sample(states, generator=torch.Generator().manual_seed(5))
        x = torch.randn(3, 20, generator=torch.Generator().manual_seed(5))
        x = x + policy.velocity(x, torch.zeros(3, 1), states) / 2
        x = x + policy.velocity(x, torch.full((3, 1), 0.5), states) / 2
    torch.testing.assert_close(got, (x * ACTION_SCALE + 0.5).clamp(0, 1))


def test_normalise_and_denormalise_are_inverse_on_the_action_range():
    a = torch.rand(4, 20)
    x = fb.FlowMatchingPolicy.normalise(a)
    assert x.abs().max() <= 0.5 / ACTION_SCALE
    torch.testing.assert_close(fb.FlowMatchingPolicy.denormalise(x), a)


def test_reseed_makes_samples_reproducible():
    policy = fb.FlowMatchingPolicy()
    states = torch.rand(6, 4)
    with torch.no_grad():
        policy.reseed(3)
        a, b = policy(states), policy(states)
        policy.reseed(3)
        again = policy(states)
    torch.testing.assert_close(a, again, rtol=0, atol=0)
    assert not torch.equal(a, b)  # the noise moves on between calls


@pytest.mark.slow  # 3 s: evaluates a flow policy twice (measured with --durations on a busy 2-core machine)
def test_evaluate_seeds_the_sampling_noise(easy_demos):
    policy = fb.FlowMatchingPolicy()
    fb.train(policy, fb.flow_matching_loss, easy_demos, epochs=1, batch_size=256, progress=False)
    first = fb.evaluate(policy, "easy", episodes=4, seed=1000, record=True)
    second = fb.evaluate(policy, "easy", episodes=4, seed=1000, record=True)
    np.testing.assert_array_equal(first.lengths, second.lengths)
    np.testing.assert_array_equal(first.episodes[0].chunks, second.episodes[0].chunks)


def test_loss_is_the_documented_equation():
    policy = fb.FlowMatchingPolicy()
    s, a = torch.rand(8, 4), torch.rand(8, 20)
    torch.manual_seed(0)
    loss = fb.flow_matching_loss(policy, s, a)
    assert loss.ndim == 0 and loss.requires_grad
    torch.manual_seed(0)
    x1 = (a - 0.5) / ACTION_SCALE
    x0 = torch.randn_like(x1)
    t = torch.rand(8, 1)
    x_t = (1 - t) * x0 + t * x1
    expected = ((policy.velocity(x_t, t, s) - (x1 - x0)) ** 2).mean()
    assert loss.item() == pytest.approx(expected.item())
    loss.backward()
    assert all(p.grad is not None for p in policy.parameters())


def test_the_loss_trains_through_the_one_loop(easy_demos):
    policy = fb.FlowMatchingPolicy()
    history = fb.train(policy, fb.flow_matching_loss, easy_demos, epochs=3, batch_size=256, lr=3e-3, progress=False)
    assert history.losses[-1] < history.losses[0]
    again = fb.train(fb.FlowMatchingPolicy(), fb.flow_matching_loss, easy_demos, epochs=3, batch_size=256,
                     lr=3e-3, progress=False)
    assert again.losses == history.losses


def test_bad_arguments_raise_helpful_errors():
    with pytest.raises(ValueError, match="steps must be a positive integer, got 0"):
        fb.FlowMatchingPolicy(steps=0)
    with pytest.raises(ValueError, match="steps must be a positive integer, got 0"):
        fb.FlowMatchingPolicy().sample(torch.rand(2, 4), steps=0)
    with pytest.raises(ValueError, match=r"shape \(B, 4\)"):
        fb.FlowMatchingPolicy().sample(torch.rand(4))


def test_command_line_defaults_are_the_recipe():
    args = build_parser().parse_args(["flow", "--env", "hard"])
    assert (args.episodes, args.epochs, args.steps) == (FLOW_DEMO_EPISODES, FLOW_EPOCHS, SAMPLE_STEPS)


@pytest.mark.slow  # 3 s: trains through the command line (measured with --durations on a busy 2-core machine)
def test_command_line_prints_json(tmp_path, capsys):
    code = cli_main(["flow", "--env", "easy", "--episodes", "1", "--epochs", "1", "--eval-episodes", "2",
                     "--json", "--results-dir", str(tmp_path)])
    assert code == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed["method"] == "flow" and printed["steps"] == SAMPLE_STEPS
    assert len(printed["per_seed"][0]["lengths"]) == 2
    (written,) = tmp_path.glob("flow_easy_seed0_*.json")
    assert json.loads(written.read_text()) == printed


# The recipe itself: about 25 s of training on one CPU thread, once a run (tests/trained_once.py).


@pytest.fixture(scope="session")
def hard_flow():
    """``flow_recipe("hard", seed=0, record=True)``, as flappy.figures trained it (record only keeps frames)."""
    flow, _, _ = figures.escape_runs()
    return flow


def first_commit_states(states: np.ndarray) -> np.ndarray:
    """Indices of the first commit state at each double-gap pipe: the step the hard expert flips its coin."""
    commit = fb.expert.commit_mask(states)
    return np.flatnonzero(commit & np.r_[True, ~commit[:-1]])


def shares(policy, state: np.ndarray, samples: int = 200) -> tuple[float, float, float]:
    """Shares of sampled chunks ending in the upper gap, the lower gap, and the wall between."""
    batch = torch.as_tensor(state, dtype=torch.float32).reshape(1, 4).repeat(samples, 1)
    policy.reseed(0)
    with torch.no_grad():
        end = policy(batch).numpy()[:, -1]  # (samples,) where each chunk leads
    gap1, gap2 = float(state[1]), float(state[2])
    upper = np.mean(np.abs(end - gap1) <= GAP_HALF)
    lower = np.mean(np.abs(end - gap2) <= GAP_HALF)
    between = np.mean((end > gap1 + GAP_HALF) & (end < gap2 - GAP_HALF))
    return float(upper), float(lower), float(between)


@pytest.mark.slow
@in_the_group
def test_flow_escapes_the_trap_on_hard(hard_flow):
    result = hard_flow.result
    assert result.mean >= 800, result
    again = fb.evaluate(hard_flow.policy, "hard", episodes=50, seed=1000)
    np.testing.assert_array_equal(again.lengths, result.lengths)


@pytest.mark.slow
@in_the_group
def test_flow_samples_are_bimodal_where_the_expert_splits(hard_flow):
    held_out = fb.collect_demos("hard", episodes=10, seed=500)
    index = first_commit_states(held_out.states)
    assert len(index) >= 20
    state = held_out.states[index[0]]
    upper, lower, between = shares(hard_flow.policy, state)
    assert upper >= 0.25 and lower >= 0.25 and between <= 0.1, (upper, lower, between)
    # and not by luck at one state: most commit states are bimodal
    split = np.array([shares(hard_flow.policy, held_out.states[i], 100) for i in index[:20]])
    assert np.mean((split[:, 0] >= 0.25) & (split[:, 1] >= 0.25)) >= 0.8, split
    # while BC's one answer sits in the wall between the gaps
    _, hard_bc, _ = figures.runs()  # bc_recipe("hard", seed=0, record=True): the same policy as without record
    bc = hard_bc.policy
    with torch.no_grad():
        end = float(bc(torch.as_tensor(state[None]))[0, -1])
    assert state[1] + GAP_HALF < end < state[2] - GAP_HALF
