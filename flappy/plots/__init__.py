"""The series' pictures: one module per idea a notebook teaches, on one module of drawing pieces.

| module | notebook | what it draws |
|---|---|---|
| :mod:`flappy.plots.screen` | 01 | the game's own pixels (numpy only): what ``env.render()`` returns |
| :mod:`flappy.plots.base` | all | the slide style, colours, axes, pipes, the bird, chunks; where a height lands |
| :mod:`flappy.plots.task` | 01 | the screen at one step; easy against hard pipes |
| :mod:`flappy.plots.controller` | 01 | the PD controller's step response |
| :mod:`flappy.plots.chunking` | 03 | predict 20, execute 10, re-plan |
| :mod:`flappy.plots.passages` | 02, 06, 07 | flights past a double pipe, cut out and drawn on one stage |
| :mod:`flappy.plots.losses` | 04 | MSE's and L1's best constant guess; training curves |
| :mod:`flappy.plots.trap` | 02, 05 | the expert's two branches, BC flying into the wall, crash causes |
| :mod:`flappy.plots.frames` | 05 | the episode player's frames |
| :mod:`flappy.plots.flow` | 06 | sampled chunks of a flow-matching policy |
| :mod:`flappy.plots.escape` | 06 | the branches a policy flies, DAgger's rounds, the results table |

Every plot function takes ``ax=None``, draws on it (a new figure when None) and
returns the Axes; none calls ``plt.show()`` or writes a file. A notebook names
the module: ``fb.plots.trap.plot_bc_hits_the_wall(...)``. :mod:`flappy.plots.screen` draws no
Axes: it is the game's frame as an array, which the envs' ``render()`` returns.
"""

import importlib

MODULES = ("screen", "base", "task", "controller", "chunking", "passages", "losses", "trap", "frames", "flow", "escape")


def __getattr__(name: str):
    # fb.plots.trap imports flappy.plots.trap on first use: the modules, not their names, are reached from here.
    if name in MODULES:
        return importlib.import_module(f"flappy.plots.{name}")
    raise AttributeError(f"module 'flappy.plots' has no attribute {name!r}; its modules are {', '.join(MODULES)}")
