"""The tests every checker gets: the reference passes, the stub is "not attempted", each known mistake is
"incorrect" with its own message, right-but-different answers pass, and verdicts are deterministic."""

from __future__ import annotations

import re

import pytest


def standard_tests(check, reference, stub, wrong, right):
    """Test functions for one checker, to assign into a test module's namespace."""

    def test_the_reference_answer_is_correct():
        result = check(reference)
        assert result.status == "correct", result

    def test_the_stub_is_not_attempted_and_points_to_a_hint():
        result = check(stub)
        assert result.status == "not_attempted", result
        assert "hint(" in result.message

    @pytest.mark.parametrize("key", list(wrong))
    def test_each_mistake_is_incorrect_with_its_own_message(key):
        answer, keyword = wrong[key]
        result = check(answer)
        assert result.status == "incorrect", result
        assert keyword.lower() in result.message.lower(), result

    @pytest.mark.parametrize("key", list(right))
    def test_right_but_different_answers_are_correct(key):
        result = check(right[key])
        assert result.status == "correct", result

    def test_different_mistakes_get_different_messages():
        messages = {check(answer).message for answer, _ in wrong.values()}
        assert len(messages) >= len({keyword for _, keyword in wrong.values()})

    def test_verdicts_are_deterministic_and_free_of_noise():
        for answer in [reference, stub, *(a for a, _ in wrong.values())]:
            first, second = check(answer), check(answer)
            assert str(first) == str(second) == repr(first)
            assert first._repr_markdown_() == second._repr_markdown_()
            assert not re.search(r"0x[0-9a-f]{4,}|\d\.\d{5,}|seconds", str(first)), first

    return {name: fn for name, fn in locals().items() if name.startswith("test_")}
