"""Notebook 07's picture of flow matching: many sampled chunks at one state, split between the gaps.

Introduced in notebook 07. The conventions are :mod:`flappy.plots.base`'s:
heights around a double pipe from its wall's centre, the upper gap in
``UPPER_COLOR``, the lower one in ``LOWER_COLOR``, BC in ``BC_COLOR``.
"""

from __future__ import annotations

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.data import Demos
from flappy.evaluate import Policy, predict
from flappy.expert import commit_mask
from flappy.plots.base import (
    BC_COLOR,
    HALF,
    LOWER_COLOR,
    PLACES,
    UPPER_COLOR,
    WALL_COLOR,
    gap_place,
    legend_outside,
    new_axes,
    shares,
    wall_y_axis,
    wrap,
)

END_COLORS = {"upper": UPPER_COLOR, "lower": LOWER_COLOR, "between": WALL_COLOR, "outside": "black"}
END_WORDS = {"upper": "to the upper gap", "lower": "to the lower gap", "between": "into the wall",
             "outside": "beyond both gaps"}


def commit_state(demos: Demos, index: int = 0) -> np.ndarray:
    """The ``index``-th state of :func:`flappy.expert.commit_mask`: at a double pipe, just inside the commit distance.

    Introduced in notebook 07: there the expert has just flipped its coin, so its
    chunks split between the two gaps.

    Args:
        demos: hard-mode demos. index: which commit state, in the demos' order.

    Returns:
        ``(4,)`` float32, ``(dist_to_pipe, gap1_y, gap2_y, bird_y)``.
    """
    idx = np.flatnonzero(commit_mask(demos.states))
    if len(idx) == 0:
        raise ValueError("these demos have no commit state: collect hard-mode demos (easy pipes have one gap)")
    if not -len(idx) <= index < len(idx):
        raise ValueError(f"index must be below the number of commit states, {len(idx)}, got {index}")
    return demos.states[idx[index]].copy()


def _check_double(state: np.ndarray) -> np.ndarray:
    state = np.asarray(state, dtype=np.float32).reshape(-1)
    if state.shape != (4,):
        raise ValueError(f"state must be one observation of shape (4,), got {np.shape(state)}")
    if (state[2] - state[1]) * ph.SCREEN_HEIGHT <= ph.GAP_HEIGHT:
        raise ValueError("state is not in front of a double-gap pipe: pick one with commit_state(demos)")
    return state


def sample_chunks(policy: Policy, state: np.ndarray, num_samples: int = 200, seed: int = 0) -> np.ndarray:
    """Query a policy ``num_samples`` times at one state, in one batch.

    A sampling policy (one with ``reseed(seed)``, like
    :class:`~flappy.flow.FlowMatchingPolicy`) is reseeded first, as
    :func:`flappy.evaluate.evaluate` does, so the same seed gives the same samples.

    Args:
        policy: a torch module or a callable, ``(B, 4)`` states -> ``(B, 20)`` targets.
        state: ``(4,)`` one observation.

    Returns:
        ``(num_samples, 20)`` float32 targets in [0, 1].
    """
    states = np.repeat(np.asarray(state, dtype=np.float32).reshape(1, 4), num_samples, axis=0)  # (S, 4)
    if callable(getattr(policy, "reseed", None)):
        policy.reseed(seed)
    return predict(policy, states)


def chunk_ends(state: np.ndarray, chunks: np.ndarray) -> np.ndarray:
    """Where each chunk's last target lies at the state's double pipe: ``(N,)`` str from ``PLACES``.

    The rule of :func:`flappy.plots.base.gap_place`, at the openings the state observes.

    Args:
        state: ``(4,)`` the observation the chunks were predicted at (it names the pipe).
        chunks: ``(N, 20)`` targets in [0, 1].
    """
    state = _check_double(state)
    last = np.atleast_2d(chunks)[:, -1] * ph.SCREEN_HEIGHT  # (N,) px
    return gap_place(last, state[1] * ph.SCREEN_HEIGHT, state[2] * ph.SCREEN_HEIGHT)


def sample_shares(policy: Policy, state: np.ndarray, num_samples: int = 200, seed: int = 0) -> dict[str, float]:
    """The share of a policy's samples at one double-gap state whose last target ends near each gap.

    Introduced in notebook 07. BC answers the same every time, so its shares
    are all 1 in one place (the wall); a flow policy splits like the expert.

    Args:
        policy: a torch module or callable (reseeded with ``seed`` if it has ``reseed``).
        state: ``(4,)`` an observation at a double-gap pipe, e.g. :func:`commit_state`.
        num_samples: chunks to draw, in one batch.

    Returns:
        ``{"upper", "lower", "between", "outside"} -> share`` in [0, 1], summing to 1
        (see :func:`chunk_ends`; ``"between"`` is the wall).
    """
    return shares(chunk_ends(state, sample_chunks(policy, state, num_samples, seed)))


def _lines(x: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Many curves ``ys (M, n)`` over one ``x (n,)`` as a single pen-up (NaN) separated line."""
    gap = np.full((len(ys), 1), np.nan)
    return np.tile(np.r_[x, np.nan], len(ys)), np.concatenate([ys, gap], axis=1).ravel()


def _expert_modes(demos: Demos, state: np.ndarray) -> dict[str, tuple[np.ndarray, int]]:
    """The mean expert chunk to each gap, px from the wall, over the commit states as far from their pipe."""
    idx = np.flatnonzero(commit_mask(demos.states))
    near = idx[np.abs(demos.states[idx, 0] - state[0]) < 0.5 * ph.PIPE_SPEED / ph.SCREEN_WIDTH]
    wall = (demos.states[near, 1] + demos.states[near, 2]) / 2  # (M,)
    chunks = (demos.actions[near] - wall[:, None]) * ph.SCREEN_HEIGHT  # (M, 20) px from each one's wall
    modes = {}
    for end, branch in (("upper", chunks[:, -1] < 0), ("lower", chunks[:, -1] >= 0)):
        if branch.any():
            modes[end] = (chunks[branch].mean(axis=0), int(branch.sum()))
    return modes


def plot_flow_samples(
    policy: Policy,
    state: np.ndarray,
    demos: Demos | None = None,
    bc_policy: Policy | None = None,
    num_samples: int = 200,
    seed: int = 0,
    ax: Axes | None = None,
) -> Axes:
    """Many sampled chunks of a policy at one double-gap state, coloured by the gap each one ends near.

    Introduced in notebook 07. The thin lines are ``num_samples`` chunks of
    ``policy`` at ``state`` (a :func:`commit_state`), px from the pipe's wall,
    coloured by :func:`chunk_ends`. The bold outlined curves are the expert's two
    modes: its mean chunk to each gap over the commit states of ``demos`` at the
    same distance from their pipe. BC's single answer is the red dotted curve.

    Args:
        policy: a sampling policy (a trained :class:`~flappy.flow.FlowMatchingPolicy`).
        state: ``(4,)`` an observation in front of a double-gap pipe.
        demos: hard-mode demos, for the expert's modes; None leaves them out.
        bc_policy: a trained BC policy to query at the same state; None leaves it out.
        num_samples, seed: how many chunks to draw, and the seed of their noise.
    """
    ax = new_axes(ax, (10.0, 4.6))
    state = _check_double(state)
    chunks = sample_chunks(policy, state, num_samples, seed)  # (S, 20)
    ends = chunk_ends(state, chunks)
    wall = (state[1] + state[2]) / 2
    j = np.arange(chunks.shape[1])
    ax.axhspan(-HALF - ph.GAP_HALF, -HALF + ph.GAP_HALF, color=UPPER_COLOR, alpha=0.1)
    ax.axhspan(HALF - ph.GAP_HALF, HALF + ph.GAP_HALF, color=LOWER_COLOR, alpha=0.12)
    ax.axhspan(-HALF + ph.GAP_HALF, HALF - ph.GAP_HALF, color=WALL_COLOR, alpha=0.15, label="the wall")
    for end in PLACES:
        mine = (chunks[ends == end] - wall) * ph.SCREEN_HEIGHT  # (M, 20) px from the wall
        if len(mine):
            ax.plot(*_lines(j, mine), color=END_COLORS[end], lw=2, alpha=0.15,
                    label=f"flow {END_WORDS[end]}:\n{len(mine)} of {len(chunks)} samples")
    if demos is not None:
        outline = [patheffects.withStroke(linewidth=5, foreground="black")]
        for end, (mode, n) in _expert_modes(demos, state).items():
            ax.plot(j, mode, color=END_COLORS[end], lw=3.5, path_effects=outline, zorder=4,
                    label=f"expert {END_WORDS[end]}\n(mean of {n} chunks)")
    bc_end = None
    if bc_policy is not None:
        bc = predict(bc_policy, state[None])  # (1, 20)
        bc_end = chunk_ends(state, bc)[0]
        ax.plot(j, (bc[0] - wall) * ph.SCREEN_HEIGHT, "o-", color=BC_COLOR, lw=3.5, ms=8, zorder=5,
                label="BC's prediction\n(the same every time)")
    ax.set_xlim(-0.5, len(j) - 0.5)
    ax.set_xticks(range(0, len(j), 5))
    wall_y_axis(ax, 150)
    ax.set_xlabel(f"steps ahead in the chunk (one state: the pipe {state[0] * ph.SCREEN_WIDTH:.0f} px ahead)")
    ax.set_ylabel("above / below the wall (px)")
    upper, lower, n = int(np.sum(ends == "upper")), int(np.sum(ends == "lower")), len(ends)
    if upper + lower >= 0.9 * n and min(upper, lower) >= 0.1 * n:
        title = "Flow samples commit to one gap or the other"
    elif upper + lower >= 0.9 * n:
        title = f"Flow samples all pick the {'upper' if upper > lower else 'lower'} gap"
    else:
        title = f"{(n - upper - lower) / n:.0%} of the flow samples miss both gaps"
    if bc_end == "between":
        title += "; BC predicts the wall"
    elif bc_end is not None:
        title += f"; BC predicts {END_WORDS[bc_end].removeprefix('to ')}"
    ax.set_title(wrap(title, 55))
    legend_outside(ax)
    return ax
