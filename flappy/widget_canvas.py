"""The widgets' picture: one off-screen matplotlib figure drawn into an ``ipywidgets.Image``.

Introduced with :mod:`flappy.widgets`, whose demos draw their pictures here: a
bare matplotlib ``Figure`` (no pyplot, so nothing is shown twice and no ipympl is
needed) in the slide style of :mod:`flappy.plots.base`, at the static twins' size
and dpi, handed to the Image as PNG bytes shown at their own width. A drag's
stream of slider values is coalesced (:class:`Canvas`); a demo's output also
carries its opening picture (:class:`Demo`).
"""

from __future__ import annotations

import base64
import io
import threading
import time
from collections.abc import Callable

import ipywidgets as W
import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from flappy.plots.base import SLIDE_DPI, SLIDE_STYLE

DPI = SLIDE_DPI  # the static twins' dpi: a picture's pixels are shown one to one, never stretched


def native(width: int) -> W.Layout:
    """An Image layout that shows ``width`` px one to one, shrinking (never growing) to fit a narrow cell."""
    return W.Layout(width=f"{width}px", max_width="100%", height="auto")


class Canvas:
    """One off-screen figure with a single Axes, redrawn into an ``ipywidgets.Image``.

    A drag sends a stream of slider values, faster than a picture can be drawn. In a
    kernel, :meth:`request` therefore draws in a worker thread and keeps only the latest
    request waiting while it draws: the values in between are dropped, a draw overtaken
    by a newer value stops before rendering (unless the picture on screen is older than
    ``FOLLOW``), and the picture is final about one draw after the hand stops. Pictures
    already drawn are kept by ``key`` (the slider values), so going back to a value
    costs nothing. Outside a kernel (tests, benchmarks) a request draws at once.
    """

    KEEP = 64  # pictures kept: a few drags back and forth over a slider (about 100 kB each)
    FOLLOW = 0.4  # s: during a drag, a picture at least this often (a draw in between may be given up)

    def __init__(self, figsize: tuple[float, float], margins: tuple[float, float, float, float]):
        # Fixed margins (left, bottom, right, top): a layout engine would double the time of a redraw.
        with mpl.rc_context(SLIDE_STYLE):
            self.figure, self.margins = Figure(figsize=figsize, dpi=DPI), margins
        FigureCanvasAgg(self.figure)
        self.image = W.Image(format="png", layout=native(round(figsize[0] * DPI)))
        self.background = _in_kernel()
        self._pictures: dict[object, bytes] = {}
        self._waiting: tuple[object, Callable[[Axes], object]] | None = None
        self._latest: object = None
        self._shown = 0.0  # time.monotonic() when the worker last showed a picture
        self._lock = threading.Lock()
        self._idle = threading.Event()
        self._idle.set()

    def draw(self, plot: Callable[[Axes], object]) -> bytes:
        """Draw ``plot(ax)`` now and show it; returns the PNG."""
        self.image.value = png = self._render(plot)
        return png

    def _render(self, plot: Callable[[Axes], object], stale: Callable[[], bool] = lambda: False) -> bytes | None:
        """The PNG of ``plot(ax)``; None if ``stale()`` turns True before the costly steps (rendering, encoding)."""
        with mpl.rc_context(SLIDE_STYLE):  # the slide's fonts and lines, whatever the notebook's style
            self.figure.clear()  # which also resets the margins
            self.figure.subplots_adjust(*self.margins)
            plot(self.figure.add_subplot())
            if stale():
                return None
            self.figure.canvas.draw()  # once: savefig would render the figure a second time
        if stale():
            return None
        return frame_png(np.asarray(self.figure.canvas.buffer_rgba())[..., :3])

    def request(self, key: object, plot: Callable[[Axes], object]) -> None:
        """Show the picture of ``key`` (kept, or drawn by ``plot(ax)``), dropping any older request still waiting."""
        with self._lock:
            self._latest = key
            if key in self._pictures:
                self._waiting = None
                self.image.value = self._pictures[key]
                return
        if not self.background or not self.image.value:  # the first picture is there when the cell ends
            self._keep(key, self.draw(plot))
            return
        with self._lock:
            start, self._waiting = self._waiting is None and self._idle.is_set(), (key, plot)
            if start:
                self._idle.clear()
        if start:
            threading.Thread(target=self._drain, daemon=True, name="flappy-widget-redraw").start()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until no redraw is running or waiting (True), or ``timeout`` s pass (False)."""
        return self._idle.wait(timeout)

    def _overtaken(self) -> bool:
        """A newer value is waiting, and the picture on screen is recent: give up this one for it.

        During a long drag a picture is still shown every ``FOLLOW`` seconds, so the picture follows the hand.
        """
        return self._waiting is not None and time.monotonic() - self._shown < self.FOLLOW

    def _keep(self, key: object, png: bytes) -> None:
        self._pictures[key] = png
        while len(self._pictures) > self.KEEP:
            del self._pictures[next(iter(self._pictures))]

    def _drain(self) -> None:
        try:
            while True:
                with self._lock:
                    if self._waiting is None:
                        self._idle.set()
                        return
                    (key, plot), self._waiting = self._waiting, None
                png = self._render(plot, self._overtaken)
                if png is None:
                    continue  # a newer value came while drawing: draw that one instead
                with self._lock:
                    self._keep(key, png)
                    if key == self._latest:  # a kept picture shown meanwhile stays
                        self.image.value, self._shown = png, time.monotonic()
        finally:
            self._idle.set()


class Demo(W.VBox):
    """A widget's box whose output also carries its opening picture as ``image/png``.

    Where the widget cannot be drawn (a notebook opened before its kernel has run:
    the saved output names a widget the new kernel does not have), JupyterLab's deck
    (``flappy/labextension``), nbviewer and GitHub show that picture, not the widget's
    text repr.
    """

    def __init__(self, children: list[W.Widget], picture: bytes, **kwargs):
        super().__init__(children, **kwargs)
        self.picture = picture

    def _repr_mimebundle_(self, **kwargs) -> dict:
        data = super()._repr_mimebundle_(**kwargs)
        data["image/png"] = base64.b64encode(self.picture).decode("ascii")
        return data


def _in_kernel() -> bool:
    """Whether this runs in a Jupyter kernel (where slider events arrive while a picture is drawn)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    return getattr(get_ipython(), "kernel", None) is not None



def frame_png(frame: np.ndarray) -> bytes:
    """Encode an ``(H, W, 3)`` uint8 frame as PNG bytes, fast (light compression)."""
    buffer = io.BytesIO()
    Image.fromarray(frame).save(buffer, format="png", compress_level=1)
    return buffer.getvalue()
