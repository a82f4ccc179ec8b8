"""Checker of Exercise 6.1 (notebook 06): the multimodality trap in three checkable answers.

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
    "is what DAgger's relabeller does in the last notebook, 'Escaping the trap', not the demonstrations' expert.",
    ("a", "C"): "The chunks are not spread evenly: they cluster at the two openings, with none in between (see "
    "'Over every commit state'). Two clusters, two modes.",
    ("a", "D"): "No expert chunk ends in the wall: the expert always flies through an opening. The wall is where "
    "BC's chunks end, which (b) and (c) are about.",
    ("c", "A"): "The prediction is the one height of (b), the same every time the bird reaches this state. Each "
    "opening spans only 37.5 px above and below its centre: is your (b) inside the upper one?",
    ("c", "D"): "A policy trained with MSE is deterministic: from one state it always predicts the same chunk, "
    "the average of (b), and picks nothing at random. Sampling one mode is what flow matching adds in 'Escaping "
    "the trap'.",
}
_FEEDBACK[("c", "B")] = _FEEDBACK[("c", "A")].replace("upper one", "lower one")
_EMPTY = (None, ..., "")
# A letter however it is written around: "B", "b.", "(c)", "B) two modes", "B - two modes", "C (into the wall)",
# "Option B", "answer: C"; then a capital letter standing alone anywhere ("I think B").
_LETTER = re.compile(
    r"^\s*(?:(?:option|answer|choice)\s*:?\s*)?[(\[]?\s*([a-d])\s*(?:[)\].:,;=(\u2013\u2014-]|$)", re.IGNORECASE
)
_CAPITAL_THEN_WORDS = re.compile(r"^\s*([A-D])\s+\S")
_ALONE = re.compile(r"(?<![\w'\u2019])([A-D])(?![\w'\u2019])")
_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?", re.IGNORECASE)
_PX = re.compile(r"([-+]?(?:\d+(?:\.\d*)?|\.\d+))\s*(?:px|pixels?)\b", re.IGNORECASE)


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


def _letter(question: str, answer: Any) -> str | None:
    """The letter the student chose for ``question``, however it is written around; None if there is none."""
    options = QUESTIONS[question]
    if not isinstance(answer, str):
        return None
    for pattern in (_LETTER, _CAPITAL_THEN_WORDS):
        match = pattern.match(answer)
        if match:
            return match[1].upper()
    alone = set(_ALONE.findall(answer))
    if len(alone) == 1:
        return alone.pop()
    text = answer.strip().lower().rstrip(".")
    chosen = {letter for letter, option in options.items() if option.lower() in text}
    return chosen.pop() if len(chosen) == 1 else None


_STOP = frozenset("""a an and answer are as at be because by choice for from i in is it its letter my of on option
or so than that the their them then they think this to was with""".split())


def _words(text: str) -> set[str]:
    """The content words of ``text``, lower-case, a plural's s dropped: what a reason says, not how."""
    words = (word.lower() for word in re.findall(r"[A-Za-z]+", text))
    return {word[:-1] if len(word) > 3 and word.endswith("s") else word for word in words} - _STOP - set("abcd")


def _contradiction(question: str, letter: str, answer: Any) -> str | None:
    """Feedback when the words around a letter give another option's reason ("C: through one opening at random"):
    a TA gives no point for the right letter with the wrong idea. None when the words fit the letter, or are few."""
    if not isinstance(answer, str):
        return None
    said = _words(answer)
    fit = {option: len(said & _words(text)) for option, text in QUESTIONS[question].items()}
    other = max((o for o in fit if o != letter), key=fit.get)
    if fit[other] - fit[letter] < 2:
        return None
    return (f"your letter is {letter}, but your words give {other}'s reason ({QUESTIONS[question][other]!r}). "
            f"Keep the letter and the reason that goes with it, or the letter alone.")


def _unread_letter(question: str, answer: Any) -> str:
    shown = kind(answer) if not isinstance(answer, str) else repr(answer[:40])
    return (
        f"({question}) {shown} names none of the letters {', '.join(QUESTIONS[question])}; start it with the "
        'letter you choose, such as "B"'
    )


def _height(answer: Any) -> tuple[float | None, str]:
    """The answer to (b) in px (None if no number can be read), and a note when it was a fraction of the screen."""
    value: float | None = None
    if isinstance(answer, (int, float)) and not isinstance(answer, bool):
        value = float(answer)
    elif isinstance(answer, str):
        with_unit, numbers = _PX.findall(answer), _NUMBER.findall(answer)
        if with_unit:  # "225 px, the mean of 150 and 300": the number the unit belongs to
            value = float(with_unit[0])
        elif numbers:  # "225, the mean of 150 and 300": the answer comes first, the reason after it
            value = float(numbers[0])
    else:
        try:
            value = float(answer)  # numpy and torch scalars
        except (TypeError, ValueError, RuntimeError):
            value = None
    if value is None or value != value or value in (float("inf"), float("-inf")):
        return None, ""
    if 0 < value <= 1 and not (isinstance(answer, str) and _PX.search(answer)):
        return value * SCREEN, f" (you gave a fraction of the screen height: {value:g} x {SCREEN} px)"
    return value, ""


def _height_feedback(px: float) -> str | None:
    if abs(px - MEAN) <= TOLERANCE:
        return None
    if min(abs(px - UPPER), abs(px - LOWER)) <= TOLERANCE:
        return (
            f"{px:g} px is the centre of one opening: where a policy that commits to one mode ends. MSE cannot "
            "commit: the constant that minimises the squared error to targets of which half are 150 and half "
            "300 is their mean (the `best_constant` exercise), not either of them."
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
    """Check the three answers of Exercise 6.1: ``check_trap_answers(trap_answers)`` or ``(a, b, c)``.

    Every answer is read and judged, and every problem is named at once: a format
    to fix ("not attempted yet", no verdict on the idea) and a wrong idea alike.
    """
    answers = _answers(args)
    unread: list[str] = []  # answers in a form that names no answer yet
    letters: dict[str, str | None] = {}
    for question in "ac":
        if _is_empty(answers[question]):
            unread.append(f"({question}) is still empty: give a letter")
            letters[question] = None
            continue
        letters[question] = _letter(question, answers[question])
        if letters[question] is None:
            unread.append(_unread_letter(question, answers[question]))
    px, note = (None, "") if _is_empty(answers["b"]) else _height(answers["b"])
    if px is None:
        unread.insert(1 if len(unread) and unread[0].startswith("(a)") else 0, (
            "(b) is still empty: give a height in px, such as 100" if _is_empty(answers["b"]) else
            f"(b) {kind(answers['b']) if not isinstance(answers['b'], str) else repr(answers['b'][:40])} holds "
            "no number; give one number, the height in px, such as 100"
        ))
    feedback = {question: _FEEDBACK.get((question, letter)) or _contradiction(question, letter, answers[question])
                for question, letter in letters.items() if letter}
    if px is not None:
        feedback["b"] = _height_feedback(px)
    shown = {"a": letters["a"], "b": None if px is None else f"{px:g} px", "c": letters["c"]}
    problems = [f"({q}) {shown[q]} is wrong: {feedback[q]}" for q in "abc" if feedback.get(q)]
    if unread:
        also = f" Of the answers that can be read: {' '.join(problems)}" if problems else ""
        raise NotAttempted(
            f"{len(unread)} of your 3 answers cannot be read yet: {'; '.join(unread)}.{also}"
        )
    if problems:
        right = 3 - len(problems)
        raise Incorrect(f"{right} of your 3 answers {'is' if right == 1 else 'are'} right. " + " ".join(problems))
    return (
        f"From one state the expert's chunks end at either opening (two modes); MSE predicts their mean, "
        f"{MEAN:g} px{note}, the centre of the wall between the openings (each spans only {HALF_GAP:g} px around "
        "its centre), so the policy steers the bird into the wall, every time."
    )
