"""What sits between the BC policy's layers, read from the values that flow through them.

The checker redraws the student's weights from a fixed seed (each torch layer's
own ``reset_parameters``, as ``fb.train(..., reinit=True)`` does), so that a
custom initialisation never changes the verdict. Then it records the input and
output of every ``nn.Linear`` on a batch of states and names the function that
maps one Linear's output to the next one's input, and the last one's output to
the policy's output: ReLU, Sigmoid, nothing at all, a clamp... Each junction is
judged on its own, so a single missing ReLU is found even though the network
as a whole is nonlinear.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn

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


def trace(policy: nn.Module, run: Callable[[], object]) -> tuple[Calls, int]:
    """``run()`` with every ``nn.Linear`` recorded: its ``(input, output)`` in call order, and how many Linears."""
    calls: Calls = []
    layers = [m for m in policy.modules() if isinstance(m, nn.Linear)]

    def record(module: nn.Module, args: tuple, output: torch.Tensor) -> None:
        if args and isinstance(args[0], torch.Tensor) and isinstance(output, torch.Tensor):
            calls.append((args[0].detach().double(), output.detach().double()))

    handles = [m.register_forward_hook(record) for m in layers]
    try:
        run()
    finally:
        for handle in handles:
            handle.remove()
    return calls, len(layers)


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
