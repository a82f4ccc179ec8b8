"""Two public torch settings that make tiny nets fast on a laptop CPU.

Introduced in notebook 05, used by :func:`flappy.train.train` and
:func:`flappy.evaluate.evaluate`. Both are restored when the call ends, so a
notebook's own torch settings are never changed behind its back.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch


def _flushing_denormals() -> bool:
    """Whether this thread's CPU treats float32 values below ~1.2e-38 as zero."""
    return torch.tensor(1e-39, dtype=torch.float32).item() == 0.0


@contextmanager
def small_net_cpu() -> Iterator[None]:
    """Run torch on one thread with denormal floats flushed to zero, then restore both.

    - One thread: for nets this small, waking a thread pool costs more than the
      arithmetic, and on a laptop that is busy elsewhere (a browser, a video
      call) several threads fight over the cores.
    - Denormals flushed (``torch.set_flush_denormal``): Adam's running mean of
      squared gradients makes values below ~1.2e-38 for weights whose gradient
      has all but vanished, and on x86 CPUs each operation on one is slow. They
      are ~1e-30 below anything that moves a weight (Adam's eps is 1e-8). A
      no-op where the CPU cannot flush.
    """
    threads, flushing = torch.get_num_threads(), _flushing_denormals()
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(flushing)
        torch.set_num_threads(threads)
