"""Regenerate every PNG in ``figures/`` from the code: ``python -m flappy.figures``.

``python -m flappy.figures --check`` draws them again into a temporary folder
and fails, naming the figure, when a committed PNG is missing, extra, or looks
different. Pictures are compared as decoded pixels (:func:`difference`): a pixel
has changed when no pixel within :data:`SHIFT_PX` of it in the other picture is
within :data:`PIXEL_LEVEL` of its colour, and a figure passes while at most
:data:`TOLERANCE` pixels changed (:data:`TRAINED_TOLERANCE` for figures of a
trained policy). So the float rounding of another CPU, which can move a trained
policy's curves by a pixel or two, passes, while a lost title, legend or label,
a changed number or a changed curve fails.

Everything is trained once per run, at seed 0: BC with :func:`flappy.recipes.bc_recipe`,
flow matching with :func:`flappy.recipes.flow_recipe` and DAgger from that BC
run (see :func:`escape_runs`); DAgger's rounds over seeds 0-4 are read from
``measurements/controls.json`` (:func:`dagger_round_means`). Then drawn with the
Agg backend at a fixed size and dpi, without timestamps or version strings in the
files: the same code writes the same bytes.
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import time
from collections.abc import Callable
from functools import cache
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from flappy import arguments, controls, files
from flappy.dagger import DaggerResult, dagger
from flappy.evaluate import EVAL_EPISODES, EvalResult, evaluate, evaluate_expert
from flappy.expert import Expert
from flappy.plots import chunking, controller, escape, frames, losses, task, trap
from flappy.plots import flow as flow_plots
from flappy.plots.base import SLIDE_DPI, SLIDE_STYLE
from flappy.recipes import Run, bc_recipe, flow_recipe

FIGURES_DIR = Path(__file__).resolve().parent.parent / "figures"
DPI = SLIDE_DPI  # shown one to one on a 1280x720 slide: one inch is 100 px
# A pixel counts as changed when it is more than PIXEL_LEVEL (of 0..255, in its most changed RGB channel) away from
# every pixel within SHIFT_PX of it in the other picture, either way round: a curve moved by a pixel or two is
# not a change, a glyph that went missing is. Figures of the env, the expert and the maths are drawn from float64
# numpy and come out identical; a figure of a trained policy moves with torch's float rounding (redrawn under
# ATEN_CPU_CAPABILITY=default, commit_targets changed 16 pixels, every other figure none). Measured on
# bc_hits_the_wall.png: its title painted white changes 4,384 pixels, its legend 5,337, one glyph about a hundred;
# its axes' interior moved by 1 or 2 px changes at most 10, the moved block's seams (the old mean |difference|
# rule, 3.0, let the lost title, 2.15, through).
SHIFT_PX = 2
PIXEL_LEVEL = 64
TOLERANCE = 20  # changed pixels
TRAINED_TOLERANCE = 400  # changed pixels, under a tenth of the smallest lost title or legend


@cache
def runs() -> tuple[Run, Run, EvalResult]:
    """BC trained and evaluated (recorded) on easy and on hard, and the hard expert evaluated: once."""
    easy = bc_recipe("easy", seed=0, record=True)
    hard = bc_recipe("hard", seed=0, record=True)
    expert = evaluate_expert(Expert("hard", seed=0), episodes=len(hard.result.lengths))
    return easy, hard, expert


@cache
def escape_runs() -> tuple[Run, DaggerResult, DaggerResult]:
    """Flow matching on hard (evaluated, recorded), and DAgger with each relabeller: once.

    DAgger starts from :func:`runs`' hard BC policy and demos, which is exactly
    where :func:`flappy.recipes.dagger_recipe` starts (the same demos and
    training; every round's lengths are the same), without training BC twice more.
    """
    _, hard, _ = runs()
    flow = flow_recipe("hard", seed=0, record=True)
    deterministic, stochastic = (
        dagger(hard.policy, hard.demos, relabeler, seed=0, eval_episodes=EVAL_EPISODES)
        for relabeler in ("deterministic", "stochastic")
    )
    return flow, deterministic, stochastic


def _hero(fig: Figure) -> None:
    _, hard, _ = runs()
    trap.plot_bc_hits_the_wall(hard.demos.episodes, hard.result.episodes, fig.subplots())


def _expert_branches(fig: Figure) -> None:
    trap.plot_expert_branches(runs()[1].demos.episodes, fig.subplots())


def _commit_targets(fig: Figure) -> None:
    _, hard, _ = runs()
    trap.plot_commit_targets(hard.demos, hard.policy, fig.subplots())


def _chunk_vs_expert(fig: Figure) -> None:
    _, hard, _ = runs()
    trap.plot_chunk_vs_expert(hard.demos, hard.policy, ax=fig.subplots())


def _pd_response(fig: Figure) -> None:
    controller.plot_pd_response(ax=fig.subplots())


def _easy_vs_hard(fig: Figure) -> None:
    top, bottom = fig.subplots(2, 1, sharex=True)
    task.plot_pipes("easy", seed=0, ax=top)
    task.plot_pipes("hard", seed=0, ax=bottom)
    for ax in (top, bottom):
        ax.set_aspect("auto")  # two rows of 1,950 x 448 px at one scale would be strips; each fills its row
        ax.set_ylabel("")
    top.set_xlabel("")
    fig.supylabel("screen y (px, 0 = top)", fontsize=plt.rcParams["axes.labelsize"])


def _receding_horizon(fig: Figure) -> None:
    easy, _, _ = runs()
    flight = evaluate(easy.policy, "easy", episodes=1, record=True).episodes[0]  # notebook 03's, and the widget's
    chunking.plot_receding_horizon(flight, ax=fig.subplots())


def _bc_frame(fig: Figure) -> None:
    _, hard, _ = runs()
    frames.plot_frame(hard.result.episodes[0], ax=fig.subplots())


def _training_curves(fig: Figure) -> None:
    easy, hard, _ = runs()
    losses.plot_training_curves({"easy": easy.history, "hard": hard.history}, fig.subplots())


def _mse_vs_l1(fig: Figure) -> None:
    losses.plot_mse_vs_l1(ax=fig.subplots())


def _crash_causes(fig: Figure) -> None:
    easy, hard, expert = runs()
    results = {"expert, hard": expert, "BC, easy": easy.result, "BC, hard": hard.result}
    trap.plot_crash_causes(results, fig.subplots())


def _flow_samples(fig: Figure) -> None:
    _, hard, _ = runs()
    flow = escape_runs()[0]
    state = flow_plots.commit_state(flow.demos)
    flow_plots.plot_flow_samples(flow.policy, state, flow.demos, hard.policy, ax=fig.subplots())


def _flow_branches(fig: Figure) -> None:
    escape.plot_policy_branches(escape_runs()[0].result.episodes, fig.subplots())


def _dagger_rounds(fig: Figure) -> None:
    escape.plot_dagger_rounds(dagger_round_means(), fig.subplots())


def dagger_round_means() -> dict[str, list[list[float]]]:
    """Each relabeller's per-seed mean length after every round, seeds 0-4, from ``measurements/controls.json``."""
    rows = controls.rows("dagger")
    return {f"{relabeler} relabeller": [seed["round_means"] for seed in rows[f"hard, DAgger, {relabeler}"]]
            for relabeler in ("deterministic", "stochastic")}


# name -> (how to draw it, size in inches, whether it shows a trained policy)
FIGURES: dict[str, tuple[Callable[[Figure], None], tuple[float, float], bool]] = {
    "bc_hits_the_wall": (_hero, (10.0, 4.6), True),
    "expert_branches": (_expert_branches, (10.0, 4.6), False),
    "commit_targets": (_commit_targets, (10.0, 4.6), True),
    "chunk_vs_expert": (_chunk_vs_expert, (10.0, 4.6), True),
    "pd_response": (_pd_response, (10.0, 4.4), False),
    "easy_vs_hard_pipes": (_easy_vs_hard, (11.0, 4.6), False),
    "receding_horizon": (_receding_horizon, (11.0, 4.6), True),
    "bc_frame": (_bc_frame, (10.0, 4.6), True),
    "training_curves": (_training_curves, (10.0, 4.4), True),
    "mse_vs_l1": (_mse_vs_l1, (10.0, 4.6), False),
    "crash_causes": (_crash_causes, (10.0, 4.2), True),
    "flow_samples": (_flow_samples, (10.0, 4.6), True),
    "flow_branches": (_flow_branches, (10.0, 4.6), True),
    "dagger_rounds": (_dagger_rounds, (10.0, 4.6), False),  # drawn from measurements/controls.json
}


def tolerance(name: str) -> int:
    """The most changed pixels (:func:`difference`) that figure ``name`` may show and still pass the check."""
    return TRAINED_TOLERANCE if FIGURES[name][2] else TOLERANCE


def draw(name: str, folder: Path) -> Path:
    """Draw figure ``name`` into ``folder / name.png`` and return the path."""
    with plt.rc_context(SLIDE_STYLE):
        fig = make_figure(name)
        try:
            path = folder / f"{name}.png"
            png = io.BytesIO()
            fig.savefig(png, format="png", dpi=DPI, metadata={"Software": None})
            files.write_bytes(path, png.getvalue())
        finally:
            plt.close(fig)
    return path


def make_figure(name: str) -> Figure:
    """Figure ``name`` drawn at its slide size (under the caller's style: :func:`draw` uses the slide style)."""
    make, size, _ = FIGURES[name]
    fig = plt.figure(figsize=size, dpi=DPI, layout="constrained")
    make(fig)
    return fig


def write_all(folder: Path = FIGURES_DIR) -> list[Path]:
    """Draw every figure of :data:`FIGURES` into ``folder`` (created if needed)."""
    folder.mkdir(parents=True, exist_ok=True)
    return [draw(name, folder) for name in FIGURES]


def difference(a: Path, b: Path) -> float:
    """How many pixels of two PNGs changed beyond a shift of :data:`SHIFT_PX`; inf if their sizes differ.

    A pixel has changed when it differs by more than :data:`PIXEL_LEVEL` (of 0..255, in its most changed
    RGB channel) from every pixel within ``SHIFT_PX`` rows and columns of it in the other picture, in
    either direction (a glyph erased from ``b`` is caught from ``a``'s side, a glyph added from ``b``'s).
    """
    x = np.asarray(Image.open(a).convert("RGB"), dtype=np.int16)
    y = np.asarray(Image.open(b).convert("RGB"), dtype=np.int16)
    if x.shape != y.shape:
        return float("inf")
    return float(max(_unmatched(x, y), _unmatched(y, x)))


def _unmatched(x: np.ndarray, y: np.ndarray) -> int:
    """Pixels of ``x (H, W, 3)`` with no pixel of ``y`` within SHIFT_PX of them and PIXEL_LEVEL of their colour."""
    rows, cols = np.nonzero(np.abs(x - y).max(axis=2) > PIXEL_LEVEL)  # only these can have changed
    height, width, _ = y.shape
    unmatched = np.ones(len(rows), dtype=bool)
    for dy in range(-SHIFT_PX, SHIFT_PX + 1):
        for dx in range(-SHIFT_PX, SHIFT_PX + 1):
            near = y[np.clip(rows + dy, 0, height - 1), np.clip(cols + dx, 0, width - 1)]  # (n, 3)
            unmatched &= np.abs(x[rows, cols] - near).max(axis=1) > PIXEL_LEVEL
    return int(unmatched.sum())


def check(folder: Path = FIGURES_DIR, tolerance_of: Callable[[str], float] = tolerance) -> list[str]:
    """Regenerate into a temporary folder and compare with ``folder``: one message per problem."""
    problems = []
    committed = {p.stem for p in folder.glob("*.png")}
    for name in sorted(committed - set(FIGURES)):
        problems.append(f"figures/{name}.png is not drawn by flappy.figures: delete it or add it to FIGURES")
    with tempfile.TemporaryDirectory() as tmp:
        for path in write_all(Path(tmp)):
            if path.stem not in committed:
                problems.append(f"figures/{path.name} is missing: run python -m flappy.figures and commit it")
                continue
            diff, allowed = difference(path, folder / path.name), tolerance_of(path.stem)
            if diff > allowed:
                problems.append(
                    f"figures/{path.name} differs from the code's drawing ({diff:.0f} pixels changed > "
                    f"{allowed}): run python -m flappy.figures and commit it"
                )
    return problems


def main(argv: list[str] | None = None) -> int:
    return files.run_tool("python -m flappy.figures", lambda: run(argv))


def run(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flappy.figures", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if figures/ is not what the code draws")
    parser.add_argument("--out", type=arguments.path_type, default=FIGURES_DIR, help="the folder to write or check")
    args = parser.parse_args(argv)
    matplotlib.use("Agg")  # the command line draws off screen; importing this module leaves the caller's backend
    start = time.perf_counter()
    if args.check:
        problems = check(args.out)
        for problem in problems:
            print(problem, file=sys.stderr)
        print(f"{len(FIGURES)} figures checked in {time.perf_counter() - start:.1f} s: "
              + ("FAILED" if problems else "all match"))
        return 1 if problems else 0
    paths = write_all(args.out)
    print(f"wrote {len(paths)} figures to {args.out} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
