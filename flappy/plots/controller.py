"""The PD controller's step response: how the bird follows one target height.

Introduced in notebook 01 (and drawn by :func:`flappy.widgets.pd_controller_widget`).
The bird does not fly to a target; the controller of :mod:`flappy.physics`
steers it there, with a lag and an overshoot set by the gains ``kp`` and ``kd``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.plots.base import OKABE_ITO, legend_outside, new_axes, screen_y_axis, wrap

BIRD_CURVE = OKABE_ITO["blue"]


def pd_response(
    target: float, start_y: float = ph.START_Y, steps: int = 90, kp: float = ph.KP, kd: float = ph.KD
) -> tuple[np.ndarray, np.ndarray]:
    """Simulate the bird from rest at ``start_y`` holding one ``target`` for ``steps`` steps.

    :func:`flappy.physics.step_bird`, with the gains as arguments.

    Returns:
        ``y (steps + 1,)`` px and ``velocity (steps + 1,)`` px/step, from step 0.
    """
    y, v = np.zeros(steps + 1), np.zeros(steps + 1)
    y[0] = start_y
    for t in range(steps):
        y1, v1 = ph.step_bird(y[t : t + 1], v[t : t + 1], np.array([target]), kp, kd)
        y[t + 1], v[t + 1] = y1[0], v1[0]
    return y, v


def edge_crash(y: np.ndarray) -> tuple[int, str] | None:
    """The first step at which the bird's edge touches the top or bottom, and which: ``(t, "ceiling")``.

    The rule of :func:`flappy.physics.crash_cause`: the ceiling when ``y - BIRD_RADIUS < 0``, the floor when
    ``y + BIRD_RADIUS > SCREEN_HEIGHT``. None if the bird of heights ``y (T,)`` px never touches either.
    """
    ceiling, floor = y - ph.BIRD_RADIUS < 0, y + ph.BIRD_RADIUS > ph.SCREEN_HEIGHT
    hit = np.flatnonzero(ceiling | floor)
    return None if len(hit) == 0 else (int(hit[0]), "ceiling" if ceiling[hit[0]] else "floor")


def _draw_crash(ax: Axes, y: np.ndarray, crash: tuple[int, str] | None, color: str, ms: float) -> np.ndarray:
    """Mark the crash with an x and return ``y`` up to it: the bird stops there."""
    if crash is None:
        return y
    t, where = crash
    ax.axhspan(*((0, ph.BIRD_RADIUS) if where == "ceiling" else (ph.SCREEN_HEIGHT - ph.BIRD_RADIUS,
                                                                    ph.SCREEN_HEIGHT)), color="0.3", alpha=0.15)
    ax.plot(t, y[t], "x", color=color, ms=ms, mew=2.5, zorder=5)
    return y[: t + 1]


def _crash_words(y: np.ndarray, goal: float, start_y: float, crash: tuple[int, str]) -> str:
    """``overshoots into the ceiling``, ``swings back into the floor`` or ``flies into the floor``."""
    t, where = crash
    up = goal < start_y
    passed = bool(np.any(y[: t + 1] < goal) if up else np.any(y[: t + 1] > goal))
    if not passed:
        return f"flies into the {where}"
    return f"overshoots into the {where}" if (where == "ceiling") == up else f"swings back into the {where}"


def plot_pd_response(target: float = 0.25, kp: float = ph.KP, kd: float = ph.KD, start_y: float = ph.START_Y,
                     steps: int = 80, reference_kd: float | None = 0.0, ax: Axes | None = None) -> Axes:
    """The PD controller's step response: the target jumps at step 0 and the bird follows, with momentum.

    Introduced in notebook 01 (and drawn by :func:`flappy.widgets.pd_controller_widget`).
    The dashed grey curve is the same jump with ``kd = reference_kd`` (no damping
    by default): it overshoots and rings, which is what the ``kd`` term prevents.
    A curve stops with an x where the bird's edge touches the ceiling or the
    floor (:func:`edge_crash`): the episode would end there.

    Args:
        target: the new target as a fraction of the screen height (0 is the top).
        kp, kd: the gains (the environment's are 3.5 and 1.2). start_y: px, at rest before the jump.
        reference_kd: the comparison curve's ``kd``; None leaves it out.
    """
    ax = new_axes(ax, (10.0, 4.4))
    t, goal = np.arange(steps + 1), target * ph.SCREEN_HEIGHT
    y, _ = pd_response(target, start_y, steps, kp, kd)
    crash = edge_crash(y)
    shown = [_draw_crash(ax, y, crash, BIRD_CURVE, 14), np.array([goal, start_y])]
    if reference_kd is not None and reference_kd != kd:
        reference = pd_response(target, start_y, steps, kp, reference_kd)[0]
        reference_crash = edge_crash(reference)
        label = f"same jump with kd = {reference_kd:g}"
        if reference_crash is not None:
            label += f": crashes into the {reference_crash[1]} at step {reference_crash[0]}"
        shown.append(_draw_crash(ax, reference, reference_crash, "0.4", 12))
        ax.plot(t[: len(shown[-1])], shown[-1], "--", color="0.4", lw=2.5, label=wrap(label, 30))
    ax.step([-10, 0, steps], [start_y, goal, goal], where="post", color="black", lw=2, ls=":", label="target")
    ax.plot(np.r_[-10, t[: len(shown[0])]], np.r_[start_y, shown[0]], color=BIRD_CURVE, lw=3.5,
            label=f"bird, kp {kp:g}, kd {kd:g}")
    up = goal < start_y
    if crash is not None:
        gains = "Without the brake (kd = 0)" if kd == 0 else f"With kp {kp:g} and kd {kd:g}"
        ax.plot([], [], "x", color=BIRD_CURVE, ms=12, mew=3, label=f"crash: its edge\ntouches the {crash[1]}")
        title = f"{gains} the bird {_crash_words(y, goal, start_y, crash)} at step {crash[0]}"
    else:
        off = np.flatnonzero(np.abs(y - goal) > 5.0)  # steps still more than 5 px away
        settle = int(off[-1]) + 1 if len(off) else 0
        overshoot = float(np.max(goal - y) if up else np.max(y - goal))
        if settle > steps:
            title = f"Still not within 5 px of the target after {steps} steps"
        else:
            ax.axvline(settle, color=BIRD_CURVE, lw=2, ls="-.", label=f"settled: within 5 px\nfrom step {settle}")
            scroll = f"{ph.PIPE_SPEED * settle} px of pipe scroll at {ph.PIPE_SPEED} px/step"
            title = (f"Momentum: the bird overshoots by {overshoot:.0f} px, settles after {settle} steps"
                     if overshoot > 5.0 else
                     f"No jumps: the bird eases onto its target in {settle} steps\n({scroll})")
    ax.set_title(wrap(title, 62))
    every = np.concatenate(shown)
    pad = 0.08 * max(np.ptp(every), 20.0)
    screen_y_axis(ax, max(0.0, every.min() - pad), min(float(ph.SCREEN_HEIGHT), every.max() + pad))
    ax.set_xlim(-10, steps)
    ax.set_xlabel("steps after the target changed")
    legend_outside(ax)
    return ax
