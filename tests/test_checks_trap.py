"""check_trap_answers grades three checkable answers with feedback per wrong one; reflection shows free text
next to a model answer and never judges it."""

from __future__ import annotations

import sys

import pytest

from flappy import checks
from flappy.checks.reflection import MODEL_ANSWER, Reflection


def trap_ref():
    return {"a": "B", "b": 225, "c": "C"}


def trap_stub():
    raise NotImplementedError('Exercise 5.1: return {"a": "<letter>", "b": <height in px>, "c": "<letter>"}')


RIGHT_TRAP = {
    "function": (trap_ref,),
    "dict": ({"a": "B", "b": 225, "c": "C"},),
    "three_values": ("B", 225, "C"),
    "lower_case_and_punctuation": ({"a": "b.", "b": 225.0, "c": "(c)"},),
    "letter_with_words": ({"a": "B) two modes", "b": "225 px", "c": "C: the wall"},),
    "option_text": ({"a": checks.trap_answers.QUESTIONS["a"]["B"], "b": 225, "c": "c"},),
    "rounded": ({"a": "B", "b": 224, "c": "C"},),
    "fraction_of_the_screen": ({"a": "B", "b": 0.5, "c": "C"},),
    "fraction_exact": ({"a": "B", "b": 225 / 448, "c": "C"},),
    "tuple": (("B", "225", "C"),),
    "numpy_number": ({"a": "B", "b": __import__("numpy").float32(225), "c": "C"},),
    # as students write them: a letter with its reason around it, a number with its unit and reason
    "letter_dash_reason": ({"a": "B - two modes", "b": 225, "c": "C"},),
    "letter_then_bracket": ({"a": "B", "b": 225, "c": "C (into the wall)"},),
    "number_unit_and_reason": ({"a": "B", "b": "225 px, the mean of 150 and 300", "c": "C"},),
    "reason_first_then_px": ({"a": "B", "b": "the mean of 150 and 300, so 225px", "c": "C"},),
    "number_then_reason": ({"a": "B", "b": "225, the mean of 150 and 300", "c": "C"},),
    "sentence_naming_the_letter": ({"a": "I think it is B", "b": 225, "c": "Option C."},),
    "all_written_out": ({"a": "B - two modes", "b": "225 px, the mean of 150 and 300", "c": "C (into the wall)"},),
}
WRONG_TRAP = {
    "deterministic_expert": ({"a": "A", "b": 225, "c": "C"}, "(a) A is wrong: The hard-mode expert's choice"),
    "noisy_expert": ({"a": "C", "b": 225, "c": "C"}, "not spread evenly"),
    "expert_hits_the_wall": ({"a": "D", "b": 225, "c": "C"}, "No expert chunk ends in the wall"),
    "one_opening": ({"a": "B", "b": 150, "c": "C"}, "centre of one opening"),
    "the_other_opening": ({"a": "B", "b": 300, "c": "C"}, "centre of one opening"),
    "half_the_distance": ({"a": "B", "b": 75, "c": "C"}, "half the distance"),
    "the_sum": ({"a": "B", "b": 450, "c": "C"}, "the sum"),
    "between_but_not_the_mean": ({"a": "B", "b": 200, "c": "C"}, "favours neither"),
    "off_screen": ({"a": "B", "b": 1000, "c": "C"}, "outside the range"),
    "through_the_upper": ({"a": "B", "b": 225, "c": "A"}, "inside the upper one"),
    "through_the_lower": ({"a": "B", "b": 225, "c": "B"}, "inside the lower one"),
    "random_opening": ({"a": "B", "b": 225, "c": "D"}, "deterministic"),
    "all_wrong": ({"a": "A", "b": 150, "c": "D"}, "0 of your 3 answers are right"),
    "wrong_with_its_reason": ({"a": "B - two modes", "b": "150 px, the upper opening", "c": "C"}, "centre of one"),
    "wrong_letter_in_words": ({"a": "A (always the upper)", "b": 225, "c": "C"}, "(a) A is wrong"),
    # the right letter with another option's reason: a TA gives no point
    "right_letter_random_reason": ({"a": "B", "b": 225, "c": "C: through one of the two openings, chosen at random"},
                                   "your words give D's reason"),
    "right_letter_noisy_reason": ({"a": "B, they are spread evenly: the expert is noisy", "b": 225, "c": "C"},
                                  "your words give C's reason"),
    "missing_key": ({"a": "B", "b": 225}, 'keys "a", "b" and "c"'),
    "two_values": (("B", 225), "got 2 values"),
    "raises": (lambda: 1 / 0, "ZeroDivisionError"),
    "exits": (lambda: sys.exit(2), "SystemExit"),
}
NOT_ATTEMPTED_TRAP = {
    "stub": (trap_stub,),
    "nones": ({"a": None, "b": None, "c": None},),
    "ellipsis": (..., ..., ...),
    "one_empty": ({"a": "B", "b": 225, "c": ""},),
    "placeholder_letters": ({"a": "<letter>", "b": 225, "c": "<letter>"},),
    "words_not_a_letter": ({"a": "two modes", "b": 225, "c": "C"},),
    "height_in_words": ({"a": "B", "b": "two hundred", "c": "C"},),
}


@pytest.mark.parametrize("key", RIGHT_TRAP)
def test_right_answers_in_any_form_are_correct(key):
    result = checks.check_trap_answers(*RIGHT_TRAP[key])
    assert result.status == "correct", result


@pytest.mark.parametrize("key", WRONG_TRAP)
def test_each_wrong_answer_gets_its_own_feedback(key):
    answer, keyword = WRONG_TRAP[key]
    result = checks.check_trap_answers(answer)
    assert result.status == "incorrect", result
    assert keyword.lower() in result.message.lower(), result


@pytest.mark.parametrize("key", NOT_ATTEMPTED_TRAP)
def test_stubs_and_answers_in_the_wrong_form_are_not_attempted_never_wrong(key):
    result = checks.check_trap_answers(*NOT_ATTEMPTED_TRAP[key])
    assert result.status == "not_attempted", result
    assert "hint(" in result.message


def test_every_unreadable_answer_is_named_at_once_with_the_wrong_ones():
    result = checks.check_trap_answers({"a": "two modes", "b": "two hundred", "c": "<letter>"})
    assert result.status == "not_attempted", result
    assert "3 of your 3 answers cannot be read" in result.message
    assert all(f"({q})" in result.message for q in "abc"), result
    mixed = checks.check_trap_answers({"a": "the expert", "b": 150, "c": "D"})
    assert mixed.status == "not_attempted" and "(a)" in mixed.message, mixed
    assert "(b) 150 px is wrong" in mixed.message and "(c) D is wrong" in mixed.message, mixed


def test_every_wrong_answer_is_named_not_only_the_first():
    message = checks.check_trap_answers({"a": "A", "b": 150, "c": "D"}).message
    assert "(a) A is wrong" in message and "(b) 150 px is wrong" in message and "(c) D is wrong" in message


REFLECTIONS = {
    "model": MODEL_ANSWER,
    "negated": "The data is not multimodal, the expert always takes the same gap. MSE does not average "
    "anything. The bird crashes into the floor, not the wall.",
    "roles_swapped": "The policy is multimodal and the expert averages, so the bird hits the wall.",
    "own_words": "The midpoint is pipe, not gap, so the episode ends in a collision.",
    "lines": ["Two modes in the data.", "MSE takes their mean.", "That is the wall."],
}


@pytest.mark.parametrize("key", REFLECTIONS)
def test_a_reflection_is_shown_next_to_the_model_answer_with_no_verdict(key):
    shown = checks.reflection(REFLECTIONS[key])
    assert isinstance(shown, Reflection), shown
    text, markdown = str(shown), shown._repr_markdown_()
    assert MODEL_ANSWER in text and MODEL_ANSWER in markdown
    assert "not graded" in text
    for verdict in ("correct", "incorrect", "wrong", "\u2705", "\u274c"):
        assert verdict not in text.lower().replace(MODEL_ANSWER.lower(), ""), (verdict, text)
    assert str(shown) == str(checks.reflection(REFLECTIONS[key]))


@pytest.mark.parametrize("text", ["", "   ", None, 42, "Your answer here. (Exercise 5.2: why)",
                                  '\nYour answer here. (Exercise 5.2: why MSE-trained BC fails)\n',
                                  'raise NotImplementedError("Exercise 5.2")', ["", ""]])
def test_an_empty_or_placeholder_reflection_is_not_attempted(text):
    result = checks.reflection(text)
    assert isinstance(result, checks.CheckResult) and result.status == "not_attempted", result


@pytest.mark.parametrize("text", [
    "Your answer here. (Exercise 5.2: why MSE-trained BC fails) From one state the expert goes to either opening.",
    "\n# YOUR CODE HERE\nraise NotImplementedError() The expert is bimodal, MSE averages it into the wall.\n",
    "**Your answer here.** (Exercise 5.2: why) Two modes, their mean is the wall.",
])
def test_a_reflection_typed_after_the_placeholder_counts(text):
    shown = checks.reflection(text)
    assert isinstance(shown, Reflection), shown
    assert "answer here" not in shown.text.lower() and "notimplemented" not in shown.text.lower()
    assert len(shown.text.split()) >= 5


def test_the_writeup_checker_is_gone():
    assert not hasattr(checks, "check_writeup") and "writeup" not in checks.HINTS
