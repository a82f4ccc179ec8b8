"""check_window_chunks wants every full window, in order, as floats, with the actions left alone."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from check_verdicts import standard_tests

import flappy
from flappy import checks


def windows_ref(actions, chunk=20):
    return np.array([actions[t : t + chunk] for t in range(len(actions) - chunk + 1)])


def windows_stub(actions, chunk=20):
    raise NotImplementedError("Exercise 2.1: window the episode")


def windows_in_place(actions, chunk=20):
    rows = windows_ref(actions.copy(), chunk)
    actions[:] = 0
    return rows


def windows_padded(actions, chunk=20):
    padded = np.concatenate([actions, np.full(chunk - 1, actions[-1])])
    return np.array([padded[t : t + chunk] for t in range(len(actions))])


def windows_size(actions, size=20):
    return windows_ref(actions, size)


def windows_stack(actions, chunk=20):
    return np.stack([actions[t : t + chunk] for t in range(len(actions) - chunk + 1)])  # raises if T < chunk


WRONG_WINDOWS = {
    "off_by_one": (
        lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(len(a) - chunk)]),
        "off-by-one",
    ),
    "misses_first": (
        lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(1, len(a) - chunk + 1)]),
        "the first one",
    ),
    "one_per_step_padded": (windows_padded, "one row per step"),
    "ragged_list": (lambda a, chunk=20: [a[t : t + chunk] for t in range(len(a))], "different lengths"),
    "transposed": (lambda a, chunk=20: windows_ref(a, chunk).T, "transposed"),
    "reverse_rows": (lambda a, chunk=20: windows_ref(a, chunk)[::-1], "reverse order"),
    "backwards_in_time": (lambda a, chunk=20: windows_ref(a, chunk)[:, ::-1], "backwards in time"),
    "chunk_plus_one": (
        lambda a, chunk=20: np.array([a[t : t + chunk + 1] for t in range(len(a) - chunk)]),
        "`chunk + 1`",
    ),
    "wrong_default": (lambda a, chunk=10: windows_ref(a, chunk), "default"),
    "flat": (lambda a, chunk=20: windows_ref(a, chunk).ravel(), "flat"),
    "in_place": (windows_in_place, "in place"),
    "no_return": (lambda a, chunk=20: None, "`None`"),
    "keyword_not_chunk": (windows_size, "named `chunk`"),
    "generator": (lambda a, chunk=20: (a[t : t + chunk] for t in range(len(a) - chunk + 1)), "only once"),
    "starts_late": (lambda a, chunk=20: windows_ref(np.roll(a, -1), chunk), "row 0"),
    "non_overlapping": (
        lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(0, len(a) - chunk + 1, chunk)]),
        "do not overlap",
    ),
    "hard_coded_20": (
        lambda a, chunk=20: np.array([a[t : t + 20] for t in range(len(a) - 20 + 1)]),
        "use the `chunk` argument, not 20",
    ),
    "hard_coded_20_reshaped": (
        lambda a, chunk=20: np.array([a[t : t + 20] for t in range(len(a) - 19)]).reshape(-1, 20),
        "your windows hold 20 actions",
    ),
    "integer_rows": (lambda a, chunk=20: windows_ref(a, chunk).astype(int), "keep the float dtype"),
    "integer_rows_and_off_by_one": (
        lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(len(a) - chunk)], dtype=np.int32),
        "your rows are integers",
    ),
}

RIGHT_WINDOWS = {
    "reference": flappy.window_chunks,
    "list_comprehension": windows_ref,
    "list_of_arrays": lambda a, chunk=20: [a[t : t + chunk] for t in range(len(a) - chunk + 1)],
    "sliding_window_view": lambda a, chunk=20: np.lib.stride_tricks.sliding_window_view(a, chunk),
    "tensor": lambda a, chunk=20: torch.as_tensor(a).unfold(0, chunk, 1),
    "stack": windows_stack,
    "list_of_lists": lambda a, chunk=20: [list(a[t : t + chunk]) for t in range(len(a) - chunk + 1)],
    "tolist": lambda a, chunk=20: [a[t : t + chunk].tolist() for t in range(len(a) - chunk + 1)],
}


def windows_sorts(actions, chunk=20):
    actions.sort()
    return windows_ref(actions, chunk)


WRONG_WINDOWS.update({
    "sorts_in_place": (windows_sorts, "in place"),
    "off_by_one_range_end": (
        lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(len(a) - chunk - 1)]).reshape(-1, chunk),
        "expected (6, 3)",
    ),
    "pads_the_tail_with_zeros": (
        lambda a, chunk=20: np.array([np.pad(a[t : t + chunk], (0, chunk - len(a[t : t + chunk])))
                                      for t in range(len(a))]),
        "one row per step",
    ),
    "exits": (lambda a, chunk=20: exit(0), "SystemExit"),
})
RIGHT_WINDOWS.update({
    "drops_the_tail_by_reshape": lambda a, chunk=20: np.array([a[t : t + chunk] for t in range(len(a) - chunk + 1)])
    .reshape(-1, chunk),
    "float64": lambda a, chunk=20: windows_ref(np.asarray(a, dtype=np.float64), chunk),
    "sorted_copy_untouched": lambda a, chunk=20: windows_ref(a.copy(), chunk),
})

globals().update(standard_tests(checks.check_window_chunks, windows_ref, windows_stub, WRONG_WINDOWS, RIGHT_WINDOWS))


def test_a_fixed_length_is_named_once_as_the_cause():
    message = checks.check_window_chunks(WRONG_WINDOWS["hard_coded_20"][0]).message
    assert "with `chunk=3` your windows hold 20 actions" in message.lower()
    assert "expected (6, 3)" not in message, "the shape is a symptom; the fixed 20 is the cause"


def windows_keyword_only(actions, *, chunk=20):
    return windows_ref(actions, chunk)


def windows_float32_strides(actions, chunk=20):
    actions = np.asarray(actions)
    rows = len(actions) - chunk + 1
    return np.lib.stride_tricks.as_strided(actions, shape=(max(rows, 0), chunk), strides=(4, 4)).copy()


def windows_none_when_exact(actions, chunk=20):
    if len(actions) <= chunk:
        return np.zeros((0, chunk), dtype=np.float32)
    return windows_ref(actions, chunk)


def windows_needs_an_array(actions, chunk=20):
    return np.lib.stride_tricks.sliding_window_view(actions.astype(np.float32), chunk).copy()


AS_THE_LESSON_CALLS_IT = {
    "keyword_only_chunk": (windows_keyword_only, "keyword-only"),
    "float32_byte_strides": (windows_float32_strides, "4 bytes per action"),
    "none_for_an_episode_exactly_chunk_long": (windows_none_when_exact, "exactly `chunk`"),
}


def test_answers_that_break_the_lessons_call_are_incorrect_with_their_cause():
    for key, (answer, words) in AS_THE_LESSON_CALLS_IT.items():
        result = checks.check_window_chunks(answer)
        assert result.status == "incorrect" and words in result.message, (key, result)


def test_the_keyword_only_answer_does_break_the_lesson():
    with pytest.raises(TypeError, match="positional"):
        flappy.collect_demos("easy", episodes=1, seed=0, window=windows_keyword_only)


def test_an_answer_that_needs_an_array_is_still_right():
    assert checks.check_window_chunks(windows_needs_an_array).correct
