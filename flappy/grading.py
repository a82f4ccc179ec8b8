"""A grading-size budget: under nbgrader the lecture's long cells run small, so a submission is cheap to grade.

nbgrader sets ``NBGRADER_EXECUTION`` (``"autograde"`` or ``"validate"``) while it
runs a notebook. Then :func:`grading_size` caps how much the lecture's long
calls do: expert episodes collected, training epochs, evaluation episodes,
DAgger rounds. Only the lecture's demonstrations get smaller: the autograded
points come from the checkers and from the lesson-use tests, which ask for no
more than these caps and so run exactly as they do outside grading. Without
``NBGRADER_EXECUTION`` nothing changes.

Introduced for the nbgrader course (``docs/nbgrader.md``).
"""

from __future__ import annotations

import os
import warnings

# What one graded run of each long call may do: enough for every lecture cell to run and print, far
# too little to teach from (the numbers then mean nothing, and the feedback says so nowhere else).
CAPS = {
    "demo_episodes": 2,  # fb.collect_demos: expert episodes (about 1,000 pairs each)
    "epochs": 2,  # fb.train
    "eval_episodes": 4,  # fb.evaluate
    "rounds": 1,  # fb.dagger
    "rollout_episodes": 2,  # fb.dagger
}


def grading() -> bool:
    """Whether nbgrader is running this notebook (``NBGRADER_EXECUTION`` is set)."""
    return bool(os.environ.get("NBGRADER_EXECUTION"))


def grading_size(name: str, value: int) -> int:
    """``value``, or at most ``CAPS[name]`` while nbgrader runs the notebook.

    Args:
        name: one of ``CAPS``.
        value: the size the caller asked for, already checked.
    """
    if name not in CAPS:
        raise ValueError(f"no grading budget for {name!r}; the budgets are {', '.join(CAPS)}")
    if not grading() or isinstance(value, bool) or not isinstance(value, int):
        return value  # the caller's own check names a value that is no size
    if value > CAPS[name] and name not in _SAID:
        _SAID.add(name)  # said once per kind of size, so a graded notebook says what ran smaller, and no more
        warnings.warn(f"grading size: {name} {value} -> {CAPS[name]} (NBGRADER_EXECUTION is set; this cell's "
                      "numbers are not the lecture's)", stacklevel=3)
    return min(value, CAPS[name])


_SAID: set[str] = set()
