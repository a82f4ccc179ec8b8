"""check_mse_loss judges the value, the reduction, the gradient and what the loss leaves alone: a loss that
changes its arguments is wrong; a no-op clamp of a Sigmoid policy's output is right."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from check_verdicts import standard_tests
from torch import nn

import flappy
from flappy import checks


def loss_stub(policy, s_batch, a_batch):
    raise NotImplementedError("Exercise 4.1: the MSE loss")


def loss_no_grad(policy, s, a):
    with torch.no_grad():
        return F.mse_loss(policy(s), a)


def loss_backward_inside(policy, s, a):
    loss = F.mse_loss(policy(s), a)
    loss.backward()
    return loss


WRONG_LOSSES = {
    "states_vs_actions": (lambda policy, s, a: F.mse_loss(s, a), "compares the states with the actions"),
    "not_reduced": (lambda policy, s, a: F.mse_loss(policy(s), a, reduction="none"), "not reduced"),
    "summed": (lambda policy, s, a: F.mse_loss(policy(s), a, reduction="sum"), "sums the squared errors"),
    "summed_over_chunk": (
        lambda policy, s, a: ((policy(s) - a) ** 2).sum(dim=1).mean(),
        "sums over the chunk",
    ),
    "summed_over_batch": (
        lambda policy, s, a: ((policy(s) - a) ** 2).mean(dim=1).sum(),
        "sums over the batch",
    ),
    "l1": (lambda policy, s, a: F.l1_loss(policy(s), a), "L1"),
    "rmse": (lambda policy, s, a: torch.sqrt(F.mse_loss(policy(s), a)), "RMSE"),
    "halved": (lambda policy, s, a: 0.5 * F.mse_loss(policy(s), a), "half"),
    "not_squared": (lambda policy, s, a: (policy(s) - a).mean(), "does not square"),
    "square_of_mean": (lambda policy, s, a: (policy(s) - a).mean() ** 2, "squares the mean error"),
    "python_float": (lambda policy, s, a: F.mse_loss(policy(s), a).item(), "Python float"),
    "detached": (lambda policy, s, a: F.mse_loss(policy(s).detach(), a), "no gradient"),
    "no_grad": (loss_no_grad, "no gradient"),
    "rewrapped": (lambda policy, s, a: torch.tensor(F.mse_loss(policy(s), a).item()), "no gradient"),
    "numpy": (lambda policy, s, a: ((policy(s) - a) ** 2).mean().detach().numpy(), "numpy"),
    "unsqueeze_broadcast_warns": (lambda policy, s, a: F.mse_loss(policy(s), a.unsqueeze(1)), "broadcast"),
    "unsqueeze_broadcast_silent": (
        lambda policy, s, a: ((policy(s).unsqueeze(1) - a) ** 2).mean(),
        "broadcast",
    ),
    "squeeze_broadcast": (lambda policy, s, a: ((policy(s).squeeze() - a) ** 2).mean(), "broadcast"),
    "ignores_policy": (lambda policy, s, a: ((a - a.mean()) ** 2).mean(), "never calls `policy`"),
    "policy_on_actions": (lambda policy, s, a: F.mse_loss(policy(a), a), "other than `s_batch`"),
    "backward_inside": (loss_backward_inside, "calls `.backward()`"),
    "no_return": (lambda policy, s, a: None, "`None`"),
    "fixed_chunk_length": (lambda policy, s, a: ((policy(s) - a) ** 2).sum() / (len(a) * 20), "fixed chunk"),
    "prediction_vs_states": (lambda policy, s, a: F.mse_loss(policy(s), s), "with the states"),
    "loss_class_called": (lambda policy, s, a: nn.MSELoss(policy(s), a), "`nn.MSELoss()`"),
    "huber": (lambda policy, s, a: F.smooth_l1_loss(policy(s), a), "Huber"),
    "reaches_into_the_policy": (lambda policy, s, a: F.mse_loss(policy.net(s), a), "one particular policy"),
}


RIGHT_LOSSES = {
    "reference": flappy.mse_loss,
    "functional": lambda policy, s, a: F.mse_loss(policy(s), a),
    "module": lambda policy, s, a: nn.MSELoss()(policy(s), a),
    "by_hand": lambda policy, s, a: ((policy(s) - a) ** 2).mean(),
    "torch_mean_swapped": lambda policy, s, a: torch.mean((a - policy(s)) ** 2),
    "forward_method": lambda policy, s, a: F.mse_loss(policy.forward(s), a),
    "arguments_swapped": lambda policy, s, a: F.mse_loss(a, policy(s)),
    "sum_over_numel": lambda policy, s, a: (policy(s) - a).pow(2).sum() / a.numel(),
    "mean_over_both_dims": lambda policy, s, a: torch.square(policy(s) - a).mean(dim=(0, 1)),
    "mean_of_means": lambda policy, s, a: ((policy(s) - a) ** 2).mean(dim=1).mean(),
}


def loss_a_in_place(policy, s, a):
    a.sub_(policy(s))
    return (a**2).mean()


def loss_s_in_place(policy, s, a):
    s.mul_(1.0)
    s.add_(1.0)
    return F.mse_loss(policy(s - 1.0), a)


def loss_numpy_inside(policy, s, a):
    return np.mean((policy(s).detach().numpy() - a.numpy()) ** 2)


def loss_exits(policy, s, a):
    import sys

    sys.exit("done")


def loss_subtracts_in_place(policy, s_batch, a_batch):
    pred = policy(s_batch)
    pred -= a_batch
    return (pred**2).mean()


def loss_wrong_argument_order(policy, a_batch, s_batch):
    return F.mse_loss(policy(s_batch), a_batch)


WRONG_LOSSES.update({
    "changes_a_batch_in_place": (loss_a_in_place, "changes `a_batch` in place"),
    "changes_s_batch_in_place": (loss_s_in_place, "changes `s_batch` in place"),
    "detach_numpy_inside": (loss_numpy_inside, "numpy value"),
    "detach_numpy_result": (lambda p, s, a: F.mse_loss(p(s), a).detach().numpy(), "numpy value"),
    "reduction_sum": (lambda p, s, a: nn.MSELoss(reduction="sum")(p(s), a), "sums the squared errors"),
    "sum_over_batch_size": (lambda p, s, a: ((p(s) - a) ** 2).sum() / len(a), "sums over the chunk"),
    "l1_by_hand": (lambda p, s, a: (p(s) - a).abs().mean(), "L1"),
    "huber_loss": (lambda p, s, a: F.huber_loss(p(s), a), "Huber"),
    "sys_exit": (loss_exits, "SystemExit"),
    "raises_system_exit": (lambda p, s, a: (_ for _ in ()).throw(SystemExit(3)), "SystemExit"),
    "parameters_swapped": (loss_wrong_argument_order, "other than `s_batch`"),
    "prediction_changed_in_place": (lambda p, s, a: p(s).sub_(a).pow(2).mean(), "in place (`prediction -="),
    "subtracts_in_place": (loss_subtracts_in_place, "`loss.backward()` raises"),
    "divides_by_the_states_size": (lambda p, s, a: (p(s) - a).pow(2).sum() / s.numel(), "`s_batch.numel()`"),
})
RIGHT_LOSSES.update({
    "clamped_prediction": lambda p, s, a: F.mse_loss(p(s).clamp(0, 1), a),
    "float64_inside": lambda p, s, a: ((p(s).double() - a.double()) ** 2).mean().float(),
    "keyword_reduction_mean": lambda p, s, a: F.mse_loss(input=p(s), target=a, reduction="mean"),
})

globals().update(standard_tests(checks.check_mse_loss, flappy.mse_loss, loss_stub, WRONG_LOSSES, RIGHT_LOSSES))


def test_a_loss_through_forward_is_right_with_a_note():
    result = checks.check_mse_loss(RIGHT_LOSSES["forward_method"])
    assert result.correct and "One thing to know" in result.message and "`policy(s_batch)`" in result.message
    for key in ("reference", "functional", "by_hand"):
        assert "One thing to know" not in checks.check_mse_loss(RIGHT_LOSSES[key]).message


def test_numpy_results_are_not_blamed_on_item():
    for key in ("detach_numpy_inside", "detach_numpy_result"):
        message = checks.check_mse_loss(WRONG_LOSSES[key][0]).message
        assert ".item()" not in message and "`.numpy()`" in message, message


def test_the_in_place_loss_does_crash_the_lessons_training():
    demos = flappy.collect_demos("easy", episodes=1, seed=0)
    with pytest.raises(RuntimeError, match="inplace"):
        flappy.train(flappy.BCPolicy(hidden=16), loss_subtracts_in_place, demos, epochs=1, progress=False)
