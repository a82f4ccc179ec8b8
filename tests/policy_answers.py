"""BCPolicy answers written as students write them, for tests/test_checks_policy.py."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

import flappy


class PolicyStub(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        raise NotImplementedError("Exercise 3.1: build the three Linear layers")

    def forward(self, state):
        raise NotImplementedError("Exercise 3.2: the forward pass")


class ForwardStub(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(state_dim, hidden), nn.ReLU(), nn.Linear(hidden, action_dim))

    def forward(self, state):
        raise NotImplementedError("Exercise 3.2: the forward pass")


def mlp(*sizes, act=nn.ReLU, out=nn.Sigmoid):
    """A Sequential of Linear layers with ``act`` between them and ``out`` (or nothing) at the end."""
    layers = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 and act is not None:
            layers.append(act())
    if out is not None:
        layers.append(out())
    return nn.Sequential(*layers)


def policy_class(build, forward=None, name="BCPolicy"):
    """A BCPolicy class whose ``self.net = build(state_dim, action_dim, hidden)``, and an optional forward."""

    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        nn.Module.__init__(self)
        self.net = build(state_dim, action_dim, hidden)

    def default_forward(self, state):
        return self.net(state)

    return type(name, (nn.Module,), {"__init__": __init__, "forward": forward or default_forward})


class NoSuper(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        self.net = mlp(state_dim, hidden, hidden, action_dim)

    def forward(self, state):
        return self.net(state)


class HardCoded(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.net = mlp(4, 256, 256, 20)

    def forward(self, state):
        return self.net(state)


class PlainList(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.layers = [nn.Linear(state_dim, hidden), nn.Linear(hidden, hidden), nn.Linear(hidden, action_dim)]

    def forward(self, state):
        x = torch.relu(self.layers[0](state))
        return torch.sigmoid(self.layers[2](torch.relu(self.layers[1](x))))


class NoDefaults(nn.Module):
    def __init__(self, state_dim, action_dim, hidden):
        super().__init__()
        self.net = mlp(state_dim, hidden, hidden, action_dim)

    def forward(self, state):
        return self.net(state)


class HiddenDim(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden_dim=256):
        super().__init__()
        self.net = mlp(state_dim, hidden_dim, hidden_dim, action_dim)

    def forward(self, state):
        return self.net(state)


class LayerClass(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.fc1, self.fc2 = nn.Linear(state_dim, hidden), nn.Linear(hidden, hidden)
        self.fc3, self.relu = nn.Linear(hidden, action_dim), nn.ReLU

    def forward(self, state):
        return torch.sigmoid(self.fc3(self.relu(self.fc2(self.relu(self.fc1(state))))))


class Separate(nn.Module):
    """Right, written differently: separate layers chained by hand with torch functions."""

    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.fc1 = nn.Linear(state_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.out = nn.Linear(hidden, action_dim)

    def forward(self, state):
        x = torch.relu(self.fc1(state))
        x = F.relu(self.fc2(x))
        return torch.sigmoid(self.out(x))


class SkipsLayer(Separate):
    def forward(self, state):
        return torch.sigmoid(self.out(torch.relu(self.fc1(state))))


class ModuleListPolicy(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        sizes = [state_dim, hidden, hidden, action_dim]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))

    def forward(self, state):
        x = state
        for layer in self.layers[:-1]:
            x = F.relu(layer(x))
        return self.layers[-1](x).sigmoid()


def _no_grad_forward(self, state):
    with torch.no_grad():
        return self.net(state)


def _numpy_inside(self, state):
    x = np.maximum(self.net[0](state), 0)
    return self.net[2:](torch.as_tensor(x))


def initialised(init):
    """The reference architecture, with every parameter set by ``init`` after it is built."""

    class Custom(flappy.BCPolicy):
        def __init__(self, state_dim=4, action_dim=20, hidden=256):
            super().__init__(state_dim, action_dim, hidden)
            for p in self.parameters():
                init(p) if p.ndim > 1 or init in (nn.init.zeros_, nn.init.normal_, nn.init.uniform_) else None

    return Custom


def _in_place_forward(self, state):
    state.sub_(0.5)
    return self.net(state)


class Hidden128Default(flappy.BCPolicy):
    def __init__(self, state_dim=4, action_dim=20, hidden=128):
        super().__init__(state_dim, action_dim, hidden)


def _bn_net(s, a, h):
    return nn.Sequential(nn.Linear(s, h), nn.BatchNorm1d(h), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, a), nn.Sigmoid())


# Answers whose outputs leave [0, 1], or stay in it only by accident: the contract is a Sigmoid's (0, 1).
class ShiftedSigmoid(Separate):
    def forward(self, state):
        return torch.sigmoid(self.out(F.relu(self.fc2(F.relu(self.fc1(state)))))) - 0.5


class SoftplusOutput(Separate):
    def forward(self, state):
        return F.softplus(self.out(F.relu(self.fc2(F.relu(self.fc1(state))))))


class ClampOtherSlope(Separate):
    def forward(self, state):
        return torch.clamp(0.25 * self.out(F.relu(self.fc2(F.relu(self.fc1(state))))) + 0.5, 0, 1)


class Pixels(Separate):
    def forward(self, state):
        return torch.sigmoid(self.out(F.relu(self.fc2(F.relu(self.fc1(state)))))) * 448


class ScaledLogit(Separate):
    """Right: a Sigmoid of a rescaled last layer is still a Sigmoid of a linear map."""

    def forward(self, state):
        return torch.sigmoid(2.0 * self.out(F.relu(self.fc2(F.relu(self.fc1(state))))))


class DropoutAlwaysOn(Separate):
    def forward(self, state):
        h = F.dropout(F.relu(self.fc1(state)), 0.2)  # training=True whatever the mode
        return torch.sigmoid(self.out(F.relu(self.fc2(h))))


class LogOfState(Separate):
    def forward(self, state):
        return torch.sigmoid(self.out(F.relu(self.fc2(F.relu(self.fc1(torch.log(state)))))))


class RawParameters(nn.Module):
    """Layers as the student's own nn.Parameters: ``sizes`` says how many."""

    def __init__(self, state_dim=4, action_dim=20, hidden=256, depth=3):
        super().__init__()
        sizes = [state_dim] + [hidden] * (depth - 1) + [action_dim]
        self.weights = nn.ParameterList(nn.Parameter(torch.randn(a, b) / a**0.5) for a, b in zip(sizes, sizes[1:]))
        self.biases = nn.ParameterList(nn.Parameter(torch.zeros(b)) for b in sizes[1:])

    def forward(self, state):
        x = state
        for k, (w, b) in enumerate(zip(self.weights, self.biases)):
            x = x @ w + b
            x = torch.relu(x) if k < len(self.weights) - 1 else torch.sigmoid(x)
        return x


class RawOneHidden(RawParameters):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__(state_dim, action_dim, hidden, depth=2)


class LazyFirst(nn.Module):
    def __init__(self, state_dim=4, action_dim=20, hidden=256):
        super().__init__()
        self.net = nn.Sequential(nn.LazyLinear(hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                 nn.Linear(hidden, action_dim), nn.Sigmoid())

    def forward(self, state):
        return self.net(state)


class SquashedSigmoid(Separate):
    def forward(self, state):
        return 0.5 * torch.sigmoid(self.out(F.relu(self.fc2(F.relu(self.fc1(state)))))) + 0.25
