"""The drawing pieces every picture of the series shares: colours, axes, pipes, the bird, chunks.

Introduced in notebook 01; every other module of :mod:`flappy.plots` builds on
these. One convention in every picture: the vertical axis is the screen's
``y`` in pixels, 0 at the top, drawn inverted so that up on the screen is up
on the page. Horizontally a picture is in *world* coordinates, where the
pipes stand still and the bird moves right 3 px a step
(``episode.world_x()``), or in *screen* coordinates, where the bird stays at
``x = 80`` px, as in the game. Around a double pipe, heights are measured from
the centre of its wall (``HALF``): the upper opening at -75 px, the lower one
at +75 px. Every plot function takes ``ax=None`` and returns the Axes; none
calls ``plt.show()`` or writes a file.

Slides: every picture is made to be read from the back row of a 1280x720
projector. :data:`SLIDE_STYLE` (used by :func:`use_slide_style`, by
:mod:`flappy.figures` and by :mod:`flappy.widgets`) draws at :data:`SLIDE_DPI`,
with curves of at least :data:`MIN_LINE_PT`, and with no text, legends and
tick labels included, under :data:`MIN_TEXT_PX` pixels *as shown on the
slide* (:func:`shown_px`). The rule: text of ``F`` points in a figure drawn at
``D`` dpi is ``F * D / 72`` px in its PNG; the deck shows a PNG one to one up
to :data:`SLIDE_WIDTH_PX` wide (its ``max-width: 100%`` in a 1280 px slide,
less the margins) and scales a wider one down to that width, so it is shown
at ``F * D / 72 * min(1, SLIDE_WIDTH_PX / (width_in * D))`` px. A figure is at
most :data:`SLIDE_FIGSIZE` inches, so that shown one to one (one inch =
``SLIDE_DPI`` px) it fits the slide; there the slide style's smallest text,
:data:`MIN_FONT_PT` = 14 pt, is 19.4 px. Colours are the Okabe-Ito palette,
which survives a projector and colour-blind viewers.
"""

from __future__ import annotations

import textwrap

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle
from matplotlib.transforms import ScaledTranslation

from flappy import physics as ph
from flappy.plots.screen import BIRD_YELLOW, PIPE_GREEN, SKY
from flappy.rollout import Episode

PIPE_COLOR, BIRD_COLOR = (tuple(c / 255) for c in (PIPE_GREEN, BIRD_YELLOW))
SKY_COLOR = tuple(0.5 + c / 510 for c in SKY)  # the game's sky, paler: dark dots and lines stand out on it
# The Okabe-Ito palette: distinct for colour-blind viewers and on a washed-out projector.
OKABE_ITO = {"black": "#000000", "orange": "#E69F00", "sky blue": "#56B4E9", "bluish green": "#009E73",
             "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "reddish purple": "#CC79A7"}
UPPER_COLOR, LOWER_COLOR = OKABE_ITO["blue"], OKABE_ITO["orange"]  # the expert's two choices, in every figure
BC_COLOR = OKABE_ITO["vermillion"]
ALT_COLOR = OKABE_ITO["reddish purple"]  # BC's every other plan, where successive plans overlap
WALL_COLOR = "0.35"  # the wall between a double pipe's gaps: neutral grey, never green next to BC's vermillion
SLIDE_DPI = 100  # one inch of a figure is 100 px on the slide, in figures/ and in the widgets
SLIDE_FIGSIZE = (11.0, 4.6)  # the largest figure, inches: 1100 x 460 px, room on a 1280x720 slide for a heading
MIN_FONT_PT, MIN_LINE_PT = 14.0, 2.0  # the slide style's smallest text, and the thinnest main curve, at SLIDE_DPI
SLIDE_WIDTH_PX = 1200  # the widest a figure is shown on a 1280x720 slide; a wider PNG is scaled down to this
MIN_TEXT_PX = 18.0  # the smallest text a figure may show on the slide, px (14 pt at 100 dpi is 19.4 px)
SLIDE_STYLE = {
    "figure.dpi": SLIDE_DPI, "savefig.dpi": SLIDE_DPI, "figure.figsize": (10.0, 4.4),
    "font.size": 16, "axes.titlesize": 18, "axes.labelsize": 16, "xtick.labelsize": 14, "ytick.labelsize": 14,
    "legend.fontsize": 14, "legend.title_fontsize": 14, "figure.titlesize": 18,
    "lines.linewidth": 2.5, "lines.markersize": 8, "axes.linewidth": 1.2, "patch.linewidth": 1.2,
    "xtick.major.width": 1.2, "ytick.major.width": 1.2, "xtick.major.size": 5, "ytick.major.size": 5,
    "axes.prop_cycle": mpl.cycler(color=[OKABE_ITO[c] for c in ("blue", "orange", "bluish green", "vermillion",
                                                                  "reddish purple", "sky blue", "black")]),
    "legend.frameon": True, "legend.framealpha": 0.95, "legend.handlelength": 2.2,
    "axes.titlepad": 10, "axes.titlelocation": "left", "axes.spines.top": False, "axes.spines.right": False,
}


def use_slide_style() -> None:
    """Draw every figure of this session in :data:`SLIDE_STYLE`: call it once, in a notebook's setup cell."""
    mpl.rcParams.update(SLIDE_STYLE)


def shown_px(fontsize_pt: float, figure) -> float:
    """How tall text of ``fontsize_pt`` points in ``figure`` is on a 1280x720 slide, px.

    ``fontsize_pt * dpi / 72`` px in the PNG, times the deck's scale: one to one up to
    :data:`SLIDE_WIDTH_PX` wide, a wider figure scaled down to that width.
    """
    width_px = figure.get_figwidth() * figure.dpi
    return fontsize_pt * figure.dpi / 72 * min(1.0, SLIDE_WIDTH_PX / width_px)


def wrap(text: str, width: int = 60) -> str:
    """``text`` on lines of at most ``width`` characters (a title keeps its size and takes two lines instead)."""
    return "\n".join(textwrap.fill(line, width) for line in text.split("\n"))


Y_LABEL = "screen y (px, 0 = top)"
CAUSE_WORDS = {"ceiling": "into the ceiling", "floor": "into the floor", "pipe": "into a pipe",
               "between_gaps": "into the wall between the two gaps"}
HALF = ph.DOUBLE_GAP_SEPARATION / 2  # a double pipe's openings sit this far above and below its wall's centre
MODES = (ph.START_Y - HALF, ph.START_Y + HALF)  # a double pipe's two openings, centred on the screen, px
BEFORE, AFTER = -200.0, 90.0  # the window around a double pipe, world px from its left edge
PLACES = ("upper", "lower", "between", "outside")  # where a height lands at a double pipe: see gap_place
PLACE_WORDS = {"upper": "the upper gap", "lower": "the lower gap", "between": "the wall", "outside": "neither gap"}


def gap_place(y: np.ndarray | float, upper: float, lower: float) -> np.ndarray:
    """Where heights ``y`` (px) land around two openings centred at ``upper <= lower`` (px): str from ``PLACES``.

    ``"upper"`` / ``"lower"``: within ``GAP_HALF`` (37.5 px) of that opening's
    centre (the nearer one where both are); ``"between"``: strictly between the
    two openings, in the wall; ``"outside"``: above or below both. The one rule
    for where a chunk ends at a double pipe, in every figure and table.
    """
    y = np.asarray(y, dtype=np.float64)
    d_upper, d_lower = np.abs(y - upper), np.abs(y - lower)
    return np.select(
        [(d_upper <= ph.GAP_HALF) & (d_upper <= d_lower), d_lower <= ph.GAP_HALF, (y > upper) & (y < lower)],
        ["upper", "lower", "between"], "outside",
    )


def shares(places: np.ndarray) -> dict[str, float]:
    """The share of each of ``PLACES`` among ``places`` (from :func:`gap_place`), summing to 1."""
    places = np.asarray(places)
    return {place: float(np.mean(places == place)) if places.size else 0.0 for place in PLACES}


def new_axes(ax: Axes | None, figsize: tuple[float, float] = (8.0, 4.5)) -> Axes:
    """Return ``ax``, or the Axes of a new figure of ``figsize`` inches when it is None."""
    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def screen_y_axis(ax: Axes, top: float = 0.0, bottom: float = ph.SCREEN_HEIGHT, label: str = Y_LABEL) -> Axes:
    """Show screen ``y`` from ``top`` (small y, drawn at the top) to ``bottom``."""
    ax.set_ylim(bottom, top)
    ax.set_ylabel(label)
    return ax


def wall_y_axis(ax: Axes, extent: float = 160.0) -> Axes:
    """Screen y relative to a double pipe's wall centre, with the two openings and the wall named."""
    screen_y_axis(ax, -extent, extent, "above / below the wall (px)")
    ax.set_yticks([-HALF, 0, HALF], [f"upper gap\n{HALF:.0f} above", "wall", f"lower gap\n{HALF:.0f} below"])
    return ax


def legend_below(ax: Axes, ncol: int = 2, drop: float = 0.7) -> None:
    """The legend ``drop`` inches under the axes (below the x label, never over the data), lines thick and opaque."""
    below = ax.transAxes + ScaledTranslation(0, -drop, ax.figure.dpi_scale_trans)
    _solid(ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=below, ncol=ncol,
                     frameon=False, columnspacing=1.2, handlelength=1.8))


def legend_outside(ax: Axes, **kwargs) -> None:
    """The legend right of the axes, so that it hides no pipe and no curve; ``kwargs`` go to ``ax.legend``."""
    _solid(ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False, **kwargs))


def _solid(legend) -> None:
    """A legend's sample lines thick and opaque, whatever the bundles they stand for."""
    for line in legend.get_lines():
        line.set_linewidth(max(3.5, line.get_linewidth()))
        line.set_alpha(1.0)


def pipe_left(k: int) -> float:
    """World x of pipe ``k``'s left edge, px: its centre ``880 + 200 k`` minus the 30 px half width."""
    return float(ph.FIRST_PIPE_X + ph.PIPE_SPACING * k - ph.PIPE_HALF_WIDTH)


def is_double(gaps: np.ndarray) -> np.ndarray:
    """Which pipes of ``gaps (..., 2)`` have two openings: bool ``(...)``."""
    gaps = np.asarray(gaps)
    return gaps[..., 1] - gaps[..., 0] > ph.GAP_HEIGHT


def draw_pipe(ax: Axes, left: float, gap1: float, gap2: float, top: float = 0.0,
              bottom: float = ph.SCREEN_HEIGHT) -> None:
    """One pipe: green blocks from ``top`` to ``bottom`` around openings centred at ``gap1``, ``gap2`` px."""
    centres = sorted({float(gap1), float(gap2)})
    edges = [top, *(c + d for c in centres for d in (-ph.GAP_HALF, ph.GAP_HALF)), bottom]
    for y0, y1 in zip(edges[::2], edges[1::2]):
        if y1 > y0:
            ax.add_patch(Rectangle((left, y0), ph.PIPE_WIDTH, y1 - y0, fc=PIPE_COLOR, ec="#2d5a1b"))


def draw_world(ax: Axes, gaps: np.ndarray, left: float, right: float) -> None:
    """Sky and every pipe of ``gaps (P, 2)`` between world x ``left`` and ``right``, screen y pointing up."""
    ax.set_facecolor(SKY_COLOR)
    for k, (gap1, gap2) in enumerate(gaps):
        if right > pipe_left(k) and pipe_left(k) + ph.PIPE_WIDTH > left:
            draw_pipe(ax, pipe_left(k), gap1, gap2)
    ax.set_xlim(left, right)
    screen_y_axis(ax)
    ax.set_xlabel("world x (px)")


def draw_bird(ax: Axes, x: float, y: float) -> None:
    """The bird, a 15 px disc centred at ``(x, y)`` px (round when the aspect is equal), under the plan's dots."""
    ax.add_patch(Circle((x, y), ph.BIRD_RADIUS, facecolor=BIRD_COLOR, edgecolor="black", zorder=1.5))


def draw_chunks(ax: Axes, made: np.ndarray, chunks: np.ndarray, execute: int,
                colors: tuple[str, ...] = (BC_COLOR,)) -> tuple[list[Line2D], list[Line2D]]:
    """Predicted chunks in world coordinates: the ``execute`` played targets filled, the rest as rings.

    Consecutive chunks take turns in ``colors`` so that overlapping ones stay
    apart; all chunks of one colour are one line, which keeps a redraw fast.

    Args:
        made: ``(Q,)`` the steps they were predicted at. chunks: ``(Q, chunk)`` targets in [0, 1].

    Returns:
        the lines of the executed dots and of the discarded rings, one per colour (for a legend).
    """
    made, chunks = np.atleast_1d(made), np.atleast_2d(chunks)
    size = chunks.shape[1]
    cx = ph.BIRD_X + ph.PIPE_SPEED * (made[:, None] + np.arange(size + 1))  # (Q, chunk + 1) world px
    cy = np.concatenate([chunks * ph.SCREEN_HEIGHT, np.full((len(made), 1), np.nan)], axis=1)  # NaN: pen up
    executed, discarded = [], []
    for n, color in enumerate(colors):
        x, y = cx[n :: len(colors)], cy[n :: len(colors)]
        ax.plot(x.ravel(), y.ravel(), color=color, lw=1.0, alpha=0.6)
        executed += ax.plot(x[:, :execute].ravel(), y[:, :execute].ravel(), "o", color=color, ms=7, mec="black",
                            mew=0.6, label=f"executed: the first {execute} of {size}" if n == 0 else None)
        discarded += ax.plot(x[:, execute:].ravel(), y[:, execute:].ravel(), "o", mfc="white", mec=color, ms=7,
                             mew=1.5, label="predicted, then discarded" if n == 0 else None)
    return executed, discarded


def double_pipe_stage(ax: Axes, extent: float = 140.0) -> None:
    """The single pipe before a double pipe and the double pipe itself, ``extent`` px around the wall's centre."""
    draw_pipe(ax, -ph.PIPE_SPACING, 0.0, 0.0, -400, 400)  # the single opening lines up with the wall
    draw_pipe(ax, 0.0, -HALF, HALF, -400, 400)
    ax.set_xlim(BEFORE, AFTER)
    wall_y_axis(ax, extent)
    ax.set_aspect("equal")
    ax.set_anchor("W")  # a square picture at the left: its legend goes right of it, its title over both
    ax.set_xlabel("world x from the double pipe (px)")


def chunk_at(episode: Episode, t: int) -> tuple[int, np.ndarray] | None:
    """The chunk played at step ``t``: (its step of prediction, ``(chunk,)`` targets); None for the expert."""
    if len(episode.chunks) == 0:
        return None
    q = max(int(np.searchsorted(episode.chunk_steps, t, side="right")) - 1, 0)
    return int(episode.chunk_steps[q]), episode.chunks[q]


def executed_steps(episode: Episode) -> int:
    """How many targets of each chunk were played: the spacing of the queries (10 by default)."""
    steps = episode.chunk_steps
    return int(steps[1] - steps[0]) if len(steps) > 1 else episode.chunks.shape[1]
