"""Checker of Exercise 5.1 (notebook 05): the multimodality trap in three checkable answers.

(a) what the expert's chunks do from one state at a double pipe: a letter;
(b) where the chunk of an MSE-trained policy ends there: a height in px;
(c) where that steers the bird: a letter.

The geometry is hard mode's: openings 75 px tall whose centres are 150 px apart,
here at y = 150 and 300 px on a 448 px screen (y grows downwards). MSE predicts
the mean of the expert's targets, 225 px: the centre of the wall between the
openings, which spans 187.5 to 262.5 px. Every wrong answer gets its own
feedback. The free-text explanation is not graded here: :mod:`flappy.checks.reflection`.
"""

from __future__ import annotations

import re
from typing import Any

from flappy.checks.result import Incorrect, NotAttempted, call, checker, kind

SCREEN, UPPER, LOWER, HALF_GAP = 448, 150.0, 300.0, 37.5  # px
MEAN = (UPPER + LOWER) / 2  # 225 px, the wall's centre
TOLERANCE = 3.0  # px: a rounded 225 or 0.5 of the screen (224 px) is the same answer

QUESTIONS = {
    "a": {
        "A": "they all end at the upper opening: the expert is deterministic",
        "B": "some end at the upper opening and some at the lower one: two modes",
        "C": "they are spread evenly over the heights between the openings: the expert is noisy",
        "D": "they end at the wall between the two openings",
    },
    "c": {
        "A": "through the upper opening",
        "B": "through the lower opening",
        "C": "into the wall between the two openings, where it crashes",
        "D": "through one of the two openings, chosen at random as the expert does",
    },
}
RIGHT = {"a": "B", "c": "C"}
_FEEDBACK = {
    ("a", "A"): "The hard-mode expert's choice of opening is a coin flip that is not in the state: the plot "
    "'One state, three chunks' shows chunks from one state ending at both openings. Always the same opening "
    "is what DAgger's relabeller does in notebook 06, not the demonstrations' expert.",
    ("a", "C"): "The chunks are not spread evenly: they cluster at the two openings, with none in between (see "
    "'Over every commit state'). Two clusters, two modes.",
    ("a", "D"): "No expert chunk ends in the wall: the expert always flies through an opening. The wall is where "
    "BC's chunks end, which (b) and (c) are about.",
    ("c", "A"): "The prediction is the one height of (b), the same every time the bird reaches this state. Each "
    "opening spans only 37.5 px above and below its centre: is your (b) inside the upper one?",
    ("c", "D"): "A policy trained with MSE is deterministic: from one state it always predicts the same chunk, "
    "the average of (b), and picks nothing at random. Sampling one mode is what flow matching adds in notebook 06.",
}
_FEEDBACK[("c", "B")] = _FEEDBACK[("c", "A")].replace("upper one", "lower one")
_EMPTY = (None, ..., "")
_LETTER = re.compile(r"^\s*\(?\s*(?:option\s+|answer\s+)?([a-d])\s*(?:[).:,]|$)", re.IGNORECASE)
_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?", re.IGNORECASE)


def _answers(args: tuple[Any, ...]) -> dict[str, Any]:
    """``(a, b, c)``, a dict ``{"a":, "b":, "c":}``, a tuple of three, or a function returning either."""
    if len(args) == 1 and callable(args[0]) and not isinstance(args[0], type):
        args = (call(args[0], what="`trap_answers()`"),)
    if len(args) == 1 and isinstance(args[0], dict):
        given = {str(k).lower().strip("() "): v for k, v in args[0].items()}
        if not set(given) >= {"a", "b", "c"}:
            raise Incorrect(
                f"Your answers have the keys {', '.join(repr(k) for k in sorted(given)) or 'none'}; return one "
                'dict with the keys "a", "b" and "c": `{"a": ..., "b": ..., "c": ...}`.'
            )
        return {key: given[key] for key in "abc"}
    if len(args) == 1 and isinstance(args[0], (tuple, list)):
        args = tuple(args[0])
    if len(args) != 3:
        got = kind(args[0]) if len(args) == 1 else f"{len(args)} values"
        raise Incorrect(
            f'Give your three answers, `{{"a": ..., "b": ..., "c": ...}}` (or `check_trap_answers(a, b, c)`); '
            f"got {got}."
        )
    return dict(zip("abc", args))


def _letter(question: str, answer: Any) -> str:
    options = QUESTIONS[question]
    if isinstance(answer, str):
        match = _LETTER.match(answer)
        if match:
            return match[1].upper()
        for letter, text in options.items():  # the option's own words, pasted
            if answer.strip().lower().rstrip(".") == text.lower():
                return letter
    raise NotAttempted(  # a format to fix, not a wrong idea: no verdict on it
        f"({question}): your answer is {kind(answer) if not isinstance(answer, str) else repr(answer[:30])}, not "
        f"one of the letters {', '.join(options)}; answer with the letter alone, as a string such as \"A\"."
    )


def _height(answer: Any) -> tuple[float, str]:
    """The answer to (b) in px, and a note when it was given as a fraction of the screen height."""
    value: float | None = None
    if isinstance(answer, (int, float)) and not isinstance(answer, bool):
        value = float(answer)
    elif isinstance(answer, str) and len(_NUMBER.findall(answer)) == 1:
        value = float(_NUMBER.findall(answer)[0])
    else:
        try:
            value = float(answer)  # numpy and torch scalars
        except (TypeError, ValueError, RuntimeError):
            value = None
    if value is None or value != value or value in (float("inf"), float("-inf")):
        raise NotAttempted(f"(b): your answer is {kind(answer)}; give one number, the height in px, such as 100.")
    if 0 < value <= 1 and not (isinstance(answer, str) and "px" in answer.lower()):
        return value * SCREEN, f" (you gave a fraction of the screen height: {value:g} x {SCREEN} px)"
    return value, ""


def _height_feedback(px: float) -> str | None:
    if abs(px - MEAN) <= TOLERANCE:
        return None
    if min(abs(px - UPPER), abs(px - LOWER)) <= TOLERANCE:
        return (
            f"{px:g} px is the centre of one opening: where a policy that commits to one mode ends. MSE cannot "
            "commit: the constant that minimises the squared error to targets of which half are 150 and half "
            "300 is their mean (Exercise 4.2), not either of them."
        )
    if abs(px - (LOWER - UPPER) / 2) <= TOLERANCE:
        return (
            "75 px is half the distance between the two centres, not a height on the screen; the prediction is "
            "a height between 150 and 300 px."
        )
    if abs(px - (UPPER + LOWER)) <= TOLERANCE:
        return f"{px:g} px is the sum of the two targets; the best constant under MSE is their mean."
    if UPPER < px < LOWER:
        return (
            f"{px:g} px lies between the openings, but with half the chunks at each one the minimiser of the "
            "squared error favours neither: it is the mean of the targets, weighted by how often each occurs."
        )
    return (
        f"{px:g} px is outside the range of the targets (150 to 300 px); the constant that minimises the mean "
        "squared error is their mean, which lies between them."
    )


def _is_empty(value: Any) -> bool:
    return value is None or value is ... or (isinstance(value, str) and not value.strip())


@checker("trap_answers", "trap_answers")
def check_trap_answers(*args: Any) -> str:
    """Check the three answers of Exercise 5.1: ``check_trap_answers(trap_answers)`` or ``(a, b, c)``."""
    answers = _answers(args)
    empty = [key for key, value in answers.items() if _is_empty(value)]
    if empty:
        raise NotAttempted(
            f"Answer{'s' * (len(empty) > 1)} ({'), ('.join(empty)}) still empty: give a letter for (a) and (c) "
            "and a height in px for (b)."
        )
    letters = {question: _letter(question, answers[question]) for question in "ac"}
    px, note = _height(answers["b"])
    feedback = {question: _FEEDBACK.get((question, letter)) for question, letter in letters.items()}
    feedback["b"] = _height_feedback(px)
    shown = {"a": letters["a"], "b": f"{px:g} px", "c": letters["c"]}
    problems = [f"({q}) {shown[q]} is wrong: {feedback[q]}" for q in "abc" if feedback[q]]
    if problems:
        right = 3 - len(problems)
        raise Incorrect(f"{right} of your 3 answers {'is' if right == 1 else 'are'} right. " + " ".join(problems))
    return (
        f"From one state the expert's chunks end at either opening (two modes); MSE predicts their mean, "
        f"{MEAN:g} px{note}, the centre of the wall between the openings (each spans only {HALF_GAP:g} px around "
        "its centre), so the policy steers the bird into the wall, every time."
    )
