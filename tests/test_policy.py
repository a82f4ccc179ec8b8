"""BCPolicy: the MLP of the notes, (B, 4) states to (B, 20) targets in (0, 1)."""

import torch
from torch import nn

import flappy as fb


def test_bc_policy_is_the_architecture_of_the_notes():
    policy = fb.BCPolicy()
    kinds = [type(m) for m in policy.net]
    assert kinds == [nn.Linear, nn.ReLU, nn.Linear, nn.ReLU, nn.Linear, nn.Sigmoid]
    shapes = [tuple(m.weight.shape) for m in policy.net if isinstance(m, nn.Linear)]
    assert shapes == [(256, 4), (256, 256), (20, 256)]


def test_bc_policy_maps_a_batch_of_states_to_chunks_inside_the_action_range():
    out = fb.BCPolicy()(torch.rand(7, 4))
    assert out.shape == (7, 20) and (out > 0).all() and (out < 1).all()


def test_bc_policy_takes_other_sizes():
    shapes = [tuple(m.weight.shape) for m in fb.BCPolicy(6, 5, 32).net if isinstance(m, nn.Linear)]
    assert shapes == [(32, 6), (32, 32), (5, 32)]


def test_the_policies_module_knows_nothing_of_flow_matching():
    import flappy.policies

    assert not hasattr(flappy.policies, "FlowMatchingPolicy")
