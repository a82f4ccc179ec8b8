"""The training loop's fast path computes exactly what the textbook path computes.

Hand-written backprop for BCPolicy + mse_loss and the directly called fused
Adam kernel are only allowed because they are bitwise equal to autograd and to
``torch.optim.Adam(fused=True)``; these tests hold them to that.
"""

import pytest
import torch
from torch import nn

import flappy as fb
from flappy import backprop
from flappy.train import DEFAULT_EPOCHS, FusedAdam, flush_denormals, reinitialise, single_thread


class AutogradBC(fb.BCPolicy):
    """The same net under another class name, so train() takes the autograd path."""


@pytest.fixture(scope="module")
def demos():
    return fb.collect_demos("hard", episodes=2, seed=3)


@pytest.mark.parametrize("batch", [64, 41, 1])
def test_backprop_by_hand_is_bitwise_what_autograd_gives(batch):
    torch.manual_seed(batch)
    policy = fb.BCPolicy()
    s, a = torch.rand(batch, 4), torch.rand(batch, 20)
    loss = fb.mse_loss(policy, s, a)
    loss.backward()
    expected = [p.grad.clone() for p in policy.parameters()]
    by_hand = backprop.bc_mse_gradients(policy)(s, a)
    assert torch.equal(by_hand, loss.detach())
    for name_param, want in zip(policy.named_parameters(), expected):
        name, param = name_param
        assert torch.equal(param.grad, want), f"{name}: hand-written gradient differs from autograd"


def test_train_by_hand_equals_train_through_autograd(demos, monkeypatch):
    calls = []
    original = backprop.bc_mse_gradients
    monkeypatch.setattr(backprop, "bc_mse_gradients", lambda p: calls.append(p) or original(p))
    fast, slow = fb.BCPolicy(), AutogradBC()
    assert backprop.applies(fast, fb.mse_loss) and not backprop.applies(slow, fb.mse_loss)
    h_fast = fb.train(fast, fb.mse_loss, demos, epochs=3, seed=7, progress=False)
    h_slow = fb.train(slow, fb.mse_loss, demos, epochs=3, seed=7, progress=False)
    assert calls == [fast], "train() should backpropagate BCPolicy + mse_loss by hand, and nothing else"
    assert h_fast.losses == h_slow.losses
    for (name, p), q in zip(fast.named_parameters(), slow.parameters()):
        assert torch.equal(p, q), f"{name} differs after training by hand vs through autograd"


def test_fine_tuning_by_hand_equals_fine_tuning_through_autograd(demos):
    fast, slow = fb.BCPolicy(), AutogradBC()
    for policy in (fast, slow):
        fb.train(policy, fb.mse_loss, demos, epochs=1, seed=1, progress=False)
        fb.train(policy, fb.mse_loss, demos, epochs=1, seed=2, progress=False, reinit=False)
    assert all(torch.equal(p, q) for p, q in zip(fast.parameters(), slow.parameters()))


def _hooked():
    policy = fb.BCPolicy()
    policy.net[2].register_forward_hook(lambda module, inputs, output: output * 2)
    return policy


def _patched():
    policy = fb.BCPolicy()
    policy.forward = lambda s: policy.net(s) * 0.5
    return policy


def _frozen():
    policy = fb.BCPolicy()
    policy.net[0].weight.requires_grad_(False)
    return policy


def _other_layers():
    policy = fb.BCPolicy()
    policy.net[1] = nn.Tanh()
    return policy


def _grad_hook():
    policy = fb.BCPolicy()
    policy.net[0].weight.register_hook(torch.zeros_like)
    return policy


def _layer_forward_patched():
    policy = fb.BCPolicy()
    policy.net[0].forward = lambda s: nn.functional.linear(s, policy.net[0].weight)  # drops the bias
    return policy


def _tied():
    policy = fb.BCPolicy(hidden=20, action_dim=20)
    policy.net[4].weight = policy.net[2].weight  # one tensor in two layers
    return policy


@pytest.mark.parametrize("make, loss_fn", [
    (AutogradBC, fb.mse_loss),
    (fb.BCPolicy, lambda p, s, a: fb.mse_loss(p, s, a)),
    (fb.BCPolicy, fb.flow_matching_loss),
    (_hooked, fb.mse_loss),
    (_patched, fb.mse_loss),
    (_layer_forward_patched, fb.mse_loss),
    (_grad_hook, fb.mse_loss),
    (_tied, fb.mse_loss),
    (_frozen, fb.mse_loss),
    (_other_layers, fb.mse_loss),
    (lambda: fb.BCPolicy().double(), fb.mse_loss),
    (lambda: fb.BCPolicy(hidden=1), fb.mse_loss),
    (fb.FlowMatchingPolicy, fb.mse_loss),
], ids=["subclass", "wrapped-loss", "flow-loss", "hook", "patched-forward", "patched-layer-forward", "grad-hook",
        "tied", "frozen", "tanh", "float64", "width-1", "flow"])
def test_anything_but_the_series_own_bc_and_mse_goes_through_autograd(make, loss_fn):
    assert not backprop.applies(make(), loss_fn)


def test_global_hooks_a_patched_layer_class_and_no_grad_go_through_autograd(monkeypatch):
    policy = fb.BCPolicy()
    handle = nn.modules.module.register_module_forward_pre_hook(lambda module, inputs: None)
    try:
        assert not backprop.applies(policy, fb.mse_loss)
    finally:
        handle.remove()
    with torch.no_grad():
        assert not backprop.applies(policy, fb.mse_loss)
    monkeypatch.setattr(nn.Linear, "forward", lambda self, x: nn.functional.linear(x, self.weight))
    assert not backprop.applies(policy, fb.mse_loss)


def test_a_gradient_hook_is_honoured_in_training(demos):
    """The hook zeroes W1's gradient: W1 must not move, as autograd would have it."""
    policy = _grad_hook()
    fb.train(policy, fb.mse_loss, demos, epochs=1, seed=0, progress=False)
    start = fb.BCPolicy()
    reinitialise(start, 0)
    assert torch.equal(policy.net[0].weight, start.net[0].weight)
    assert not torch.equal(policy.net[2].weight, start.net[2].weight)


def test_train_under_no_grad_is_refused_as_autograd_refuses_it(demos):
    with torch.no_grad(), pytest.raises(ValueError, match="without a gradient"):
        fb.train(fb.BCPolicy(), fb.mse_loss, demos, epochs=1, progress=False)


def test_the_series_own_bc_policy_takes_the_hand_written_path():
    assert backprop.applies(fb.BCPolicy(), fb.mse_loss)
    assert backprop.applies(fb.BCPolicy(hidden=32), fb.mse_loss)


def _adam_pair(lr=1e-3):
    torch.manual_seed(0)
    ours = [nn.Parameter(torch.randn(5, 3)), nn.Parameter(torch.randn(3)), nn.Parameter(torch.randn(2))]
    theirs = [nn.Parameter(p.detach().clone()) for p in ours]
    return ours, FusedAdam(ours, lr), theirs, torch.optim.Adam(theirs, lr=lr, fused=True)


def test_fused_adam_is_torch_adam_bitwise_even_when_a_parameter_has_no_gradient():
    ours, opt, theirs, ref = _adam_pair()
    for step in range(6):
        grads = [torch.randn_like(p) for p in ours]
        for i, (p, q, g) in enumerate(zip(ours, theirs, grads)):
            skip = i == 2 and step % 2 == 0  # a parameter the loss did not touch this step
            p.grad = None if skip else g.clone()
            q.grad = None if skip else g.clone()
        opt.step()
        ref.step()
        for p, q in zip(ours, theirs):
            assert torch.equal(p, q), f"step {step}: FusedAdam drifted from torch.optim.Adam"
    assert opt.fallback is None, "the direct kernel call should have been used"


@pytest.mark.parametrize("kernel", [None, lambda *args, **kwargs: (_ for _ in ()).throw(TypeError("moved"))],
                         ids=["missing", "other-signature"])
def test_without_a_usable_kernel_fused_adam_is_torch_default_adam(monkeypatch, kernel):
    monkeypatch.setattr(torch, "_fused_adam_", kernel, raising=False)
    torch.manual_seed(0)
    ours = [nn.Parameter(torch.randn(5, 3)), nn.Parameter(torch.randn(3))]
    theirs = [nn.Parameter(p.detach().clone()) for p in ours]
    opt, ref = FusedAdam(ours, 1e-3), torch.optim.Adam(theirs, lr=1e-3)
    assert isinstance(opt.fallback, torch.optim.Adam)
    for _ in range(3):
        for p, q in zip(ours, theirs):
            p.grad = torch.ones_like(p)
            q.grad = torch.ones_like(q)
        opt.step()
        ref.step()
    assert all(torch.equal(p, q) for p, q in zip(ours, theirs))


def test_fused_adam_does_nothing_when_no_parameter_has_a_gradient():
    ours, opt, theirs, ref = _adam_pair()
    before = [p.detach().clone() for p in ours]
    opt.step()  # no .grad anywhere: torch.optim.Adam skips the step, so must we
    assert all(torch.equal(p, b) for p, b in zip(ours, before))


def test_a_real_error_in_the_fused_kernel_is_raised_not_hidden():
    p = nn.Parameter(torch.zeros(3, dtype=torch.complex64))  # the CPU kernel has no complex version
    p.grad = torch.ones_like(p)
    with pytest.raises(RuntimeError, match="ComplexFloat"):  # said, not papered over with a second optimiser
        FusedAdam([p], 1e-3).step()


def test_fused_adam_rejects_an_empty_parameter_list():
    with pytest.raises(ValueError, match="no parameters"):
        FusedAdam([], 1e-3)


def _textbook_train(policy, demos, epochs, seed, batch_size=64, lr=1e-3):
    """The plain loop: torch.optim.Adam, autograd, index-gathered batches in the same shuffled order."""
    states, actions = torch.as_tensor(demos.states), torch.as_tensor(demos.actions)
    optimizer = torch.optim.Adam(policy.parameters(), lr=lr, fused=True)
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        order = torch.randperm(len(states), generator=generator)
        for first in range(0, len(states), batch_size):
            idx = order[first : first + batch_size]
            loss = fb.mse_loss(policy, states[idx], actions[idx])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()


@pytest.mark.parametrize("make", [fb.BCPolicy, AutogradBC], ids=["by-hand", "autograd"])
def test_train_computes_what_the_textbook_loop_computes(demos, make):
    trained, textbook = make(), make()
    fb.train(trained, fb.mse_loss, demos, epochs=2, seed=5, progress=False)
    reinitialise(textbook, 5)  # the weights train() starts from
    with single_thread():  # BLAS may round differently on other thread counts; the loop is what is compared
        _textbook_train(textbook, demos, epochs=2, seed=5)
    for (name, p), q in zip(trained.named_parameters(), textbook.parameters()):
        assert torch.equal(p, q), f"{name}: train() and the textbook loop disagree"


def test_the_default_bc_run_is_bitwise_the_textbook_loop_without_flushing():
    """The series' numbers come from the fast path; they are the plain loop's, to the last bit."""
    demos = fb.collect_demos("hard", episodes=5, seed=0)
    trained, textbook = fb.BCPolicy(), AutogradBC()
    fb.train(trained, fb.mse_loss, demos, seed=0, progress=False)
    reinitialise(textbook, 0)
    with single_thread():  # denormals kept, autograd, torch.optim
        _textbook_train(textbook, demos, epochs=DEFAULT_EPOCHS, seed=0)
    assert all(torch.equal(p, q) for p, q in zip(trained.parameters(), textbook.parameters()))


@pytest.mark.parametrize("caller", [False, True])
def test_flush_denormals_flushes_inside_and_restores_the_callers_setting(caller):
    if not torch.set_flush_denormal(caller):
        pytest.skip("this CPU cannot flush denormals")
    try:
        with flush_denormals():
            assert torch.tensor(1e-39).item() == 0.0
        assert (torch.tensor(1e-39).item() == 0.0) == caller
    finally:
        torch.set_flush_denormal(False)
