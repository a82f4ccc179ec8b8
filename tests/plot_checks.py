"""What every test of a plot function checks: it draws on the Axes it is given, or makes one; it reads on a slide."""

import re

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.text import Text

from flappy.plots.base import MIN_LINE_PT, MIN_TEXT_PX, SLIDE_DPI, SLIDE_FIGSIZE, shown_px


def draws_on_given_axes(draw) -> Axes:
    """``draw(ax)`` returns ``ax``, opens no figure and draws something; ``draw(None)`` makes its own Axes."""
    fig, ax = plt.subplots()
    before = plt.get_fignums()
    assert draw(ax) is ax
    assert plt.get_fignums() == before, "with an ax given, no new figure may be opened"
    assert ax.has_data() or ax.images or ax.patches
    plt.close(fig)
    made = draw(None)
    assert isinstance(made, Axes)
    return made


def title_of(ax: Axes) -> str:
    """The Axes' title wherever it sits (the slide style puts it at the left), lines joined by spaces."""
    text = next((t for t in (ax.get_title(loc) for loc in ("center", "left", "right")) if t), "")
    return " ".join(text.split())


def small_texts(fig, smallest: float = MIN_TEXT_PX) -> list[str]:
    """Every visible, non-empty text of ``fig`` (drawn first, so that the ticks exist) under ``smallest`` px
    as shown on a 1280x720 slide (:func:`flappy.plots.base.shown_px`): titles, labels, tick labels, legends."""
    fig.canvas.draw()
    return [f"{t.get_text()!r} at {t.get_fontsize():g} pt, {shown_px(t.get_fontsize(), fig):.1f} px on the slide"
            for t in fig.findobj(Text)
            if t.get_visible() and t.get_text().strip() and shown_px(t.get_fontsize(), fig) < smallest]


def smallest_text_px(fig) -> float:
    """The smallest visible text of ``fig`` as shown on a 1280x720 slide, px."""
    fig.canvas.draw()
    return min(shown_px(t.get_fontsize(), fig) for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip())


CODE_NAME = re.compile(r"\b[a-z]+_[a-z0-9_]+\b")  # an identifier such as between_gaps or dist_to_pipe


def code_names(fig) -> list[str]:
    """Every visible text of ``fig`` that shows a code name instead of plain words."""
    fig.canvas.draw()
    return [t.get_text() for t in fig.findobj(Text) if t.get_visible() and CODE_NAME.search(t.get_text())]


def lower_case_captions(fig) -> list[str]:
    """Every title of ``fig`` (the figure's and its Axes', at any place) that starts with a lower-case letter."""
    titles = [fig._suptitle] if fig._suptitle is not None else []
    titles += [getattr(ax, name) for ax in fig.axes for name in ("title", "_left_title", "_right_title")]
    return [t.get_text() for t in titles if t.get_text().strip() and t.get_text().lstrip()[0].islower()]


def thin_curves(fig, thinnest: float = MIN_LINE_PT) -> list[str]:
    """The main curves (lines with a legend label, drawn as lines) of ``fig``'s Axes thinner than ``thinnest`` pt."""
    return [f"{line.get_label()!r} at {line.get_linewidth():g} pt" for ax in fig.axes for line in ax.get_lines()
            if not line.get_label().startswith("_") and line.get_linestyle() not in ("None", "", " ")
            and line.get_linewidth() < thinnest]


def assert_legible(fig, name: str) -> None:
    """No text under 18 px on the slide, no code name, titles in upper case, no main curve under 2 pt, and
    small enough for a 1280x720 slide."""
    assert not small_texts(fig), f"{name}: text too small for the back row: {small_texts(fig)}"
    assert not code_names(fig), f"{name}: code names on a slide, say them in words: {code_names(fig)}"
    assert not lower_case_captions(fig), f"{name}: a caption starts in lower case: {lower_case_captions(fig)}"
    assert not thin_curves(fig), f"{name}: curves too thin for a projector: {thin_curves(fig)}"
    width, height = fig.get_size_inches()
    assert width <= SLIDE_FIGSIZE[0] and height <= SLIDE_FIGSIZE[1], f"{name}: {width} x {height} in overflows a slide"
    assert fig.dpi == SLIDE_DPI, f"{name}: drawn at {fig.dpi} dpi, shown at {SLIDE_DPI}"
