"""Checker of the windowing exercise (notebook 02): an episode into action chunks.

The student writes ``window_chunks(actions, chunk=20)``: row ``t`` is
``actions[t : t + chunk]``, full windows only, ``(T - chunk + 1, chunk)``.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
import torch

from flappy.checks.result import Incorrect, StudentRaised, call, checker, fmt, kind, shape_of
from flappy.chunking import ACTION_CHUNK

_T, _CHUNK = 8, 3  # the small counterexample: actions [0, 1, ..., 7], chunk 3 -> 6 windows
_FIX = "Row `t` must be `actions[t : t + chunk]`, for every `t` where a full window fits."


def _reference(actions: np.ndarray, chunk: int) -> np.ndarray:
    rows = max(len(actions) - chunk + 1, 0)
    return np.array([actions[t : t + chunk] for t in range(rows)], dtype=np.float64).reshape(rows, chunk)


def _as_array(result: Any, where: str) -> np.ndarray:
    """The student's result as a float array, or :class:`Incorrect` saying why it is not one."""
    if result is None:
        raise Incorrect(f"{where} your function returned `None`: did you forget the `return`?")
    if inspect.isgenerator(result) or isinstance(result, (map, filter, range)):
        raise Incorrect(
            f"{where} your function returned {kind(result)}, which can be read only once; return an array "
            "with one row per window."
        )
    if isinstance(result, torch.Tensor):
        result = result.detach().cpu().numpy()
    if isinstance(result, (list, tuple)):
        lengths = sorted({len(row) for row in result if hasattr(row, "__len__")})
        if len(lengths) > 1:
            raise Incorrect(
                f"{where} your windows have different lengths ({', '.join(map(str, lengths))}): the last "
                "ones run past the end of the episode, where `actions[t : t + chunk]` is cut short. Keep "
                "only full windows: an episode of `T` steps gives `T - chunk + 1` of them."
            )
    try:
        return np.asarray(result, dtype=np.float64)
    except (TypeError, ValueError):
        raise Incorrect(
            f"{where} your function returned {kind(result)}, not an array of numbers. {_FIX}"
        ) from None


def _integer_note(result: Any) -> str:
    """``"your rows are integers..."`` when ``result`` holds integers (a cast), else ``""``."""
    try:
        dtype = (result.detach().cpu().numpy() if isinstance(result, torch.Tensor) else np.asarray(result)).dtype
    except (TypeError, ValueError, RuntimeError):
        return ""
    if dtype.kind not in "iub":
        return ""
    return (
        f"your rows are integers (`{dtype}`); keep the float dtype: the expert's actions are fractions of the "
        "screen height, such as 0.42, and a cast to `int` turns them into 0."
    )


def _ignores_chunk(fn: Any) -> str | None:
    """If ``fn`` makes windows of one fixed length whatever ``chunk`` says, the sentence that says so."""
    long = np.linspace(0.0, 1.0, 45, dtype=np.float32)
    lengths = set()
    for chunk in (_CHUNK, _CHUNK + 2):
        try:
            got = _as_array(call(fn, long.copy(), chunk=chunk, what="`window_chunks`"), "")
        except Exception:
            return None
        if got.ndim != 2 or got.shape[1] in (0, chunk) or got.shape != _reference(long, got.shape[1]).shape:
            return None
        if not np.allclose(got, _reference(long, got.shape[1]), atol=1e-6):
            return None
        lengths.add(got.shape[1])
    if len(lengths) != 1:
        return None  # the length follows `chunk`, just wrongly: the shape checks say how
    fixed = lengths.pop()
    return (
        f"With `chunk={_CHUNK}` your windows hold {fixed} actions (on an episode of {len(long)} steps they are "
        f"{shape_of(got)}): use the `chunk` argument, not {fixed}, so that the function works for every "
        "chunk length."
    )


def _diagnose(got: np.ndarray, actions: np.ndarray, chunk: int, where: str) -> None:
    """Raise :class:`Incorrect` naming the first difference between ``got`` and the right windows."""
    T = len(actions)
    expected = _reference(actions, chunk)
    rows = len(expected)
    shape = f"{where} your function returned shape {shape_of(got)}; expected ({rows}, {chunk})"
    if got.ndim == 1 and got.size == rows * chunk:
        raise Incorrect(
            f"{shape}. It puts all windows one after another in one flat array; return one row per window."
        )
    if got.ndim != 2:
        raise Incorrect(f"{shape}: a 2-D array, one row per window, one column per step. {_FIX}")
    if got.shape == (chunk, rows) and chunk != rows:
        raise Incorrect(f"{shape}. The windows are columns instead of rows (transposed). {_FIX}")
    if got.shape[1] == chunk + 1:
        raise Incorrect(
            f"{shape}. Each window holds `chunk + 1` actions: the slice end `t + chunk` is already excluded, "
            "so `actions[t : t + chunk]` has exactly `chunk` of them."
        )
    if got.shape[1] != chunk:
        raise Incorrect(f"{shape}. Each window must hold `chunk` = {chunk} actions. {_FIX}")
    if got.shape[0] == rows - 1:
        first = "the first one (starting at t = 0)" if np.allclose(got, expected[1:]) else "the last one"
        raise Incorrect(
            f"{shape}: one window short, an off-by-one. Your windows miss {first}; there are `T - chunk + 1` "
            f"full windows, the last is `actions[T - chunk : T]` = {fmt(expected[-1])}."
        )
    if got.shape[0] == T:
        raise Incorrect(
            f"{shape}: one row per step. The last `chunk - 1` windows would run past the end of the episode "
            "(padded or wrapped around); keep only the `T - chunk + 1` full windows."
        )
    strided = expected[::chunk][: got.shape[0]]
    if 0 < got.shape[0] < rows and got.shape == strided.shape and np.allclose(got, strided, atol=1e-6):
        raise Incorrect(
            f"{shape}. Your windows do not overlap: they start every `chunk` steps. A window starts at every "
            "step `t`, so consecutive rows share `chunk - 1` actions."
        )
    if got.shape[0] != rows:
        raise Incorrect(f"{shape}: an episode of `T` steps has `T - chunk + 1` full windows. {_FIX}")
    if np.allclose(got, expected, atol=1e-6):
        return
    if np.allclose(got, expected[::-1], atol=1e-6):
        raise Incorrect(
            f"{where} your rows are in reverse order: row 0 must be the window that starts at step 0, "
            f"{fmt(expected[0])}, so that it pairs with the state `s_0`."
        )
    if np.allclose(got, expected[:, ::-1], atol=1e-6):
        raise Incorrect(
            f"{where} each of your windows runs backwards in time: row 0 is {fmt(got[0])}, expected "
            f"{fmt(expected[0])}. Keep the actions in the order they were taken."
        )
    t = int(np.argmax(~np.all(np.isclose(got, expected, atol=1e-6), axis=1)))
    raise Incorrect(
        f"{where} row {t} should be `actions[{t} : {t + chunk}]` = {fmt(expected[t])}, yours is "
        f"{fmt(got[t])}. {_FIX}"
    )


def _check_as_the_lesson_calls_it(fn: Any) -> None:
    """``fb.collect_demos`` calls ``window(episode.actions, chunk)``: positionally, on each episode's actions."""
    episode = np.random.default_rng(8).random(30).astype(np.float32)
    lesson = "`fb.collect_demos(..., window=window_chunks)` calls `window_chunks(episode.actions, 20)`"
    try:
        got = call(fn, episode.copy(), ACTION_CHUNK, what="`window_chunks(actions, 20)`")
    except StudentRaised as err:
        try:
            chunk = inspect.signature(fn).parameters.get("chunk")
        except (TypeError, ValueError):
            chunk = None
        if not isinstance(err.error, TypeError) or (chunk is not None and chunk.kind != chunk.KEYWORD_ONLY):
            raise
        raise Incorrect(
            f"{err.describe()} {lesson}, with `chunk` passed by position, as the second argument, and your "
            "function accepts it only by name: `chunk` comes after a `*` (keyword-only), so the lesson's "
            "next cell would stop with this error. Take it as an ordinary argument: "
            "`def window_chunks(actions, chunk=20):`."
        ) from None
    _diagnose(_as_array(got, f"For an episode of 30 steps called as {lesson},"), episode, ACTION_CHUNK,
              f"For an episode of 30 steps called as {lesson},")

    exact = np.arange(_CHUNK, dtype=np.float32)
    where = f"For an episode of exactly `chunk` = {_CHUNK} steps, `actions = {fmt(exact)}`,"
    got = _as_array(call(fn, exact.copy(), _CHUNK, what=f"`window_chunks(actions, {_CHUNK})`"), where)
    if got.size == 0:
        raise Incorrect(
            f"{where} your function returned no window; expected one, {fmt(exact)}, shape (1, {_CHUNK}): the "
            "whole episode is one full window (`T - chunk + 1` = 1). Keep the window that ends at the last "
            "action: check `len(actions) < chunk`, not `<=`, for the case with no window."
        )
    _diagnose(got, exact, _CHUNK, where)

    values = np.random.default_rng(9).random(12)  # float64, 8 bytes per action
    for given, said in ((values.copy(), "float64 actions"), (values.tolist(), "actions given as a Python list")):
        where = f"For {said} (12 steps, `chunk={_CHUNK}`),"
        try:
            got = _as_array(call(fn, given, _CHUNK, what=f"`window_chunks` on {said}"), where)
        except StudentRaised:
            continue  # a list is not what the lesson gives; raising on it is no wrong value
        expected = _reference(values, _CHUNK)
        if got.shape == expected.shape and np.allclose(got, expected, atol=1e-6):
            continue
        raise Incorrect(
            f"{where} your windows are wrong: row 1 should be {fmt(expected[1])}, yours is "
            f"{fmt(got[1]) if got.ndim == 2 and len(got) > 1 else shape_of(got)}. On float32 actions they are "
            "right, so something in your function assumes 4 bytes per action, such as byte strides written "
            "as numbers in `np.lib.stride_tricks.as_strided(..., strides=(4, 4))`. Slice instead "
            "(`actions[t : t + chunk]`), or take the strides from the array, after `np.asarray(actions)`."
        )


@checker("window_chunks", "window_chunks")
def check_window_chunks(fn: Any) -> str:
    """Check the student's ``window_chunks(actions, chunk=20) -> (T - chunk + 1, chunk)``."""
    if not callable(fn) or isinstance(fn, type):
        raise Incorrect(f"Pass your function itself, `check_window_chunks(window_chunks)`; got {kind(fn)}.")
    actions = np.arange(_T, dtype=np.float32)
    where = f"For `actions = {fmt(actions)}` and `chunk={_CHUNK}`,"
    try:
        result = call(fn, actions.copy(), chunk=_CHUNK, what=f"`window_chunks(actions, chunk={_CHUNK})`")
    except StudentRaised as err:
        if isinstance(err.error, TypeError) and "chunk" in str(err.error):
            raise Incorrect(
                f"{err.describe()} Your function must take the window length as an argument named `chunk`: "
                "`window_chunks(actions, chunk=20)`."
            ) from None
        raise
    note, got = _integer_note(result), None
    try:
        got = _as_array(result, where)
        _diagnose(got, actions, _CHUNK, where)
    except Incorrect as err:
        fixed = _ignores_chunk(fn)
        if fixed is not None:
            shape = "" if got is None else f" your function returned shape {shape_of(got)}."
            raise Incorrect(f"{where}{shape} {fixed}") from None
        raise Incorrect(f"{err} Also, {note}" if note else str(err)) from None
    if note:
        raise Incorrect(f"{where} your windows hold the right values, but {note}")

    shuffled = np.array([3, 0, 6, 1, 7, 2, 5, 4], dtype=np.float32)  # unsorted: an in-place sort shows
    kept = shuffled.copy()
    call(fn, kept, chunk=_CHUNK, what="`window_chunks(actions, chunk=3)`")
    if kept.shape != shuffled.shape or not np.array_equal(kept, shuffled):
        raise Incorrect(
            f"For `actions = {fmt(shuffled)}` your function changes the `actions` array it is given, in place "
            f"(now {fmt(kept)}): a caller still needs them. Read from `actions` (`np.sort(actions)` returns a "
            "copy) and build new rows instead."
        )

    episode = np.random.default_rng(7).random(45).astype(np.float32)  # targets in (0, 1), like the expert's
    where = "For an episode of 45 steps and the default `chunk`,"
    got = _as_array(call(fn, episode.copy(), what="`window_chunks(actions)` with the default `chunk`"), where)
    if got.ndim == 2 and got.shape[1] != ACTION_CHUNK and got.shape[0] == 45 - got.shape[1] + 1:
        raise Incorrect(
            f"{where} your windows hold {got.shape[1]} actions: the default of `chunk` must be "
            f"{ACTION_CHUNK}, the chunk length the policy predicts."
        )
    _diagnose(got, episode, ACTION_CHUNK, where)

    _check_as_the_lesson_calls_it(fn)

    short = np.arange(2, dtype=np.float32)
    note = ""
    try:
        empty = call(
            fn, short.copy(), chunk=_CHUNK, what="`window_chunks(actions, chunk=3)` on a 2-step episode"
        )
    except StudentRaised as err:
        note = (
            f" One thing to know: on an episode shorter than `chunk` it raises {err.text.split(':')[0]}; the "
            "library's version returns an empty `(0, chunk)` array there."
        )
    else:
        got = _as_array(empty, "For an episode of 2 steps and `chunk=3`,")
        if got.size != 0:
            raise Incorrect(
                f"For an episode of 2 steps and `chunk=3` your function returned shape {shape_of(got)}; "
                "expected no rows, shape (0, 3): an episode shorter than `chunk` has no full window."
            )
    return f"Every row is `actions[t : t + chunk]`, full windows only: `T - chunk + 1` of them.{note}"
