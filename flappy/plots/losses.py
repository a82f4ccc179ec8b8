"""The figures of notebook 05, the MSE loss: where MSE's and L1's best guesses land, and how training goes.

Introduced in notebook 05 (the first also drawn by :func:`flappy.widgets.bimodal_mse_widget`).
Targets and predictions are screen heights in px; two modes are the centres
of a double pipe's openings (``MODES``), and :func:`flappy.plots.base.gap_place`
names where a guess lands: one of the gaps, or the wall between them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from flappy import physics as ph
from flappy.plots.base import (
    LOWER_COLOR,
    MODES,
    OKABE_ITO,
    PLACE_WORDS,
    UPPER_COLOR,
    WALL_COLOR,
    gap_place,
    legend_outside,
    new_axes,
    wrap,
)

MSE_COLOR, L1_COLOR = OKABE_ITO["reddish purple"], OKABE_ITO["bluish green"]
RUN_COLORS = (OKABE_ITO["bluish green"], OKABE_ITO["vermillion"], OKABE_ITO["blue"], OKABE_ITO["black"])

if TYPE_CHECKING:  # only a type here: the pictures do not depend on the training code
    from flappy.train import History


def bimodal_targets(
    upper: float = MODES[0], lower: float = MODES[1], weight: float = 0.6, spread: float = 8.0, n: int = 400,
    seed: int = 0,
) -> np.ndarray:
    """``n`` targets (px): a share ``weight`` near ``upper``, the rest near ``lower``, std ``spread``."""
    rng = np.random.default_rng(seed)
    k = int(round(weight * n))
    noise = spread * rng.standard_normal(n)
    return np.concatenate([upper + noise[:k], lower + noise[k:]])


def _minimisers_title(targets: np.ndarray, mean: float, median: float, modes: tuple[float, float] | None) -> str:
    """Where the mean and the median land (:func:`gap_place`), and what is odd about the openings, if anything."""
    if modes is None:
        return "MSE picks the mean, L1 the median"
    lo, hi = sorted(modes)
    notes = []
    if hi - lo < ph.GAP_HEIGHT:
        notes.append("one opening: both modes at one height" if hi == lo else
                     f"the openings overlap ({hi - lo:.0f} px apart): no wall between them")
    if modes[0] > modes[1]:
        notes.append("the upper mode is now below the lower one; gaps are named by height")
    where = _where_they_land(targets, mean, median, lo, hi)
    return where + "".join(f"\n({note})" for note in notes)


def _where_they_land(targets: np.ndarray, mean: float, median: float, lo: float, hi: float) -> str:
    at_mean, at_median = (PLACE_WORDS[str(gap_place(p, lo, hi))] for p in (mean, median))
    if at_mean == at_median == "the wall":
        upper = float(np.mean(np.abs(targets - lo) < np.abs(targets - hi)))
        if abs(upper - 0.5) < 0.05:
            return (f"At a {100 * upper:.0f}/{100 * (1 - upper):.0f} split MSE lands in the wall; for L1 every height "
                "between the clusters ties")
        return "Both MSE's and L1's best guesses land in the wall"
    if at_mean == at_median:
        return f"Both MSE's and L1's best guesses land in {at_mean}"
    if at_median == "the wall":
        return f"MSE's best guess lands in {at_mean}; L1's in the wall"
    if at_mean == "the wall":
        return f"MSE's best guess lands in the wall; L1's picks {at_median}"
    return f"MSE's best guess lands in {at_mean}, L1's in {at_median}"


def plot_mse_vs_l1(
    targets: np.ndarray | None = None, ax: Axes | None = None, modes: tuple[float, float] | None = None
) -> Axes:
    """MSE and L1 loss of one constant prediction ``p`` over a set of targets, and their minimisers.

    Introduced in notebook 05. ``MSE(p) = mean (a - p)^2`` is smallest at the mean,
    ``L1(p) = mean |a - p|`` at the median; each curve is scaled to its largest value
    in view. With two modes, the mean lands between them; the title says where
    each minimiser lands (:func:`gap_place`): at an exact 50/50 split every height
    between the two clusters minimises L1 (``np.median`` returns their midpoint, in the wall).

    Args:
        targets: ``(N,)`` targets in px; by default ``bimodal_targets()``, 60% at the
            upper opening and 40% at the lower one (the default of
            :func:`flappy.widgets.bimodal_mse_widget`).
        modes: the two openings' centres, px, to shade the openings and the wall
            between; ``MODES`` when ``targets`` is None.
    """
    ax = new_axes(ax, (10.0, 4.6))
    if targets is None:
        targets, modes = bimodal_targets(), MODES if modes is None else modes
    targets = np.asarray(targets, dtype=np.float64)
    p = np.linspace(0, ph.SCREEN_HEIGHT, 449)
    diff = targets[None, :] - p[:, None]  # (P, N)
    mse, l1 = np.mean(diff**2, axis=1), np.mean(np.abs(diff), axis=1)
    if modes is not None:
        lo, hi = sorted(modes)
        # the names sit above the picture, clear of the mean's and the median's lines; two close openings'
        # names lean apart, each from its own centre
        close = hi - lo < 125
        for centre, name, color, ha in ((lo, "upper gap", UPPER_COLOR, "right" if close else "center"),
                                        (hi, "lower gap", LOWER_COLOR, "left" if close else "center")):
            ax.axvspan(centre - ph.GAP_HALF, centre + ph.GAP_HALF, color=color, alpha=0.15)
            ax.text(centre, 1.0, name, ha=ha, va="bottom", color=color, fontweight="bold",
                    transform=ax.get_xaxis_transform())
        if hi - lo > ph.GAP_HEIGHT:
            ax.axvspan(lo + ph.GAP_HALF, hi - ph.GAP_HALF, color=WALL_COLOR, alpha=0.2, label="the wall")
    counts, edges = np.histogram(targets, bins=np.arange(0, ph.SCREEN_HEIGHT + 1, 4))
    ax.stairs(0.35 * counts / counts.max(), edges, fill=True, color="0.3", alpha=0.7,
              label="targets (histogram)")
    ax.plot(p, mse / mse.max(), color=MSE_COLOR, lw=3, label="MSE(p)")
    ax.plot(p, l1 / l1.max(), color=L1_COLOR, lw=3, label="L1(p)")
    mean, median = float(targets.mean()), float(np.median(targets))
    ax.axvline(mean, color=MSE_COLOR, ls="--", lw=3, label=f"mean = MSE's\nbest p ({mean:.0f})")
    ax.axvline(median, color=L1_COLOR, ls=":", lw=3.5, label=f"median = L1's\nbest p ({median:.0f})")
    ax.set_xlim(0, ph.SCREEN_HEIGHT)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("constant prediction p (screen y, px; 0 = top)")
    ax.set_ylabel("loss (scaled to 1)")
    names = modes is not None  # the openings' names sit between the picture and the title
    ax.set_title(_minimisers_title(targets, mean, median, modes),
                 pad=mpl.rcParams["axes.titlepad"] + (1.6 * mpl.rcParams["font.size"] if names else 0.0))
    legend_outside(ax)
    return ax


LOSS_SHAPES = ("plateaus", "still falling", "rises", "too short")


_SHAPE_WORDS = {"plateaus": "plateaus", "still falling": "is still falling", "rises": "rises",
                "too short": "has too few epochs to tell"}


def loss_shape(losses: np.ndarray) -> str:
    """How a loss curve ``(E,)`` goes, on a log scale: one of ``LOSS_SHAPES``.

    ``"plateaus"``: it falls, at least half of its fall (in log terms) happens in
    the first fifth of the epochs, and the second half of the epochs adds less
    than a quarter. ``"still falling"``: it falls, but not like that. ``"rises"``:
    it ends higher than it starts. ``"too short"``: fewer than 5 epochs.
    """
    logs = np.log(np.maximum(np.asarray(losses, dtype=np.float64), 1e-12))
    if len(logs) < 5:
        return "too short"
    fall = logs[0] - logs[-1]
    if fall <= 0:
        return "rises"
    early = logs[0] - logs[max(1, len(logs) // 5)]
    late = logs[(len(logs) - 1) // 2] - logs[-1]
    return "plateaus" if early >= 0.5 * fall and late < 0.25 * fall else "still falling"


def _training_title(histories: dict[str, History]) -> str:
    shapes = {name: loss_shape(h.losses) for name, h in histories.items()}
    if len(histories) == 1:
        history, shape = next(iter(histories.values())), next(iter(shapes.values()))
        return {
            "plateaus": "The loss falls fast, then plateaus",
            "still falling": f"The loss is still falling after {len(history.losses)} epochs",
            "rises": "The loss rises: training diverges",
            "too short": f"The loss over {len(history.losses)} epochs: too few to see a trend",
        }[shape]
    finals = {name: h.final_loss for name, h in histories.items()}
    if set(shapes.values()) == {"plateaus"}:
        if {"easy", "hard"} <= set(histories):
            if finals["hard"] <= 1.1 * finals["easy"]:  # as low, or within a tenth: the loss raises no flag
                return "Both modes train smoothly: the loss does not warn that hard mode will crash"
            return "Both modes plateau; hard mode's loss ends higher than easy mode's"
        return "Every run's loss falls fast, then plateaus"
    words = "; ".join(f"{name}: the loss {_SHAPE_WORDS[shape]}" for name, shape in shapes.items())
    return words[:1].upper() + words[1:]  # a title starts in upper case, whatever the runs are called


def plot_training_curves(histories: dict[str, History], ax: Axes | None = None) -> Axes:
    """The mean training loss of every epoch, one curve per run, on a log scale.

    Introduced in notebook 05. The title says how the curves go (:func:`loss_shape`);
    for an ``"easy"`` and a ``"hard"`` run that both plateau, with hard ending no
    higher, it says that the loss gives no warning of hard mode's crashes.

    Args:
        histories: name -> :class:`~flappy.train.History`.
    """
    ax = new_axes(ax, (10.0, 4.4))
    for (name, history), color in zip(histories.items(), RUN_COLORS * len(histories)):
        epochs = np.arange(1, len(history.losses) + 1)
        ax.plot(epochs, history.losses, "o-", ms=6, lw=3, color=color,
                label=f"{name} (final {history.final_loss:.4f})")
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    # down to a tick under the lowest loss, so that the final losses are read against a tick below them
    lowest = min((float(np.min(h.losses)) for h in histories.values() if len(h.losses)), default=0.0)
    if lowest > 0:
        decade = 10.0 ** np.floor(np.log10(lowest))
        ax.set_ylim(bottom=max(m * decade for m in (1.0, 2.0, 5.0) if m * decade <= lowest))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())  # at slide size, a label on every minor tick would collide
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE training loss")
    ax.set_title(wrap(_training_title(histories), 58))
    ax.legend()
    return ax
