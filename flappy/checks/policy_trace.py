"""What sits between the BC policy's layers, read from the values that flow through them.

The checker redraws the student's weights from a fixed seed (each torch layer's
own ``reset_parameters``, as ``fb.train(..., reinit=True)`` does), so that a
custom initialisation never changes the verdict. Then it records the input and
output of every weight layer on a batch of states and names the function that
maps one layer's output to the next one's input, and the last one's output to
the policy's output: ReLU, Sigmoid, nothing at all, a clamp... Each junction is
judged on its own, so a single missing ReLU is found even though the network
as a whole is nonlinear.

A weight layer is what the module computes, whatever it is built from: every
``F.linear``, ``@``, ``matmul``, ``mm`` or ``addmm`` of a batch with a 2-D
parameter of the policy (an ``nn.Linear``, an ``nn.LazyLinear``, or an
``nn.Parameter`` of the student's own, transposed or not), with the bias that
is added to its result next. It is read with a public torch API,
``torch.overrides.TorchFunctionMode``, which sees every torch call of ``forward``.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn
from torch.overrides import TorchFunctionMode

from flappy.checks.result import SEED

Function = Callable[[torch.Tensor], torch.Tensor]
Calls = list[tuple[torch.Tensor, torch.Tensor]]  # each Linear's (input, output), in call order


def redraw(policy: nn.Module) -> None:
    """Redraw every torch layer's parameters from ``SEED`` with torch's own ``reset_parameters``.

    A subclass's own ``reset_parameters`` (a custom init) is skipped: the one of
    the first torch class in its MRO is used. Layers without one keep theirs.
    """
    with torch.random.fork_rng(devices=[]), torch.no_grad():
        torch.manual_seed(SEED)
        for module in policy.modules():
            reset = next(
                (
                    vars(base)["reset_parameters"]
                    for base in type(module).__mro__
                    if base.__module__.startswith("torch.") and "reset_parameters" in vars(base)
                ),
                None,
            )
            if reset is not None:
                try:
                    reset(module)
                except Exception:  # a layer that cannot redraw keeps its weights
                    pass


_PRODUCTS = ("linear", "matmul", "mm", "__matmul__", "__rmatmul__", "addmm")
_ADDS = ("add", "__add__", "__radd__", "add_", "__iadd__")


def _storage(t: object) -> int | None:
    try:
        return t.untyped_storage().data_ptr() if isinstance(t, torch.Tensor) else None
    except (RuntimeError, ValueError, NotImplementedError):  # an uninitialised (lazy) parameter
        return None


class _Recorder(TorchFunctionMode):
    """Records each product of a batch with one of ``policy``'s 2-D parameters, and the bias added to it."""

    def __init__(self, policy: nn.Module):
        super().__init__()
        self.policy = policy
        self.calls: list[list] = []  # [input, output (copies, before any in-place change), weight, output tensor]
        self.last: dict[int, int] = {}  # id of a recorded output -> its call's index (kept alive in calls)

    def _weights(self) -> dict[int | None, torch.Tensor]:
        return {_storage(p): p for p in self.policy.parameters() if _storage(p) is not None and p.dim() == 2}

    def __torch_function__(self, func, types, args=(), kwargs=None):  # noqa: ANN001  (torch's protocol)
        kwargs = kwargs or {}
        out = func(*args, **kwargs)
        name = getattr(func, "__name__", "")
        if not isinstance(out, torch.Tensor):
            return out
        tensors = [a for a in (*args, *kwargs.values()) if isinstance(a, torch.Tensor)]
        if name in _PRODUCTS:
            weights = self._weights()
            weight = next((t for t in tensors if t.dim() == 2 and _storage(t) in weights), None)
            data = args[1] if name == "addmm" and len(args) > 1 else next(
                (t for t in tensors if t is not weight), None
            )
            if weight is not None and isinstance(data, torch.Tensor) and _storage(data) not in weights:
                self.calls.append([data.detach().double(), out.detach().double(), _storage(weight), out])
                self.last[id(out)] = len(self.calls) - 1
        elif name in _ADDS and len(tensors) == 2:
            for made, bias in (tensors, tensors[::-1]):
                index = self.last.get(id(made))
                if index is not None and self.calls[index][3] is made and bias.dim() <= 1:
                    self.calls[index][1:] = [out.detach().double(), self.calls[index][2], out]  # x @ W + b
                    self.last[id(out)] = index
                    break
        return out


def trace(policy: nn.Module, run: Callable[[], object]) -> tuple[Calls, int]:
    """``run()`` with every weight layer recorded: its ``(input, output)`` in call order, and how many layers.

    The number of layers is the number of different weight matrices used.
    """
    recorder = _Recorder(policy)
    with recorder:
        run()
    calls = [(x, y) for x, y, _, _ in recorder.calls]
    return calls, len({weight for _, _, weight, _ in recorder.calls})


def layer_sizes(policy: nn.Module, batch: torch.Tensor, run: Callable[[], object]) -> list[tuple[int, int]]:
    """``(inputs, outputs)`` of each weight layer, in call order, as ``run()`` (a forward pass) uses them."""
    calls, _ = trace(policy, run)
    return [(int(x.shape[-1]), int(y.shape[-1])) for x, y in calls]


def _leaky(z: torch.Tensor, x: torch.Tensor) -> bool:
    negative, positive = z < -1e-3, z > 1e-3
    if not negative.any() or not torch.allclose(x[positive], z[positive], rtol=1e-4, atol=1e-5):
        return False
    slope = x[negative] / z[negative]
    return bool(0 < slope.mean() < 1 and torch.allclose(slope, slope.mean().expand_as(slope), atol=1e-4))


def _affine(z: torch.Tensor, x: torch.Tensor) -> bool:
    """Whether each column of ``x`` is ``a * z + b`` of the same column of ``z`` (nothing, or a BatchNorm)."""
    if z.shape != x.shape or z.ndim != 2 or len(z) < 3:
        return False
    zc, xc = z - z.mean(0), x - x.mean(0)
    var = zc.pow(2).mean(0)
    slope = torch.where(var > 1e-12, (zc * xc).mean(0) / var.clamp_min(1e-12), torch.zeros_like(var))
    residual = (xc - slope * zc).abs().max()
    return bool(residual <= 1e-4 * (1 + x.abs().max()))


HIDDEN_FUNCTIONS: dict[str, Function] = {
    "ReLU": torch.relu,
    "GELU": F.gelu,
    "GELU (tanh)": lambda z: F.gelu(z, approximate="tanh"),
    "ELU": F.elu,
    "SiLU": F.silu,
    "Mish": F.mish,
    "SELU": F.selu,
    "Softplus": F.softplus,
    "ReLU6": F.relu6,
    "Sigmoid": torch.sigmoid,
    "Tanh": torch.tanh,
    "Hardtanh": F.hardtanh,
    "Softsign": F.softsign,
    "Hardsigmoid": F.hardsigmoid,
    "LogSigmoid": F.logsigmoid,
}
SATURATING = ("Sigmoid", "Tanh", "Hardtanh", "Softsign", "Hardsigmoid", "LogSigmoid")

OUTPUT_FUNCTIONS: dict[str, Function] = {
    "Sigmoid": torch.sigmoid,
    "ReLU": torch.relu,
    "Tanh": torch.tanh,
    "Softmax": lambda z: torch.softmax(z, dim=-1),
    "Softmax over the batch": lambda z: torch.softmax(z, dim=0),
    "Hardsigmoid": F.hardsigmoid,
    "clamp": lambda z: z.clamp(0, 1),
    "Hardtanh": F.hardtanh,
    "Sigmoid twice": lambda z: torch.sigmoid(torch.sigmoid(z)),
    "ReLU then Sigmoid": lambda z: torch.sigmoid(torch.relu(z)),
    "Softplus": F.softplus,
    "shifted Sigmoid": lambda z: torch.sigmoid(z) - 0.5,
}


def name_of(z: torch.Tensor, x: torch.Tensor, functions: dict[str, Function]) -> str | None:
    """The function that maps ``z`` to ``x``: a name of ``functions``, ``"nothing"``, ``"scaling"``, or None.

    ``"scaling"`` is a per-feature ``a * z + b``, such as a BatchNorm: as linear as nothing at all.
    """
    if z.shape != x.shape:
        return None
    if torch.allclose(x, z, rtol=1e-4, atol=1e-5):
        return "nothing"
    for name, function in functions.items():
        if torch.allclose(x, function(z), rtol=1e-4, atol=1e-5):
            return name
    if _leaky(z, x):
        return "LeakyReLU"
    if _affine(z, x):
        return "scaling"
    return None


def junctions(calls: Calls, layers: int, out: torch.Tensor) -> list[str | None] | None:
    """The function at each junction, hidden ones first then the output's; None if the trace is not a chain.

    A chain: as many calls as Linear layers (each called once, for one batch), at
    least two, so every junction is one Linear's output meeting the next input.
    """
    if len(calls) != layers or layers < 2:
        return None
    hidden = [name_of(z, x, HIDDEN_FUNCTIONS) for (_, z), (x, _) in zip(calls, calls[1:])]
    return [*hidden, name_of(calls[-1][1], out.detach().double(), OUTPUT_FUNCTIONS)]
