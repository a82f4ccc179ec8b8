"""check_bc_policy judges the architecture: the activation at every junction and the output, never the
initialisation, which it redraws from a fixed seed as `fb.train` does."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from check_verdicts import standard_tests
from policy_answers import (
    ForwardStub,
    HardCoded,
    Hidden128Default,
    HiddenDim,
    LayerClass,
    ModuleListPolicy,
    NoDefaults,
    NoSuper,
    PlainList,
    PolicyStub,
    Separate,
    SkipsLayer,
    _bn_net,
    _in_place_forward,
    _no_grad_forward,
    _numpy_inside,
    initialised,
    mlp,
    policy_class,
)
from torch import nn

import flappy
from flappy import checks

WRONG_POLICIES = {
    "no_super_init": (NoSuper, "super().__init__()"),
    "no_sigmoid": (policy_class(lambda s, a, h: mlp(s, h, h, a, out=None)), "no Sigmoid"),
    "sigmoid_hidden_no_output": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.Sigmoid, out=None)),
        "no Sigmoid",
    ),
    "tanh_output": (policy_class(lambda s, a, h: mlp(s, h, h, a, out=nn.Tanh)), "Tanh"),
    "relu_output": (policy_class(lambda s, a, h: mlp(s, h, h, a, out=nn.ReLU)), "ReLU at the end"),
    "softmax_output": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, out=lambda: nn.Softmax(dim=-1))),
        "Softmax",
    ),
    "softmax_over_batch": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, out=lambda: nn.Softmax(dim=0))),
        "over the batch",
    ),
    "double_sigmoid": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: torch.sigmoid(self.net(x))),
        "twice",
    ),
    "relu_before_sigmoid": (
        policy_class(lambda s, a, h: nn.Sequential(mlp(s, h, h, a, out=nn.ReLU), nn.Sigmoid())),
        "0.5",
    ),
    "single_action": (policy_class(lambda s, a, h: mlp(s, h, h, 1)), "single action"),
    "wrong_action_dim": (policy_class(lambda s, a, h: mlp(s, h, h, 10)), "`action_dim` = 20"),
    "missing_output_layer": (policy_class(lambda s, a, h: mlp(s, h, h, act=nn.ReLU)), "missing"),
    "hidden_too_narrow": (policy_class(lambda s, a, h: mlp(s, 128, 128, a)), "width"),
    "two_linears": (policy_class(lambda s, a, h: mlp(s, h, a)), "instead of three"),
    "four_linears": (policy_class(lambda s, a, h: mlp(s, h, h, h, a)), "instead of three"),
    "mismatched_sizes": (
        policy_class(
            lambda s, a, h: nn.Sequential(nn.Linear(s, h), nn.ReLU(), nn.Linear(128, a), nn.Sigmoid())
        ),
        "does not match",
    ),
    "linear_network": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, act=None)),
        "no activation between your first and second linear layers",
    ),
    "arguments_ignored": (HardCoded, "ignores `state_dim`, `hidden` and `action_dim`:"),
    "hidden_ignored": (policy_class(lambda s, a, h: mlp(s, 256, 256, a)), "`hidden`"),
    "action_dim_ignored": (policy_class(lambda s, a, h: mlp(s, h, h, 20)), "`action_dim`"),
    "no_grad_forward": (policy_class(lambda s, a, h: mlp(s, h, h, a), _no_grad_forward), "no gradient"),
    "detached_forward": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: self.net(x).detach()),
        "no gradient",
    ),
    "returns_numpy": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: self.net(x).detach().numpy()),
        "numpy array",
    ),
    "numpy_inside_forward": (policy_class(lambda s, a, h: mlp(s, h, h, a), _numpy_inside), "numpy"),
    "forgets_return": (policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: None), "`None`"),
    "ignores_state": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: self.net(torch.zeros_like(x))),
        "ignores its `state`",
    ),
    "mixes_batch": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: self.net(x - x.mean(0))),
        "other states in the batch",
    ),
    "skips_a_layer": (SkipsLayer, "get no gradient"),
    "plain_list": (PlainList, "plain Python list"),
    "no_defaults": (NoDefaults, "defaults"),
    "wrong_argument_name": (HiddenDim, "argument names"),
    "layer_class_not_layer": (LayerClass, "`nn.ReLU()`"),
    "not_a_module": (type("BCPolicy", (), {}), "subclass of `nn.Module`"),
    "instance": (flappy.BCPolicy(), "class itself"),
    "clamped_output": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, out=None), lambda self, x: self.net(x).clamp(0, 1)),
        "clamped to [0, 1]",
    ),
    "squeezes_batch": (
        policy_class(lambda s, a, h: mlp(s, h, h, a), lambda self, x: self.net(x).squeeze()),
        "batch of 1 state",
    ),
}

RIGHT_POLICIES = {
    "reference": flappy.BCPolicy,
    "separate_layers": Separate,
    "module_list": ModuleListPolicy,
    "sigmoid_in_forward": policy_class(
        lambda s, a, h: mlp(s, h, h, a, out=None), lambda self, x: torch.sigmoid(self.net(x))
    ),
    "leaky_relu": policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.LeakyReLU)),
    "with_dropout": policy_class(
        lambda s, a, h: nn.Sequential(nn.Linear(s, h), nn.ReLU(), nn.Dropout(0.1), mlp(h, h, a))
    ),
    "gelu_hidden": policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.GELU)),
}

# Right, but unlike the notes: "correct", with a note that names the difference.
POLICY_NOTES = {
    "reference": None,
    "separate_layers": None,
    "gelu_hidden": "the notes (and `fb.BCPolicy`) use ReLU",
    "leaky_relu": "use ReLU",
    "with_dropout": "Dropout",
}


WRONG_POLICIES.update({
    "second_relu_missing": (
        policy_class(lambda s, a, h: nn.Sequential(
            nn.Linear(s, h), nn.ReLU(), nn.Linear(h, h), nn.Linear(h, a), nn.Sigmoid())),
        "no activation between your second and third linear layers",
    ),
    "first_relu_missing_fc_layers": (
        type("BCPolicy", (Separate,), {"forward": lambda self, x: self.out(F.relu(self.fc2(self.fc1(x)))).sigmoid()}),
        "no activation between your first and second linear layers",
    ),
    "batchnorm_instead_of_relu": (policy_class(_bn_net), "no activation between your first and second linear layers"),
    "sigmoid_hidden": (policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.Sigmoid)), "a sigmoid, which saturates"),
    "tanh_hidden": (policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.Tanh)), "sits a tanh, which saturates"),
    "sigmoid_hidden_relu_output": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.Sigmoid, out=nn.ReLU)),
        "ReLU at the end",
    ),
    "hardsigmoid_output": (policy_class(lambda s, a, h: mlp(s, h, h, a, out=nn.Hardsigmoid)), "`Hardsigmoid`"),
    "hardtanh_output": (policy_class(lambda s, a, h: mlp(s, h, h, a, out=nn.Hardtanh)), "`Hardtanh`"),
    "forward_changes_its_input": (policy_class(lambda s, a, h: mlp(s, h, h, a), _in_place_forward), "in place"),
    "output_19": (policy_class(lambda s, a, h: mlp(s, h, h, 19)), "`action_dim` = 20"),
    "output_21": (policy_class(lambda s, a, h: mlp(s, h, h, 21)), "`action_dim` = 20"),
    "default_hidden_128": (Hidden128Default, "`hidden=128`"),
    "three_hidden_layers": (policy_class(lambda s, a, h: mlp(s, h, h, h, h, a)), "five linear layers"),
    "softmax_in_forward": (
        policy_class(lambda s, a, h: mlp(s, h, h, a, out=None), lambda self, x: F.softmax(self.net(x), dim=1)),
        "Softmax",
    ),
})

INITS = {
    "normal_std_0.01": lambda p: nn.init.normal_(p, std=0.01),
    "normal_std_1": nn.init.normal_,
    "uniform": nn.init.uniform_,
    "zeros": nn.init.zeros_,
    "xavier": nn.init.xavier_uniform_,
    "orthogonal": nn.init.orthogonal_,
}
RIGHT_POLICIES.update({f"init_{name}": initialised(init) for name, init in INITS.items()})
RIGHT_POLICIES.update({
    "relu_inplace": policy_class(lambda s, a, h: mlp(s, h, h, a, act=lambda: nn.ReLU(inplace=True))),
    "elu_hidden": policy_class(lambda s, a, h: mlp(s, h, h, a, act=nn.ELU)),
    "layernorm_then_relu": policy_class(lambda s, a, h: nn.Sequential(
        nn.Linear(s, h), nn.LayerNorm(h), nn.ReLU(), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, a), nn.Sigmoid())),
    "fc_layers_functional": Separate,
    "sigmoid_method": policy_class(lambda s, a, h: mlp(s, h, h, a, out=None), lambda self, x: self.net(x).sigmoid()),
})
POLICY_NOTES.update({"elu_hidden": "`ELU`", "init_zeros": None, "init_normal_std_1": None})

globals().update(standard_tests(checks.check_bc_policy, flappy.BCPolicy, PolicyStub, WRONG_POLICIES, RIGHT_POLICIES))


def test_the_forward_stub_is_not_attempted_once_init_is_done():
    result = checks.check_bc_policy(ForwardStub)
    assert result.status == "not_attempted", result
    assert "Exercise 3.2" in result.message


@pytest.mark.parametrize("key, note", POLICY_NOTES.items())
def test_right_policies_unlike_the_notes_get_one_thing_to_know(key, note):
    result = checks.check_bc_policy(RIGHT_POLICIES[key])
    assert result.correct, result
    if note is None:
        assert "One thing to know" not in result.message, result
    else:
        assert "One thing to know" in result.message and note in result.message, result


def test_messages_write_small_numbers_in_words():
    for key, words in (("two_linears", "two Linear layers instead of three"),
                       ("four_linears", "four Linear layers instead of three")):
        assert words in checks.check_bc_policy(WRONG_POLICIES[key][0]).message
    one = policy_class(lambda s, a, h: nn.Sequential(nn.Linear(s, a), nn.Sigmoid()))
    assert "one Linear layer instead of three" in checks.check_bc_policy(one).message


def test_a_custom_init_is_judged_by_its_architecture_and_left_out_of_the_callers_random_state():
    torch.manual_seed(123)
    expected = torch.rand(1)
    torch.manual_seed(123)
    assert checks.check_bc_policy(initialised(nn.init.zeros_)).correct
    assert torch.rand(1) == expected
    np.random.seed(1)
    assert checks.check_bc_policy(flappy.BCPolicy).correct


def test_the_hints_start_from_what_the_student_writes():
    first = checks.hint("bc_policy_init").text
    assert "super" not in first, "the stub already calls it"
    assert "`self.net`" in first and "`nn.Sequential`" in first


from policy_answers import (  # noqa: E402
    ClampOtherSlope,
    DropoutAlwaysOn,
    LazyFirst,
    LogOfState,
    Pixels,
    RawOneHidden,
    RawParameters,
    ScaledLogit,
    ShiftedSigmoid,
    SoftplusOutput,
    SquashedSigmoid,
)

# Each judged by what the lesson needs, each with the message that names its real cause.
BY_THE_CONTRACT = {
    "sigmoid_minus_half": (ShiftedSigmoid, "Sigmoid minus 0.5"),
    "softplus_output": (SoftplusOutput, "Softplus"),
    "clamp_with_its_own_slope": (ClampOtherSlope, "clamped"),
    "outputs_in_px": (Pixels, "multiplied by 448"),
    "raw_parameters_one_hidden_layer": (RawOneHidden, "two weight layers instead of three"),
    "dropout_that_never_turns_off": (DropoutAlwaysOn, "`F.dropout(h, 0.2)`"),
    "nan_outputs": (LogOfState, "NaN"),
    "sigmoid_squashed_into_the_middle": (SquashedSigmoid, "can never be predicted"),
}


@pytest.mark.parametrize("key", BY_THE_CONTRACT)
def test_answers_that_break_the_lessons_contract_are_incorrect_for_their_real_cause(key):
    answer, words = BY_THE_CONTRACT[key]
    result = checks.check_bc_policy(answer)
    assert result.status == "incorrect" and words in result.message, result
    for other in ("linear", "depends on the other states"):
        assert other not in result.message.replace("Linear", "").lower() or key == "raw_parameters_one_hidden_layer"


@pytest.mark.parametrize("answer", [RawParameters, LazyFirst, ScaledLogit])
def test_right_networks_built_any_way_are_correct(answer):
    result = checks.check_bc_policy(answer)
    assert result.status == "correct", result


def test_the_shifted_sigmoid_does_leave_the_targets_range():
    out = ShiftedSigmoid()(torch.randn(64, 4)).detach()
    assert float(out.min()) < 0
