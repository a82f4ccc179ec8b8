"""Exercise checkers and hints: one checker per exercise, taking the student's object.

A check cell follows every exercise cell::

    fb.checks.check_bc_policy(BCPolicy)

and shows one deterministic verdict, a :class:`CheckResult`: *correct*; *not
attempted yet* (the answer still raises ``NotImplementedError``); or
*incorrect*, naming the first thing wrong, why it matters and how to fix it,
with one concrete counterexample. A checker never raises on a wrong answer.
``hint(name)`` gives a nudge without the answer. Downstream cells take the
student's object through ``yours_or_reference`` (:mod:`flappy.checks.yours`). ``reflection(text)`` is no
checker: it shows a free-text answer next to a model answer, with no verdict.
``runs_in_lesson(check, answer)`` runs the lesson's own smallest use of an answer
(:mod:`flappy.checks.lesson`), which nbgrader's autograded tests assert too.

| checker | exercise | notebook |
|---|---|---|
| :func:`check_window_chunks` | ``window_chunks(actions, chunk=20)`` | 02 |
| :func:`check_bc_policy` | ``BCPolicy.__init__`` and ``forward`` | 03 |
| :func:`check_mse_loss` | ``mse_loss(policy, s_batch, a_batch)`` | 04 |
| :func:`check_mse_minimiser` | ``best_constant(targets)`` | 04 |
| :func:`check_trap_answers` | the trap in three answers: ``trap_answers()`` | 05 |
| :func:`reflection` | why MSE-BC crashes, in the student's words: shown next to a model answer, not graded | 05 |
| :func:`check_flow_pair` | ``flow_pair(x0, x1, t)`` | flow matching |
"""

from flappy.checks.flow import check_flow_pair
from flappy.checks.hints import HINTS, Hint, hint
from flappy.checks.lesson import runs_in_lesson
from flappy.checks.loss import check_mse_loss
from flappy.checks.minimiser import check_mse_minimiser
from flappy.checks.policy import check_bc_policy
from flappy.checks.reflection import reflection
from flappy.checks.result import STATUSES, CheckResult
from flappy.checks.trap_answers import check_trap_answers
from flappy.checks.windows import check_window_chunks
from flappy.checks.yours import NotFound, from_notebook, yours_or_reference

__all__ = [
    "HINTS",
    "NotFound",
    "STATUSES",
    "CheckResult",
    "Hint",
    "check_bc_policy",
    "check_flow_pair",
    "check_mse_loss",
    "check_mse_minimiser",
    "check_trap_answers",
    "check_window_chunks",
    "from_notebook",
    "hint",
    "reflection",
    "runs_in_lesson",
    "yours_or_reference",
]
