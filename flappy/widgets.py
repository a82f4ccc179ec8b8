"""Live demos for class: ipywidgets that a lecturer drives while the students watch.

Each widget opens on the picture that its static twin in :mod:`flappy.plots`
draws with default arguments, so a notebook read without a kernel still shows
the lesson. Pictures are drawn off-screen (a bare matplotlib ``Figure``, no
pyplot, so nothing is shown twice and no ipympl is needed) in the slide style of
:mod:`flappy.plots.base` at its size and dpi (the static twin's pixels), and
handed to an ``ipywidgets.Image`` as PNG bytes, shown at their own width so that
the browser never stretches them. A redraw takes under 0.3 s of kernel CPU
(``benchmarks/bench_widgets.py``; the chunking widget flies its episodes once, when
it is made), a frame of the episode player a few milliseconds; a drag draws only
its latest value (:class:`~flappy.widget_canvas.Canvas`).
Sliders never move each other, except where the widget says so.

| widget | its static twin |
|---|---|
| :func:`pd_controller_widget` | ``plot_pd_response()`` |
| :func:`chunking_widget` | ``plot_receding_horizon(simulate_chunking(policy))`` |
| :func:`bimodal_mse_widget` | ``plot_mse_vs_l1()`` |
| :func:`episode_player` | ``plot_frame(episode)`` |
| :func:`fly` (the student flies; :mod:`flappy.fly`) | ``FlappyBirdEnv(render_mode="rgb_array").render()`` at reset |
"""

from __future__ import annotations

from functools import cache

import ipywidgets as W
import numpy as np
import torch
from matplotlib.axes import Axes

from flappy import physics as ph
from flappy.chunking import ACTION_CHUNK, EXECUTE_STEPS
from flappy.cpu import small_net_cpu
from flappy.env import MAX_STEPS
from flappy.evaluate import EVAL_SEED, ChunkController, Policy, evaluate
from flappy.plots.base import MODES
from flappy.plots.chunking import busiest_window, plot_receding_horizon
from flappy.plots.controller import plot_pd_response
from flappy.plots.frames import default_step, episode_frame, frame_caption
from flappy.plots.losses import bimodal_targets, plot_mse_vs_l1
from flappy.rollout import Episode, rollout
from flappy.widget_canvas import Canvas, Demo, frame_png, native

_ROW = W.Layout(flex_flow="row wrap")  # sliders wrap onto a second row in a narrow cell


def _wide() -> dict:
    """A slider's layout and style: wide enough to aim, with room for its whole name."""
    return {"layout": W.Layout(width="470px", max_width="100%"), "style": {"description_width": "175px"}}


def _slider(description: str, value: float, low: float, high: float, step: float) -> W.FloatSlider:
    return W.FloatSlider(value=value, min=low, max=high, step=step, description=description,
                         continuous_update=True, **_wide())


def pd_controller_widget() -> W.VBox:
    """Move the target (and the gains), watch the bird follow: the PD controller of notebook 01.

    Opens on ``plot_pd_response()``: a jump from the middle of the screen to 0.25,
    which the bird takes about 40 steps to reach without overshoot, and the same
    jump without damping (``kd = 0``), which overshoots.

    Returns:
        a VBox: the picture above sliders ``target``, ``kp`` and ``kd``.
    """
    canvas = Canvas((10.0, 4.4), (0.1, 0.15, 0.7, 0.84))  # room for a two-line title and the legend
    target = _slider("target (0 = top)", 0.25, 0.05, 0.95, 0.01)
    kp = _slider("kp", ph.KP, 0.5, 8.0, 0.1)
    kd = _slider("kd", ph.KD, 0.0, 3.0, 0.05)

    def redraw(_: object = None) -> None:
        values = target.value, kp.value, kd.value
        canvas.request(values, lambda ax: plot_pd_response(*values, ax=ax))

    for slider in (target, kp, kd):
        slider.observe(redraw, names="value")
    redraw()
    box = Demo([canvas.image, W.HBox([target, kp, kd], layout=_ROW)], canvas.image.value)
    box.canvas = canvas
    return box


@cache
def default_policy(difficulty: str = "easy") -> Policy:
    """BC trained with the series' recipe (seed 0), once per session: the chunking widget's default."""
    from flappy.recipes import bc_recipe

    return bc_recipe(difficulty, seed=0, eval_episodes=None).policy


def simulate_chunking(
    policy: Policy,
    difficulty: str = "easy",
    execute: int = EXECUTE_STEPS,
    steps: int = MAX_STEPS,
    seed: int = EVAL_SEED,
) -> Episode:
    """Fly one episode (at most ``steps`` steps) executing ``execute`` of each predicted chunk.

    Introduced in notebook 03. The policy predicts its whole chunk (20 targets)
    at every query; only how many of them are played before the next query
    changes, so any ``1 <= execute <= 20`` can be tried without retraining.
    (Predicting fewer targets is a different network, trained on shorter
    chunks: notebook 03's table ``chunk`` measures that.) With the defaults it
    is the episode of ``evaluate(policy, difficulty, episodes=1, record=True).episodes[0]``.

    Returns:
        the recorded :class:`~flappy.rollout.Episode`, with ``chunk_steps`` and ``(Q, 20)`` chunks.
    """
    result = evaluate(policy, difficulty, 1, seed, execute=execute, record=True, max_steps=steps)
    return result.episodes[0]


class _EveryExecute:
    """A :class:`~flappy.evaluate.ChunkController` whose episode ``i`` re-plans every ``executes[i]`` steps."""

    def __init__(self, policy: Policy, executes: np.ndarray):
        self.policy, self.executes = policy, executes
        self.chunks = np.zeros((len(executes), ACTION_CHUNK), dtype=np.float32)
        self.made: list[list[tuple[int, np.ndarray]]] = [[] for _ in executes]

    def reset(self, num_envs: int) -> None:
        self.made = [[] for _ in range(num_envs)]

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray:
        due = np.flatnonzero(t % self.executes == 0)
        self.chunks[due] = ChunkController(self.policy, ACTION_CHUNK, 1).predict(obs[due])
        for i in due:
            self.made[i].append((t, self.chunks[i].copy()))
        return self.chunks[np.arange(len(self.executes)), t % self.executes]


def simulate_every_execute(
    policy: Policy, difficulty: str = "easy", steps: int = MAX_STEPS, seed: int = EVAL_SEED
) -> dict[int, Episode]:
    """:func:`simulate_chunking` for every ``execute`` from 1 to 20 at once: one batch, 20 times cheaper.

    The 20 episodes share the seed (the same pipes) and fly in lockstep; episode
    ``execute - 1`` queries the policy every ``execute`` steps. Each equals
    ``simulate_chunking(policy, difficulty, execute, steps, seed)`` up to float
    rounding (about 1e-5 px: a batch sums the network's products in another order).

    Returns:
        ``{execute: Episode}``, each with its ``chunk_steps`` and ``(Q, 20)`` chunks.
    """
    executes = np.arange(1, ACTION_CHUNK + 1)
    controller = _EveryExecute(policy, executes)
    was_training = isinstance(policy, torch.nn.Module) and policy.training
    if isinstance(policy, torch.nn.Module):
        policy.eval()
    try:
        with small_net_cpu():
            result = rollout(controller, difficulty, len(executes), [seed] * len(executes), max_steps=steps)
    finally:
        if was_training:
            policy.train()
    flights = {}
    for execute, episode, made in zip(executes, result.episodes, controller.made):
        made = [(t, chunk) for t, chunk in made if t < episode.length]
        episode.chunk_steps = np.array([t for t, _ in made], dtype=np.int64)
        episode.chunks = np.stack([chunk for _, chunk in made])
        flights[int(execute)] = episode
    return flights


def chunking_widget(
    policy: Policy | None = None, difficulty: str = "easy", steps: int = MAX_STEPS, seed: int = EVAL_SEED
) -> W.VBox:
    """Change how many of the 20 predicted targets a policy executes before it re-plans, and fly again.

    Introduced in notebook 03. Opens on execute 10 of 20, on exactly the
    picture of ``plot_receding_horizon(evaluate(policy, difficulty, episodes=1,
    record=True).episodes[0])``: the same episode, the same :func:`busiest_window`.
    The same seeded episode is flown once for each of the 20 values, up to the end
    of that window (:func:`simulate_every_execute`, in one batch, when the widget
    is made), so a change only draws; it shows the same stretch; if the bird
    crashes before, the last 90 steps before its crash.

    Args:
        policy: a trained chunk policy; by default :func:`default_policy` (trains once, ~3 s).
        difficulty: where to fly. steps: the longest flight, whose busiest stretch is shown. seed: the episode's seed.

    Returns:
        a VBox: the picture above the slider ``executed``; its ``window`` is the ``(start, stop)`` steps shown.
    """
    policy = default_policy(difficulty) if policy is None else policy
    window = busiest_window(simulate_chunking(policy, difficulty, steps=steps, seed=seed))
    canvas = Canvas((11.0, 4.6), (0.08, 0.145, 0.72, 0.86))
    execute = W.IntSlider(value=EXECUTE_STEPS, min=1, max=ACTION_CHUNK, description="executed", **_wide())

    flights = simulate_every_execute(policy, difficulty, window[1], seed)  # a redraw only draws
    # the opening picture is the static twin's bit for bit: its own episode, not the batch's
    flights[EXECUTE_STEPS] = simulate_chunking(policy, difficulty, EXECUTE_STEPS, window[1], seed)

    def plot(executed: int, ax: Axes) -> None:
        episode = flights[executed]
        shown = window if episode.length >= window[1] else (max(0, episode.length - 90), episode.length)
        plot_receding_horizon(episode, *shown, ax=ax)

    def redraw(_: object = None) -> None:
        executed = execute.value
        canvas.request(executed, lambda ax: plot(executed, ax))

    execute.observe(redraw, names="value")
    redraw()
    box = Demo([canvas.image, W.HBox([execute], layout=_ROW)], canvas.image.value)
    box.canvas = canvas
    box.window = window  # the (start, stop) steps shown: busiest_window of the static twin's episode
    return box


_NOTE = "<span style='font-size: 18px'>{}</span>"


def bimodal_mse_widget() -> W.VBox:
    """Move two modes of targets and their mixing weight: where do MSE's and L1's best guesses land?

    Introduced in notebook 05. Opens on ``plot_mse_vs_l1()``: 60% of the targets at
    the upper gap, 40% at the lower one, 150 px apart; the mean (MSE's minimiser)
    lands in the wall between them, the median (L1's) in the upper gap. At a
    50/50 share every height between the modes ties for L1 (the title says so). The sliders move freely, never
    each other: the two modes may come close, overlap or swap, and the title says
    where the mean and the median land then (gaps named by height).

    Returns:
        a VBox: the picture above sliders ``upper``, ``lower`` (px) and ``share upper``.
    """
    canvas = Canvas((10.0, 4.6), (0.09, 0.145, 0.74, 0.84))
    low, high = 40.0, 408.0
    upper = _slider("upper mode (px)", MODES[0], low, high, 1.0)
    lower = _slider("lower mode (px)", MODES[1], low, high, 1.0)
    weight = _slider("share upper", 0.6, 0.0, 1.0, 0.05)

    def redraw(_: object = None) -> None:
        values = upper.value, lower.value, weight.value
        canvas.request(values, lambda ax: plot_mse_vs_l1(bimodal_targets(*values), ax, modes=values[:2]))

    for slider in (upper, lower, weight):
        slider.observe(redraw, names="value")
    redraw()
    box = Demo([canvas.image, W.HBox([upper, lower, weight], layout=_ROW)], canvas.image.value)
    box.canvas = canvas
    return box


def episode_player(episode: Episode, step: int | None = None, stride: int = 2, interval: int = 60) -> W.VBox:
    """Replay a recorded episode frame by frame, with the plan the bird is following drawn on it.

    Introduced in notebook 06 (BC on hard, then the expert).
    A policy's frames show its current chunk (executed targets vermillion, discarded
    ones white, all ringed in black over the bird); the expert's show its next 20 targets in blue.

    Args:
        episode: a recorded :class:`~flappy.rollout.Episode`.
        step: the frame to open on; by default ``default_step(episode)``, the
            frame ``plot_frame(episode)`` draws (just before a crash, or just
            after the expert's first coin flip).
        stride, interval: the Play button advances ``stride`` steps every ``interval`` ms.

    Returns:
        a VBox: the frame, a Play button linked to a step slider, and a caption.
    """
    start = default_step(episode) if step is None else int(np.clip(step, 0, episode.length))
    image = W.Image(value=frame_png(episode_frame(episode, start)), format="png", layout=native(ph.SCREEN_WIDTH))
    slider = W.IntSlider(value=start, min=0, max=episode.length, description="step",
                         layout=W.Layout(width="600px", max_width="100%"), style={"description_width": "60px"})
    play = W.Play(value=start, min=0, max=episode.length, step=stride, interval=interval)
    W.link((play, "value"), (slider, "value"))
    caption = W.HTML(_NOTE.format(frame_caption(episode, start)))

    def show(change: dict) -> None:
        image.value = frame_png(episode_frame(episode, change["new"]))
        caption.value = _NOTE.format(frame_caption(episode, change["new"]))

    slider.observe(show, names="value")
    return Demo([image, W.HBox([play, slider]), caption], image.value)


def fly(difficulty: str = "hard", seed: int = 0, folder: str | None = None, name: str = "pilot") -> W.VBox:
    """Fly the bird yourself with the pointer, live; with a ``folder``, each finished flight is saved there.

    Introduced in notebook 06. The widget, its arguments and ``box.game`` are :func:`flappy.fly.fly`'s.
    """
    from flappy.fly import fly as fly_widget  # anywidget loads only when a notebook flies

    return fly_widget(difficulty, seed, folder, name)
