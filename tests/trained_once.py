"""The lesson's expensive runs, trained once a test process and shared: flappy.figures' own cache.

``flappy.figures.runs()`` (BC on easy and hard, seed 0) and ``escape_runs()``
(flow matching on hard, DAgger with each relabeller) are ``functools.cache``d.
The figure check draws from them, and the tests of flow matching and DAgger
ask the same recipes with the same arguments, so under pytest-xdist they all
run in one group on one worker: flow matching and BC on hard are trained once
a run, not three times. A test in the group states which recipe call its run
equals; the DAgger test runs ``dagger_recipe`` itself (the recipe is what it
tests) and checks that every round equals the shared run's.
"""

import pytest

TRAINED_ONCE = "trained once: flappy.figures.runs and escape_runs"
in_the_group = pytest.mark.xdist_group(TRAINED_ONCE)
