"""The ungraded reflection of notebook 06 (Exercise 6.2): the student's explanation, shown next to a model answer.

Free text cannot be graded by matching words: a negated answer has all the right
words, and a right answer in the student's own words may have none of them. So
``reflection(text)`` gives no verdict at all. It shows the text and a model
answer, and asks the student to compare them against three ideas; an empty or
placeholder text is "not attempted yet". It never raises.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from flappy.checks.result import CheckResult

MODEL_ANSWER = (
    "From one and the same state at a double pipe, the expert heads for the upper opening in some episodes and "
    "for the lower one in others: its actions are bimodal. A policy trained with MSE predicts the conditional "
    "mean of the actions at each state, the average of the two branches. That average points at the wall "
    "between the two openings, so the bird flies into it and crashes."
)
IDEAS = (
    "the cause in the data: from one state, the expert's chunks go to either opening (two modes)",
    "what the loss does with it: MSE predicts their average, the conditional mean",
    "what that does to the bird: the average lies in the wall between the openings, so it crashes",
)
# What a stub puts in the cell (the student copy's and nbgrader's), removed wherever it stands: a student
# often types right after it, on the same line.
_PLACEHOLDER = re.compile(
    r"\**your answer here\.?\**\s*(?:\(exercise[^)]*\))?\.?"
    r"|#\s*your code here"
    r"|raise\s+notimplementederror\s*\([^)]*\)|raise\s+notimplementederror"
    r"|^\s*### (?:begin|end) solution.*$",
    re.IGNORECASE | re.MULTILINE,
)


@dataclass(frozen=True, repr=False)
class Reflection:
    """The student's text and the model answer, side by side; no verdict."""

    text: str

    def __str__(self) -> str:
        ideas = "; ".join(f"({i}) {idea}" for i, idea in enumerate(IDEAS, 1))
        return (
            f"reflection (not graded). Yours: \"{self.text}\" A model answer: \"{MODEL_ANSWER}\" Compare them: "
            f"does yours say {ideas}? If one is missing, add it in your own words."
        )

    def __repr__(self) -> str:
        return str(self)

    def _repr_markdown_(self) -> str:
        quoted = "\n".join(f"> {line}" if line else ">" for line in self.text.splitlines())
        ideas = "; ".join(f"({i}) {idea}" for i, idea in enumerate(IDEAS, 1))  # one paragraph: fits a slide
        return (
            "\U0001f4dd **reflection (not graded).** Yours:\n\n"
            f"{quoted}\n\nA model answer:\n\n> {MODEL_ANSWER}\n\n"
            f"Compare them: does yours say {ideas}? If one is missing, add it in your own words."
        )


def _not_attempted(message: str) -> CheckResult:
    return CheckResult("reflection", "not_attempted", message)


def reflection(text: Any = None) -> Reflection | CheckResult:
    """Show the student's explanation next to a model answer, with no verdict.

    Args:
        text: the student's 2-3 sentences (a string, or a list of lines).

    Returns:
        a :class:`Reflection` that displays both texts, or a "not attempted yet"
        :class:`CheckResult` for an empty or placeholder text.
    """
    try:
        if isinstance(text, (list, tuple)) and all(isinstance(part, str) for part in text):
            text = "\n".join(text)
        if not isinstance(text, str):
            return _not_attempted(
                "Write your explanation as a string, `reflection = \"\"\"...\"\"\"`, then run this cell again."
            )
        kept = [_PLACEHOLDER.sub("", line).strip() for line in text.splitlines()]
        shown = "\n".join(kept).strip()
        if len(re.findall(r"[^\W\d_]{2,}", shown)) < 3:
            return _not_attempted(
                "Your reflection is still empty: write 2-3 sentences in your own words in its place, then run "
                "this cell again to compare them with a model answer."
            )
        return Reflection(shown)
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # never raise on a student's text
        return _not_attempted(f"Your reflection could not be read ({type(err).__name__}); write it as a string.")
