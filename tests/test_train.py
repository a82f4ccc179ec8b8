"""train: the textbook loop, running exactly the loss and policy it is given."""

from dataclasses import replace

import pytest
import torch
from torch import nn

import flappy as fb


@pytest.fixture(scope="module")
def easy_demos():
    return fb.collect_demos("easy", episodes=2, seed=0)


def l1_loss(policy, s_batch, a_batch):
    return (policy(s_batch) - a_batch).abs().mean()


def test_train_is_deterministic_for_a_seed_and_records_every_epoch(easy_demos):
    a, b = fb.BCPolicy(), fb.BCPolicy()
    ha = fb.train(a, fb.mse_loss, easy_demos, epochs=3, seed=4, progress=False)
    hb = fb.train(b, fb.mse_loss, easy_demos, epochs=3, seed=4, progress=False)
    assert len(ha.losses) == 3 and ha.losses == hb.losses
    assert ha.losses[-1] < ha.losses[0]
    for pa, pb in zip(a.parameters(), b.parameters()):
        torch.testing.assert_close(pa, pb, rtol=0, atol=0)
    hc = fb.train(fb.BCPolicy(), fb.mse_loss, easy_demos, epochs=3, seed=5, progress=False)
    assert hc.losses != ha.losses
    assert "3 epochs" in repr(ha)


def test_train_calls_the_loss_it_is_given_once_per_minibatch(easy_demos):
    calls = []

    def counting_l1(policy, s_batch, a_batch):
        calls.append(len(s_batch))
        return l1_loss(policy, s_batch, a_batch)

    history = fb.train(fb.BCPolicy(), counting_l1, easy_demos, epochs=2, batch_size=100, progress=False)
    n = len(easy_demos)
    assert len(calls) == 2 * -(-n // 100) and sum(calls) == 2 * n
    mse = fb.train(fb.BCPolicy(), fb.mse_loss, easy_demos, epochs=2, batch_size=100, progress=False)
    assert history.losses[0] > 3 * mse.losses[0], "an L1 loss reports L1 values, not MSE's"


def test_train_runs_an_edited_policy_forward(easy_demos):
    class Shifted(fb.BCPolicy):
        calls = 0

        def forward(self, state):
            Shifted.calls += 1
            return super().forward(state) * 0.5

    fb.train(Shifted(), fb.mse_loss, easy_demos, epochs=1, batch_size=1000, progress=False)
    assert Shifted.calls == 1 + -(-len(easy_demos) // 1000)  # the shape check, then one call a minibatch


def test_train_restores_the_callers_thread_setting(easy_demos):
    before = torch.get_num_threads()
    torch.set_num_threads(3)  # not 1, which train uses inside (and the test run sets through OMP_NUM_THREADS)
    try:
        fb.train(fb.BCPolicy(), fb.mse_loss, easy_demos, epochs=1, progress=False)
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)


def test_train_with_reinit_false_fine_tunes(easy_demos):
    policy = fb.BCPolicy()
    first = fb.train(policy, fb.mse_loss, easy_demos, epochs=2, progress=False)
    second = fb.train(policy, fb.mse_loss, easy_demos, epochs=1, progress=False, reinit=False)
    assert second.losses[0] < first.losses[0]


def test_train_rejects_demos_that_do_not_pair_up(easy_demos):
    with pytest.raises(ValueError, match="must pair up"):
        fb.train(fb.BCPolicy(), fb.mse_loss, replace(easy_demos, actions=easy_demos.actions[:-3]))
    with pytest.raises(ValueError, match=r"states \(N, 4\)"):
        fb.train(fb.BCPolicy(), fb.mse_loss, replace(easy_demos, actions=easy_demos.actions[:, 0]))


@pytest.mark.parametrize("bad_loss, match", [
    (lambda p, s, a: ((p(s) - a) ** 2).mean().item(), "scalar torch tensor, got float"),
    (lambda p, s, a: nn.functional.mse_loss(p(s), a, reduction="none"), r"shape \(256, 20\)"),
    (lambda p, s, a: ((p(s) - a) ** 2).mean().detach(), "without a gradient"),
])
def test_train_rejects_a_loss_that_is_not_a_scalar_with_a_gradient(easy_demos, bad_loss, match):
    with pytest.raises(ValueError, match=match):
        fb.train(fb.BCPolicy(), bad_loss, easy_demos, epochs=1, progress=False)


class OneTarget(nn.Module):
    def __init__(self, shape_after_batch):
        super().__init__()
        self.layer, self.shape = nn.Linear(4, 20), shape_after_batch

    def forward(self, state):
        return torch.sigmoid(self.layer(state))[:, : self.shape[-1]].reshape(len(state), *self.shape)


@pytest.mark.parametrize("policy, match", [
    (nn.Sigmoid(), "no parameters"),
    (fb.BCPolicy, r"not the class: BCPolicy\(\) with parentheses"),
    (OneTarget((1, 20)), r"returned \(2, 1, 20\), expected \(2, 20\)"),
    (OneTarget((1,)), r"returned \(2, 1\), expected \(2, 20\)"),
])
def test_train_rejects_a_policy_it_cannot_fit_to_the_chunks(easy_demos, policy, match):
    with pytest.raises(ValueError, match=match):
        fb.train(policy, fb.mse_loss, easy_demos, epochs=1, progress=False)


@pytest.mark.parametrize("kwargs, match", [
    ({"lr": float("nan")}, "lr must be a finite number > 0, got nan"),
    ({"lr": float("inf")}, "lr must be a finite number > 0, got inf"),
    ({"lr": "0.001"}, "lr must be a finite number > 0, got '0.001'"),
    ({"epochs": 2.5}, "epochs must be a positive integer, got 2.5"),
    ({"epochs": "3"}, "epochs must be a positive integer, got '3'"),
    ({"batch_size": 0}, "batch_size must be a positive integer, got 0"),
    ({"seed": -1}, r"seed must be an integer in \[0, 2\*\*32\), got -1"),
    ({"seed": 2**40}, r"seed must be an integer in \[0, 2\*\*32\)"),
])
def test_train_names_the_bad_argument(easy_demos, kwargs, match):
    with pytest.raises(ValueError, match=match):
        fb.train(fb.BCPolicy(), fb.mse_loss, easy_demos, progress=False, **kwargs)


def test_an_empty_history_prints_and_says_it_has_no_epochs():
    assert repr(fb.History()) == "History(no epochs yet)"
    with pytest.raises(ValueError, match="no epochs yet"):
        fb.History().final_loss  # noqa: B018


def test_train_is_the_textbook_loop_with_no_hand_written_gradient():
    import inspect

    import flappy.train

    source = inspect.getsource(flappy.train)
    assert "loss.backward()" in source and "torch.optim.Adam" in source
    assert "_fused_adam" not in source and "backprop" not in source
