"""check_mse_minimiser wants the mean, as a number, with the targets left as they were."""

from __future__ import annotations

import statistics

import numpy as np
import torch
from check_verdicts import standard_tests

import flappy
from flappy import checks
from flappy.checks.minimiser import OTHER, TARGETS


def constant_stub(targets):
    raise NotImplementedError("Exercise 4.2: the best constant")


def mode(targets):
    values, counts = np.unique(targets, return_counts=True)
    return values[np.argmax(counts)]


def grid_search_on_0_1(targets):
    grid = np.linspace(0, 1, 1001)
    return grid[np.argmin([np.mean((p - targets) ** 2) for p in grid])]


def grid_search(targets):
    grid = np.linspace(np.min(targets), np.max(targets), 2001)  # over the targets' own range
    return grid[np.argmin([np.mean((p - targets) ** 2) for p in grid])]


WRONG_CONSTANTS = {
    "median": (np.median, "median"),
    "mode": (mode, "most frequent"),
    "midpoint": (lambda a: (a.min() + a.max()) / 2, "midpoint"),
    "array": (lambda a: np.full_like(a, a.mean()), "array of shape"),
    "no_return": (lambda a: None, "`None`"),
    "sum": (lambda a: a.sum(), "derivative"),
    "fits_first_set_only": (lambda a: 0.75 / 1.8, "second set"),
    "list": (lambda a: [a.mean()], "one number"),
    "rounded_to_1_decimal": (lambda a: round(float(np.mean(a)), 1), "close, but do not round"),
    "rounded_to_2_decimals": (lambda a: round(float(np.mean(a)), 2), "rounded to 2 decimals"),
    "grid_over_0_1": (grid_search_on_0_1, "only looks between 0 and 1"),
}

RIGHT_CONSTANTS = {
    "np_mean": np.mean,
    "sum_over_len": lambda a: sum(a) / len(a),
    "statistics_mean": lambda a: statistics.mean(a.tolist()),
    "torch_mean": lambda a: torch.as_tensor(a).mean(),
    "grid_search": grid_search,
}


def constant_sorts(targets):
    targets.sort()
    return float(targets.mean())


def constant_zeroes(targets):
    mean = float(targets.mean())
    targets[:] = 0
    return mean


WRONG_CONSTANTS.update({
    "formatted_string": (lambda t: f"{t.mean():.4f}", "not a number"),
    "str_of_mean": (lambda t: str(t.mean()), "not a number"),
    "sorts_in_place": (constant_sorts, "in place"),
    "zeroes_in_place": (constant_zeroes, "in place"),
    "nan": (lambda t: float("nan"), "not a finite number"),
    "weighted_by_values": (lambda t: float((t**2).sum() / t.sum()), "derivative"),
    "exits": (lambda t: exit(), "SystemExit"),
})
RIGHT_CONSTANTS.update({
    "np_average": np.average,
    "sorted_copy_mean": lambda t: float(np.sort(t).mean()),
    "numpy_float32": lambda t: np.float32(t.mean()),
    "tensor_item": lambda t: torch.tensor(t).mean().item(),
})

globals().update(standard_tests(checks.check_mse_minimiser, np.mean, constant_stub, WRONG_CONSTANTS, RIGHT_CONSTANTS))


def test_the_counterexample_separates_the_statistics():
    stats = [np.mean(TARGETS), np.median(TARGETS), mode(TARGETS), (TARGETS.min() + TARGETS.max()) / 2]
    assert len({round(float(s), 6) for s in stats}) == 4
    assert abs(np.mean(OTHER) - np.mean(TARGETS)) > 0.1


def test_the_result_displays_as_one_line():
    result = checks.check_mse_minimiser(np.median)
    assert str(result).startswith("best_constant: incorrect.")
    assert "**best_constant: incorrect.**" in result._repr_markdown_()
    assert not result.correct and checks.check_mse_minimiser(np.mean).correct


def test_a_grid_over_0_1_fails_where_notebook_04_uses_it():
    targets = flappy.plots.losses.bimodal_targets()  # (400,) px, what notebook 04 passes next
    assert grid_search_on_0_1(targets) == 1.0 and abs(grid_search(targets) - np.mean(targets)) < 0.2
    message = checks.check_mse_minimiser(grid_search_on_0_1).message
    assert "209" in message or "mean of these targets is 20" in message, message
