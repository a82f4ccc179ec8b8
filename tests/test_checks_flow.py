"""check_flow_pair wants the point on the straight path and its constant velocity, finite for every t."""

from __future__ import annotations

import torch
from check_verdicts import standard_tests

from flappy import checks


def flow_ref(x0, x1, t):
    return (1 - t) * x0 + t * x1, x1 - x0


def flow_stub(x0, x1, t):
    raise NotImplementedError("Exercise 6.1: the flow-matching pair")


def flow_in_place(x0, x1, t):
    v = x1 - x0
    return x0.mul_(1 - t).add_(t * x1), v


WRONG_FLOWS = {
    "roles_swapped": (lambda x0, x1, t: (t * x0 + (1 - t) * x1, x1 - x0), "swapped"),
    "sign": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, x0 - x1), "wrong sign"),
    "data_as_target": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, x1), "data `x1` itself"),
    "noise_as_target": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, x0), "noise `x0`"),
    "x1_minus_xt": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, x1 - ((1 - t) * x0 + t * x1)), "shrinks"),
    "wrong_order": (lambda x0, x1, t: flow_ref(x0, x1, t)[::-1], "wrong order"),
    "t_squeezed": (lambda x0, x1, t: flow_ref(x0, x1, t.squeeze(-1)), "`(B, 1)`"),
    "t_unsqueezed": (lambda x0, x1, t: flow_ref(x0, x1, t.unsqueeze(-1)), "shape (4, 4, 20)"),
    "ignores_t": (lambda x0, x1, t: ((x0 + x1) / 2, x1 - x0), "ignores `t`"),
    "one_tensor": (lambda x0, x1, t: (1 - t) * x0 + t * x1, "the pair"),
    "in_place": (flow_in_place, "in place"),
    "numpy": (lambda x0, x1, t: tuple(v.numpy() for v in flow_ref(x0, x1, t)), "numpy"),
    "velocity_scaled_by_t": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, t * (x1 - x0)), "scaled by `t`"),
}

RIGHT_FLOWS = {
    "reference": flow_ref,
    "from_x0": lambda x0, x1, t: (x0 + t * (x1 - x0), x1 - x0),
    "lerp": lambda x0, x1, t: [torch.lerp(x0, x1, t), x1 - x0],
    "negated_difference": lambda x0, x1, t: (t * x1 + (1 - t) * x0, -(x0 - x1)),
}


WRONG_FLOWS.update({
    "divides_by_one_minus_t": (
        lambda x0, x1, t: ((1 - t) * x0 + t * x1, (x1 - ((1 - t) * x0 + t * x1)) / (1 - t)),
        "at t = 1",
    ),
    "nan_everywhere": (lambda x0, x1, t: ((1 - t) * x0 + t * x1, torch.full_like(x0, float("nan"))), "NaN"),
    "x_t_divides_by_t": (lambda x0, x1, t: (((1 - t) * x0 + t * x1) / t * t, x1 - x0), "infinite or NaN"),
})
RIGHT_FLOWS.update({
    "torch_addcmul": lambda x0, x1, t: (torch.addcmul(x0, t, x1 - x0), x1 - x0),
})

globals().update(standard_tests(checks.check_flow_pair, flow_ref, flow_stub, WRONG_FLOWS, RIGHT_FLOWS))


def test_the_division_at_t_1_is_named_not_the_derivative():
    message = checks.check_flow_pair(WRONG_FLOWS["divides_by_one_minus_t"][0]).message
    assert "For every other t it equals `x1 - x0`" in message and "not the derivative" not in message
