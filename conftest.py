"""Settings for the kernels that nbval starts to re-execute the lecture notebooks.

At the repository root rather than in notebooks/, so that the folder students
open in JupyterLab holds only the lessons.

The kernel inherits this process's environment, so what is set here holds
inside every notebook run by ``pytest`` (``make test``), and nowhere else.
"""

import os


def pytest_configure(config):
    # A progress bar writes to stderr, which nbval would compare; turn it off.
    os.environ.setdefault("TQDM_DISABLE", "1")
    # Plots render through the inline backend as PNG, which nbval does not compare.
    os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")
