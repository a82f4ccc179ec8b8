"""figures/ is what the code draws: ``python -m flappy.figures --check`` passes, and catches drift."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from PIL import Image
from trained_once import in_the_group

from flappy import figures


@pytest.mark.slow
@in_the_group
def test_committed_figures_match_the_code():
    """Retrains BC on easy and hard, flow matching and DAgger (two relabellers) once, redraws every figure
    (about 45 s). In this process, so that the tests of flow and DAgger reuse the runs (tests/trained_once.py);
    ``python -m flappy.figures --check`` is the same check from the command line."""
    assert figures.check() == []


@pytest.fixture
def one_figure(monkeypatch):
    """Shrink FIGURES to the PD response, which needs no training, so the checker itself is cheap to test."""
    monkeypatch.setattr(figures, "FIGURES", {"pd_response": figures.FIGURES["pd_response"]})


@pytest.mark.slow  # 7 s: draws every figure (measured with --durations on a busy 2-core machine)
def test_check_names_the_missing_extra_and_changed_figures(tmp_path, one_figure):
    missing = "figures/pd_response.png is missing: run python -m flappy.figures and commit it"
    assert figures.check(tmp_path) == [missing]
    figures.write_all(tmp_path)
    assert figures.check(tmp_path) == []
    first = (tmp_path / "pd_response.png").read_bytes()
    figures.write_all(tmp_path)
    assert (tmp_path / "pd_response.png").read_bytes() == first, "the same code must write the same bytes"

    shutil.copy(tmp_path / "pd_response.png", tmp_path / "old_figure.png")
    assert [p.split(" ")[0] for p in figures.check(tmp_path)] == ["figures/old_figure.png"]
    (tmp_path / "old_figure.png").unlink()

    pixels = np.asarray(Image.open(tmp_path / "pd_response.png").convert("RGB")).copy()
    pixels[:, : pixels.shape[1] // 3] = 0  # a third of the picture blacked out
    Image.fromarray(pixels).save(tmp_path / "pd_response.png")
    problems = figures.check(tmp_path)
    assert len(problems) == 1 and problems[0].startswith("figures/pd_response.png differs")


def test_difference_tolerates_a_few_moved_pixels_but_not_a_resized_figure(tmp_path):
    base = np.full((100, 200, 3), 255, dtype=np.uint8)
    moved = base.copy()
    moved[50, 20:30] = 0  # a short line of 10 pixels moved in
    Image.fromarray(base).save(tmp_path / "a.png")
    Image.fromarray(moved).save(tmp_path / "b.png")
    Image.fromarray(base[:90]).save(tmp_path / "c.png")
    assert 0 < figures.difference(tmp_path / "a.png", tmp_path / "b.png") < figures.TOLERANCE
    assert figures.TOLERANCE < figures.TRAINED_TOLERANCE
    assert figures.tolerance("bc_hits_the_wall") == figures.TRAINED_TOLERANCE
    assert figures.difference(tmp_path / "a.png", tmp_path / "c.png") == float("inf")


def _hero_and_its_boxes():
    """The committed headline figure's pixels, and its title band, legend box and stage interior (rows, columns).

    The stage sits :data:`flappy.plots.passages.STAGE_MARGINS` inches from the figure's edges, its legend right
    of it, its title above the pipes' names."""
    from flappy.plots.passages import STAGE_MARGINS

    pixels = np.asarray(Image.open(figures.FIGURES_DIR / "bc_hits_the_wall.png").convert("RGB")).copy()
    height, width, _ = pixels.shape
    left, bottom, right, top = (round(m * figures.DPI) for m in STAGE_MARGINS)
    title = (slice(0, top - 30), slice(0, width))  # above the pipes' names
    legend = (slice(top, (top + height - bottom) // 2), slice(width - right, width))
    interior = (slice(top + 3, height - bottom - 3), slice(left + 3, width - right - 3))
    for rows, cols in (title, legend):
        assert (pixels[rows, cols] < 128).any(), "nothing drawn there: the boxes no longer fit the figure"
    return pixels, title, legend, interior


@pytest.mark.parametrize("erased", ["title", "legend"])
def test_a_lost_title_or_legend_fails_even_a_trained_figure(tmp_path, erased):
    """Paint the headline figure's title band or legend box white: more pixels changed than any figure may show."""
    pixels, title, legend, _ = _hero_and_its_boxes()
    lost = pixels.copy()
    lost[title if erased == "title" else legend] = 255
    Image.fromarray(lost).save(tmp_path / "lost.png")
    diff = figures.difference(figures.FIGURES_DIR / "bc_hits_the_wall.png", tmp_path / "lost.png")
    assert diff > figures.tolerance("bc_hits_the_wall") == figures.TRAINED_TOLERANCE, diff


@pytest.mark.parametrize("shift", [(0, 1), (1, 0), (1, 2)])
def test_curves_moved_by_a_pixel_or_two_pass(tmp_path, shift):
    """Another CPU's float rounding moves a trained policy's curves by a pixel or two: the stage's interior
    shifted by ``(rows, columns)`` passes even the tolerance of an untrained figure."""
    pixels, _, _, (rows, cols) = _hero_and_its_boxes()
    moved = pixels.copy()
    dy, dx = shift
    moved[rows.start + dy : rows.stop, cols.start + dx : cols.stop] = pixels[rows.start : rows.stop - dy,
                                                                             cols.start : cols.stop - dx]
    Image.fromarray(moved).save(tmp_path / "moved.png")
    # only the seams where the moved block meets the still frame may count (10 pixels at (1, 2))
    assert figures.difference(figures.FIGURES_DIR / "bc_hits_the_wall.png", tmp_path / "moved.png") <= 20
    assert figures.TOLERANCE >= 20
    assert figures.difference(figures.FIGURES_DIR / "bc_hits_the_wall.png",
                              figures.FIGURES_DIR / "bc_hits_the_wall.png") == 0


def test_the_command_line_writes_into_another_folder(tmp_path, one_figure):
    assert figures.main(["--out", str(tmp_path)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["pd_response.png"]
    assert figures.main(["--check", "--out", str(tmp_path)]) == 0


@pytest.fixture(scope="module")
def tiny_runs():
    """Every run figures.py draws, on small real data: BC and flow trained for one epoch, DAgger one round."""
    import flappy as fb
    from flappy.dagger import dagger
    from flappy.losses import mse_loss
    from flappy.recipes import Run

    def bc(difficulty: str) -> Run:
        demos = fb.collect_demos(difficulty, episodes=2, seed=0)
        policy = fb.BCPolicy()
        history = fb.train(policy, mse_loss, demos, epochs=2, progress=False)
        return Run(policy, demos, history, fb.evaluate(policy, difficulty, episodes=3, record=True))

    easy, hard = bc("easy"), bc("hard")
    expert = fb.evaluate_expert(fb.expert.Expert("hard", seed=0), episodes=3)
    flow = fb.recipes.flow_recipe("hard", demo_episodes=2, epochs=1, eval_episodes=3, record=True)
    rounds = [dagger(hard.policy, hard.demos, r, rounds=1, rollout_episodes=2, epochs=1, eval_episodes=2)
              for r in ("deterministic", "stochastic")]
    return (easy, hard, expert), (flow, *rounds)


@pytest.mark.slow  # its fixture trains the figures' policies (measured with --durations on a busy 2-core machine)
def test_every_figure_is_legible_on_a_slide(tiny_runs, monkeypatch):
    """Each figure of figures/, drawn at its size under the slide style: every text (titles, labels, tick labels,
    legends) >= 18 px as shown on a 1280x720 slide, main curves >= 2 pt."""
    import matplotlib.pyplot as plt
    from plot_checks import assert_legible

    from flappy.plots.base import SLIDE_STYLE

    monkeypatch.setattr(figures, "runs", lambda: tiny_runs[0])
    monkeypatch.setattr(figures, "escape_runs", lambda: tiny_runs[1])
    with plt.rc_context(SLIDE_STYLE):
        for name in figures.FIGURES:
            fig = figures.make_figure(name)
            try:
                assert_legible(fig, name)
            finally:
                plt.close(fig)
