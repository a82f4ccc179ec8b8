"""Fly it yourself: the student pilots the bird live, and every finished flight can become a flight file.

Called as ``fb.widgets.fly()``. One physics: the front end (``flappy/fly.js``, an
`anywidget <https://anywidget.dev>`_) runs the clock and draws, and this kernel's
:class:`~flappy.env.FlappyBirdEnv` steps the flight. About 30 times a second the
front end sends the pilot's target height (the pointer's height over the picture,
0 is the top; Up/Down or W/S move it by ``KEY_STEP``), unless two steps are already
out unanswered (a tick is then skipped, never queued); :meth:`Game.step`
steps the env with it, records it, and replies with what to draw. A finished
flight is kept in :attr:`Game.flights` and, given a ``folder``, saved with
:func:`flappy.flights.save`, which replays the targets in the env before writing.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, NamedTuple

import anywidget
import ipywidgets as W
import numpy as np
import traitlets
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flappy import arguments
from flappy import physics as ph
from flappy.env import MAX_STEPS, FlappyBirdEnv
from flappy.plots.base import OKABE_ITO, SLIDE_DPI
from flappy.plots.screen import BIRD_YELLOW, DRAWN_GAP_HALF, PIPE_GREEN, SKY
from flappy.widget_canvas import Demo, frame_png

TICK_MS = 33  # the front end's clock: about 30 steps a second, the env's render_fps
KEY_STEP = 0.02  # how far one press of Up/Down (W/S) moves the target, a fraction of the screen height
CAUSE_WORDS = {"between_gaps": "hit the wall between the gaps", "pipe": "hit a pipe",
               "ceiling": "hit the ceiling", "floor": "hit the floor", None: f"reached {MAX_STEPS} steps"}


class Finished(NamedTuple):
    """A finished flight, kept in memory: its seed, the pilot's targets, its length, its crash cause (None: the cap)."""

    seed: int
    targets: tuple[float, ...]
    length: int
    cause: str | None


def constants() -> dict[str, Any]:
    """The geometry and colours the front end draws with: those of :mod:`flappy.plots.screen`, never retyped."""
    rgb = lambda colour: f"rgb({', '.join(str(int(c)) for c in colour)})"  # noqa: E731
    return {"width": ph.SCREEN_WIDTH, "height": ph.SCREEN_HEIGHT, "bird_x": ph.BIRD_X, "bird_radius": ph.BIRD_RADIUS,
            "pipe_half_width": ph.PIPE_HALF_WIDTH, "drawn_gap_half": DRAWN_GAP_HALF, "max_steps": MAX_STEPS,
            "sky": rgb(SKY), "pipe": rgb(PIPE_GREEN), "bird": rgb(BIRD_YELLOW), "line": OKABE_ITO["vermillion"],
            "tick_ms": TICK_MS, "key_step": KEY_STEP}


def check_name(name: object) -> str | None:
    """None if ``name`` can name a pilot's flights (:data:`flappy.flights.PILOT_NAME`), else what is wrong, in words."""
    from flappy.flights import PILOT_NAME

    if isinstance(name, str) and PILOT_NAME.fullmatch(name):
        return None
    return (f"a pilot's name is 1-40 letters, digits, - or _ (got {name!r}): "
            "flights are not saved until it is")


class Game:
    """One pilot's flights in :class:`~flappy.env.FlappyBirdEnv`: what the front end's messages call.

    Flight ``n`` (counting from 0) flies seed ``seed + n``. Between flights (before
    :meth:`start`, after a crash or the step cap) :meth:`step` changes nothing.

    Args:
        difficulty: ``"easy"`` or ``"hard"``. seed: the first flight's seed.
        folder: where finished flights are saved (None: kept in memory only).
        name: the pilot, in the file names (letters, digits, - and _).
    """

    def __init__(self, difficulty: str = "hard", seed: int = 0, folder: str | Path | None = None,
                 name: str = "pilot"):
        self.difficulty = ph.check_difficulty(difficulty)
        self.seed = arguments.seed("seed", seed)
        self.folder = None if folder is None else Path(folder)
        self.env = FlappyBirdEnv(self.difficulty)
        self.flights: list[Finished] = []
        self.targets: list[float] = []
        self.running, self.status, self.driver = False, "", ""
        self.name = name
        self.env.reset(seed=self.seed)
        self.scene = self._scene(self.seed, False, None)

    @property
    def name(self) -> str:
        return self._name

    @name.setter
    def name(self, name: str) -> None:
        self._name, self.status = name, check_name(name) or ""

    @property
    def next_seed(self) -> int:
        return self.seed + len(self.flights)

    def start(self, driver: str = "") -> dict:
        """Start the next flight (seed ``seed + len(flights)``) in the front end's view ``driver``; returns its scene.

        A flight already running is not restarted: ``driver`` takes its clock over
        (the view that ran it may be gone, its output re-rendered).
        """
        if not self.running:
            self.env.reset(seed=self.next_seed)
            self.targets, self.running = [], True
        self.driver = driver
        self.scene = self._scene(self.next_seed, False, None)
        return self.scene

    def step(self, target: object) -> dict:
        """Step the running flight with the pilot's ``target`` (in [0, 1], 0 is the top); returns the scene to draw.

        Ends the flight on a crash or at the step cap (then it is kept, and saved
        if there is a folder). Without a running flight, or with a target that is
        not a finite number, nothing changes.
        """
        if not self.running or isinstance(target, bool) or not isinstance(target, (int, float)) \
                or not np.isfinite(target):
            return self.scene
        target = min(max(float(target), 0.0), 1.0)  # as the env clamps it: the flight file holds what was flown
        self.targets.append(target)
        _, _, terminated, truncated, info = self.env.step(target)
        done = terminated or truncated
        cause = info.get("crash_cause") if terminated else None
        self.running = not done
        self.scene = self._scene(self.next_seed, done, cause)  # before _finish counts the flight
        if done:
            self._finish(cause)
        return self.scene

    def close(self) -> None:
        """Drop a flight in progress: nothing is kept, nothing is written."""
        self.running, self.targets = False, []

    def _finish(self, cause: str | None) -> None:
        seed, length = self.next_seed, len(self.targets)
        self.flights.append(Finished(seed, tuple(self.targets), length, cause))
        if self.folder is None:
            self.status = f"flight {len(self.flights)} kept in memory (fly(folder=...) saves flights)"
        elif check_name(self.name):
            self.status = check_name(self.name)
        else:
            try:
                self.status = f"saved to {self._save(seed)}"
            except (OSError, ValueError) as error:  # a full disk, a folder not writable: say so, keep flying
                self.status = f"not saved: {error}"

    def _save(self, seed: int) -> Path:
        from flappy import flights

        self.folder.mkdir(parents=True, exist_ok=True)
        stem = f"{self.name}-{self.difficulty}-seed{seed}"
        k = 0
        while (self.folder / f"{stem}-{k:03d}.flight").exists():
            k += 1
        return flights.save(self.folder / f"{stem}-{k:03d}", difficulty=self.difficulty, seed=seed,
                            targets=list(self.targets), pilot=self.name)

    def _scene(self, seed: int, done: bool, cause: str | None) -> dict:
        t, gaps = len(self.targets), self.env.gaps  # one target per step since reset
        k = np.flatnonzero(~np.isnan(gaps[:, 0]))
        x = ph.pipe_x(k, t)
        shown = np.abs(x - ph.SCREEN_WIDTH / 2) < ph.SCREEN_WIDTH / 2 + ph.PIPE_HALF_WIDTH
        return {"y": self.env.bird_y, "pipes": [[int(a), float(g[0]), float(g[1])] for a, g in
                                                zip(x[shown], gaps[k[shown]])],
                "step": t, "score": int(ph.pipes_passed(np.array(t))), "seed": seed, "running": self.running,
                "done": done, "cause": cause, "words": CAUSE_WORDS[cause] if done else "",
                "next_seed": seed + 1 if done else seed, "driver": self.driver}


class FlyCanvas(anywidget.AnyWidget):
    """The front end's model: ``fly.js`` draws ``scene`` and sends ``start``/``step`` messages to :meth:`handle`."""

    _esm = Path(__file__).with_name("fly.js")
    constants = traitlets.Dict().tag(sync=True)
    scene = traitlets.Dict().tag(sync=True)  # drawn when a view is made: the start frame, later the last flight's end
    status = traitlets.Unicode("").tag(sync=True)

    def __init__(self, game: Game, **kwargs):
        super().__init__(constants=constants(), scene=game.scene, status=game.status, **kwargs)
        self.game = game
        self.cpu_s: list[float] = []  # kernel CPU of each message handled, s (time.process_time)
        self.on_msg(lambda _, content, buffers: self.handle(content))

    def handle(self, content: dict) -> None:
        """Answer one message of the front end with the scene to draw."""
        start = time.process_time()
        kind = content.get("kind") if isinstance(content, dict) else None
        if kind == "start":
            scene = self.game.start(str(content.get("view", "")))
        elif kind == "step":
            scene = self.game.step(content.get("target"))
        else:
            return
        self.send({"kind": "scene", **scene})
        if kind == "start" or scene["done"]:
            self.scene = scene  # a view made later (the notes window, a re-render) opens on it
        self.status = self.game.status
        self.cpu_s.append(time.process_time() - start)

    def close(self) -> None:
        self.game.close()
        super().close()


OPENING_STEP = 130  # the opening picture: the first flight's pipes 0 (a double in hard mode) and 1 on screen


def opening_picture(difficulty: str, seed: int) -> bytes:
    """The picture a notebook read without a kernel shows: the first flight's pipes ahead, and what to do.

    The env's own frame after ``OPENING_STEP`` steps of holding the middle of the
    screen (pipe 0 and pipe 1 on screen), with the instructions over its upper part, as PNG.
    """
    env = FlappyBirdEnv(difficulty, render_mode="rgb_array")
    env.reset(seed=seed)
    for _ in range(OPENING_STEP):
        env.step(0.5)
    figure = Figure(figsize=(ph.SCREEN_WIDTH / SLIDE_DPI, ph.SCREEN_HEIGHT / SLIDE_DPI), dpi=SLIDE_DPI)
    FigureCanvasAgg(figure)
    ax = figure.add_axes((0, 0, 1, 1))
    ax.imshow(env.render())
    ax.set_axis_off()
    words = ("Fly it yourself: run the cell, then click or press Space.\n"
             "The bird's target is your pointer's height (or Up/Down, W/S).")
    ax.text(ph.SCREEN_WIDTH / 2, 60, words, ha="center", va="center", fontsize=15, fontweight="bold",
            bbox={"facecolor": "white", "alpha": 0.75, "edgecolor": "none", "pad": 6})
    figure.canvas.draw()
    return frame_png(np.asarray(figure.canvas.buffer_rgba())[..., :3])


class FlyBox(Demo):
    """The widget :func:`fly` returns: its saved output also carries the start frame as ``image/png``."""

    def close(self) -> None:
        for child in self.children:
            child.close()
        super().close()


def fly(difficulty: str = "hard", seed: int = 0, folder: str | Path | None = None, name: str = "pilot") -> FlyBox:
    """Fly the bird yourself: the pointer's height over the picture is the bird's target height.

    A click or Space starts a flight; it ends on a crash or at 1000 steps, and the
    next click (or Restart) flies seed ``seed + 1``, then ``seed + 2``, ... With a
    ``folder``, each finished flight is saved there as
    ``{name}-{difficulty}-seed{seed}-{k:03d}.flight`` (the first unused ``k``) by
    :func:`flappy.flights.save`; a flight closed before its end writes nothing.

    Returns:
        a VBox: the game above a text box for the pilot's name. ``box.flights`` lists the
        finished flights (:class:`Finished`); ``box.game`` is the :class:`Game` (``start()``,
        ``step(target)``), ``box.canvas`` its front end.
    """
    game = Game(difficulty, seed, folder, name)
    canvas = FlyCanvas(game)
    pilot = W.Text(value=name, description="pilot", layout=W.Layout(width="320px"),
                   style={"description_width": "60px"})

    def rename(change: dict) -> None:
        game.name = change["new"]
        canvas.status = game.status

    pilot.observe(rename, names="value")
    box = FlyBox([canvas, pilot], opening_picture(difficulty, seed))
    box.game, box.canvas, box.pilot = game, canvas, pilot
    box.flights = game.flights  # the same list: every finished flight, (seed, targets, length, cause)
    return box
