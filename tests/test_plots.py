"""Plots and widgets: each runs on small real data, returns its Axes or widget, and writes nothing."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import ipywidgets as W  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from plot_checks import assert_legible, draws_on_given_axes, title_of

import flappy as fb  # noqa: E402
from flappy import physics as ph  # noqa: E402
from flappy import widget_canvas, widgets  # noqa: E402
from flappy.losses import mse_loss  # noqa: E402
from flappy.plots import base, chunking, controller, frames, losses, passages, task, trap  # noqa: E402
from flappy.train import History  # noqa: E402

pytestmark = pytest.mark.usefixtures("no_files_no_show")


@pytest.fixture(scope="module")
def hard():
    """Two hard expert episodes, a BC policy trained for two epochs, and three recorded evaluations."""
    demos = fb.collect_demos("hard", episodes=2, seed=0)
    policy = fb.BCPolicy()
    history = fb.train(policy, mse_loss, demos, epochs=2, progress=False)
    result = fb.evaluate(policy, "hard", episodes=3, record=True)
    return demos, policy, history, result


def test_scene_plots_return_their_axes(hard):
    demos, _, _, result = hard
    bc = result.episodes[0]
    draws_on_given_axes(lambda ax: task.plot_scene(bc, t=bc.length // 2, ax=ax))
    draws_on_given_axes(lambda ax: task.plot_scene(demos.episodes[0], t=300, ax=ax))
    for difficulty in fb.physics.DIFFICULTIES:
        draws_on_given_axes(lambda ax, d=difficulty: task.plot_pipes(d, seed=0, num_pipes=4, ax=ax))
    draws_on_given_axes(lambda ax: frames.plot_frame(bc, ax=ax))
    draws_on_given_axes(lambda ax: frames.plot_frame(demos.episodes[0], t=10, ax=ax))
    draws_on_given_axes(lambda ax: chunking.plot_receding_horizon(bc, ax=ax))


def test_screen_y_is_drawn_with_the_top_of_the_screen_up(hard):
    ax = task.plot_pipes("hard", num_pipes=2)
    bottom, top = ax.get_ylim()
    assert bottom == ph.SCREEN_HEIGHT and top == 0, "y grows down on the screen, so the axis is inverted"
    ax = trap.plot_bc_hits_the_wall(hard[0].episodes, hard[3].episodes)
    assert ax.get_ylim()[0] > ax.get_ylim()[1]


def test_lesson_plots_return_their_axes(hard):
    demos, policy, history, result = hard
    draws_on_given_axes(lambda ax: controller.plot_pd_response(ax=ax))
    draws_on_given_axes(lambda ax: controller.plot_pd_response(0.8, kd=0.0, reference_kd=None, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_expert_branches(demos.episodes, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_bc_hits_the_wall(demos.episodes, result.episodes, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_commit_targets(demos, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_commit_targets(demos, policy, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_chunk_vs_expert(demos, policy, index=3, ax=ax))
    draws_on_given_axes(lambda ax: losses.plot_mse_vs_l1(ax=ax))
    draws_on_given_axes(lambda ax: losses.plot_mse_vs_l1(np.array([0.2, 0.3, 0.9]) * 448, ax=ax))
    draws_on_given_axes(lambda ax: losses.plot_training_curves({"hard": history}, ax=ax))
    draws_on_given_axes(lambda ax: trap.plot_crash_causes({"BC, hard": result}, ax=ax))


def test_pd_response_with_the_default_gains_is_the_environment_physics():
    y, v = controller.pd_response(0.3, steps=50)
    yy, vv = np.array([ph.START_Y]), np.array([0.0])
    for t in range(50):
        yy, vv = ph.step_bird(yy, vv, np.array([0.3]))
        assert y[t + 1] == pytest.approx(yy[0]) and v[t + 1] == pytest.approx(vv[0])


def test_passages_align_every_double_pipe_and_know_the_experts_choice(hard):
    demos = hard[0]
    found = passages.double_gap_passages(demos.episodes)
    doubles = sum(base.is_double(gaps) and base.pipe_left(k) + base.AFTER <= e.world_x()[-1]
                  for e in demos.episodes for k, gaps in enumerate(e.gaps))
    assert len(found) == doubles > 0, "every double pipe the expert flew past"
    assert {p["choice"] for p in found} == {0, 1}
    for p in found:
        assert p["x"].min() >= base.BEFORE and p["x"].max() <= base.AFTER
        inside = p["y"][np.argmin(np.abs(p["x"] - ph.PIPE_HALF_WIDTH))]  # at the pipe's centre
        assert abs(abs(inside) - base.HALF) < ph.GAP_HALF, "the expert flies through the opening it chose"
        assert (inside < 0) == (p["choice"] == 0)


def test_bimodal_targets_put_the_mean_in_the_wall_and_the_median_in_a_mode():
    targets = losses.bimodal_targets()
    upper, lower = base.MODES
    assert upper + ph.GAP_HALF < targets.mean() < lower - ph.GAP_HALF
    assert abs(np.median(targets) - upper) < ph.GAP_HALF


def _find(box: W.Widget, kind: type, description: str | None = None) -> W.Widget:
    """The first widget of ``kind`` (and ``description``) inside ``box``."""
    stack = [box]
    while stack:
        widget = stack.pop(0)
        if isinstance(widget, kind) and (description is None or widget.description.startswith(description)):
            return widget
        stack.extend(getattr(widget, "children", ()))
    raise LookupError(f"no {kind.__name__} {description!r} in the widget")


def _changes_picture(box: W.Widget, slider: W.Widget, value) -> None:
    image = _find(box, W.Image)
    before = image.value
    slider.value = value
    assert image.value[:8] == b"\x89PNG\r\n\x1a\n"
    assert image.value != before, f"moving {slider.description} did not redraw"


def test_pd_controller_widget_opens_on_a_picture_and_redraws():
    box = widgets.pd_controller_widget()
    assert len(_find(box, W.Image).value) > 1000
    _changes_picture(box, _find(box, W.FloatSlider, "target"), 0.7)
    _changes_picture(box, _find(box, W.FloatSlider, "kd"), 0.0)
    _changes_picture(box, _find(box, W.FloatSlider, "kp"), 6.0)
    assert plt.get_fignums() == [], "widgets draw off-screen, not through pyplot"


def test_chunking_widget_reflies_when_executed_changes(hard):
    policy = hard[1]
    box = widgets.chunking_widget(policy, steps=200)
    executed = _find(box, W.IntSlider, "executed")
    assert executed.value == fb.EXECUTE_STEPS and executed.max == fb.ACTION_CHUNK
    _changes_picture(box, executed, 3)
    with pytest.raises(LookupError):
        _find(box, W.IntSlider, "predicted")  # predicting fewer is another network: a table, not a slider


def test_chunking_widget_opens_on_its_static_twins_window(hard):
    policy = hard[1]
    flight = fb.evaluate(policy, "easy", episodes=1, record=True).episodes[0]  # notebook 03's static figure
    assert np.array_equal(widgets.simulate_chunking(policy).bird_y, flight.bird_y), "the same episode"
    assert widgets.chunking_widget(policy, "easy").window == chunking.busiest_window(flight)


def test_simulate_chunking_records_every_query_of_the_whole_chunk(hard):
    episode = widgets.simulate_chunking(hard[1], "easy", execute=2, steps=40)
    assert episode.chunks.shape == (20, fb.ACTION_CHUNK)
    assert list(episode.chunk_steps[:3]) == [0, 2, 4]
    with pytest.raises(ValueError, match="execute"):
        widgets.simulate_chunking(hard[1], execute=21)


def test_bimodal_mse_widget_redraws_for_every_slider():
    box = widgets.bimodal_mse_widget()
    _changes_picture(box, _find(box, W.FloatSlider, "share"), 0.5)
    _changes_picture(box, _find(box, W.FloatSlider, "upper"), 100.0)
    _changes_picture(box, _find(box, W.FloatSlider, "lower"), 350.0)


def test_episode_player_advances_frames(hard):
    demos, _, _, result = hard
    for episode in (demos.episodes[0], result.episodes[0]):
        box = widgets.episode_player(episode)
        play, slider = _find(box, W.Play), _find(box, W.IntSlider, "step")
        assert slider.value == frames.default_step(episode) and play.max == episode.length
        first, caption = _find(box, W.Image).value, _find(box, W.HTML).value
        play.value = min(episode.length, play.value + play.step)  # what one tick of Play does
        assert slider.value == play.value
        assert _find(box, W.Image).value != first and _find(box, W.HTML).value != caption


def test_episode_frame_draws_the_plan_in_front_of_the_bird(hard):
    episode = hard[3].episodes[0]
    t = frames.default_step(episode)
    plain = fb.plots.screen.render_frame(float(episode.bird_y[t]), episode.gaps, t)
    frame = frames.episode_frame(episode, t)
    assert frame.shape == (ph.SCREEN_HEIGHT, ph.SCREEN_WIDTH, 3) and frame.dtype == np.uint8
    changed = np.flatnonzero(np.any(frame != plain, axis=2).any(axis=0))  # columns with overlays
    assert changed.max() > ph.BIRD_X + ph.BIRD_RADIUS, "the plan's dots lie ahead of the bird"


# ---------------------------------------------------------------- titles computed from the data


def _history(losses):
    return History(losses=list(losses))


PLATEAU = 0.012 * np.r_[1.0, 0.4, 0.33, 0.31, np.full(26, 0.3)]  # falls fast, then flat
STILL_FALLING = 0.012 * np.linspace(1.0, 0.3, 30)


def test_training_curves_title_follows_the_curves():
    title = lambda histories: title_of(losses.plot_training_curves(histories))  # noqa: E731
    assert title({"easy": _history(PLATEAU)}) == "The loss falls fast, then plateaus"
    assert "still falling after 30 epochs" in title({"easy": _history(STILL_FALLING)})
    assert "rises" in title({"easy": _history(PLATEAU[::-1])})
    assert "too few" in title({"easy": _history(PLATEAU[:2])})
    both = title({"easy": _history(PLATEAU), "hard": _history(0.9 * PLATEAU)})
    assert both == "Both modes train smoothly: the loss does not warn that hard mode will crash"
    assert "ends higher" in title({"easy": _history(PLATEAU), "hard": _history(1.5 * PLATEAU)})
    assert "hard: the loss is still falling" in title({"easy": _history(PLATEAU), "hard": _history(STILL_FALLING)})
    assert losses.loss_shape(PLATEAU) == "plateaus" and losses.loss_shape(STILL_FALLING) == "still falling"


@pytest.mark.parametrize("weight, title", [
    (0.6, "MSE's best guess lands in the wall; L1's picks the upper gap"),
    (0.4, "MSE's best guess lands in the wall; L1's picks the lower gap"),
    (0.5, "At a 50/50 split MSE lands in the wall; for L1 every height between the clusters ties"),
    (1.0, "Both MSE's and L1's best guesses land in the upper gap"),
])
def test_mse_vs_l1_title_tests_where_the_mean_and_the_median_land(weight, title):
    targets = losses.bimodal_targets(weight=weight)
    assert title_of(losses.plot_mse_vs_l1(targets, modes=base.MODES)) == title
    median = np.median(targets)
    in_wall = min(base.MODES) + ph.GAP_HALF < median < max(base.MODES) - ph.GAP_HALF
    assert in_wall == (weight == 0.5), "the title's claim about the median is the data's"


def test_mse_vs_l1_default_is_the_widgets_opening_picture():
    assert title_of(losses.plot_mse_vs_l1()) == "MSE's best guess lands in the wall; L1's picks the upper gap"


def test_commit_targets_axes_and_title_come_from_the_chunk_ends(hard):
    demos, policy = hard[0], hard[1]
    ax = trap.plot_commit_targets(demos)
    assert ax.get_xlabel() == "commit states per 10 px"
    assert ax.get_ylabel() == "where the chunk ends (px)"
    mask = fb.expert.commit_mask(demos.states)
    ends = trap._from_wall(demos.states[mask], demos.actions[mask, -1])
    upper, lower = np.mean(np.abs(ends + base.HALF) <= ph.GAP_HALF), np.mean(np.abs(ends - base.HALF) <= ph.GAP_HALF)
    assert upper + lower == pytest.approx(1.0), "the expert always ends a committed chunk in an opening"
    flips = trap.coin_flips(demos)
    window = round(0.03 * ph.SCREEN_WIDTH / ph.PIPE_SPEED)  # commit_mask's 0.03 of dist_to_pipe: 8 steps
    assert sum(flips) * window == mask.sum() and min(flips) > 0, "one coin flip per double pipe"
    assert title_of(ax) == (f"The expert's chunks end at the gaps: {upper:.0%} upper, {lower:.0%} lower "
                            f"(a fair coin, flipped once at each of {sum(flips)} pipes: "
                            f"{flips[0]} up, {flips[1]} down)")
    with_bc = title_of(trap.plot_commit_targets(demos, policy))
    assert with_bc.startswith(title_of(ax) + " BC's")
    assert base.shares(base.gap_place(np.array([-75.0, 75.0, 0.0, 140.0]), -base.HALF, base.HALF)) == {
        "upper": 0.25, "lower": 0.25, "between": 0.25, "outside": 0.25}


def test_pd_response_stops_where_the_bird_touches_the_ceiling():
    y, _ = controller.pd_response(0.1, kd=0.0, steps=80)
    step, where = controller.edge_crash(y)
    assert where == "ceiling" and y[step] - ph.BIRD_RADIUS <= 0 < y[step - 1] - ph.BIRD_RADIUS
    ax = controller.plot_pd_response(0.1, kd=0.0)
    assert title_of(ax) == f"Without the brake (kd = 0) the bird overshoots into the ceiling at step {step}"
    bird = next(line for line in ax.get_lines() if line.get_label().startswith("bird"))
    assert bird.get_xdata()[-1] == step, "the curve ends at the crash"
    assert any(line.get_marker() == "x" for line in ax.get_lines())
    floor = title_of(controller.plot_pd_response(0.95, kp=8.0, kd=0.3))
    assert floor.startswith("With kp 8 and kd 0.3 the bird") and "into the floor at step" in floor
    assert controller.edge_crash(controller.pd_response(0.25)[0]) is None


def test_pd_response_names_its_settling_line_and_the_distance_in_pipe_scroll():
    ax = controller.plot_pd_response()
    off = np.flatnonzero(np.abs(controller.pd_response(0.25, steps=80)[0] - 0.25 * ph.SCREEN_HEIGHT) > 5)
    settle = int(off[-1]) + 1
    assert f"in {settle} steps ({3 * settle} px of pipe scroll at 3 px/step)" in title_of(ax)
    assert f"settled: within 5 px\nfrom step {settle}" in [t.get_text() for t in ax.get_legend().get_texts()]
    reference = controller.plot_pd_response(0.1)  # damped: fine; the kd = 0 comparison crashes
    labels = [t.get_text() for t in reference.get_legend().get_texts()]
    assert any(" ".join(label.split()).startswith("same jump with kd = 0: crashes into the ceiling at step")
               for label in labels)


def test_receding_horizon_legend_explains_colours_and_thins_dense_plans(hard):
    dense = widgets.simulate_chunking(hard[1], "easy", execute=1, steps=120)
    ax = chunking.plot_receding_horizon(dense, 0, 100)
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    heading = " ".join(legend.get_title().get_text().split())
    assert "target heights" in heading and "successive plans take turns in two colours" in heading
    texts = [" ".join(t.split()) for t in texts]
    assert any("lags behind the targets" in t for t in texts)
    assert f"re-plan every step (every {_ordinal(chunking.plan_stride(20, 1))} plan shown)" in texts
    replans = next(line for line in ax.get_lines() if line.get_marker() == "v")
    assert len(replans.get_xdata()) == len(range(0, 101, chunking.plan_stride(20, 1)))
    assert chunking.plan_stride(20, 10) == 1 and chunking.plan_stride(20, 3) == 4 and chunking.plan_stride(5, 1) == 3
    sparse = chunking.plot_receding_horizon(widgets.simulate_chunking(hard[1], "easy", steps=120), 0, 100)
    assert any("(every plan shown)" in t.get_text() for t in sparse.get_legend().get_texts())


def _ordinal(n: int) -> str:
    return {2: "2nd", 3: "3rd"}.get(n, f"{n}th")


# ---------------------------------------------------------------- widgets: sharp pictures, wide sliders


def _png_width(data: bytes) -> int:
    return int.from_bytes(data[16:20], "big")  # the IHDR chunk


def _assert_native(image: W.Image) -> None:
    assert image.layout.width == f"{_png_width(image.value)}px", "shown one to one, not stretched"
    assert image.layout.max_width == "100%"


def test_widget_pictures_are_shown_at_their_own_width_and_sliders_are_wide(hard):
    for box in (widgets.pd_controller_widget(), widgets.bimodal_mse_widget(),
                widgets.chunking_widget(hard[1], steps=150)):
        _assert_native(_find(box, W.Image))
        assert _png_width(_find(box, W.Image).value) >= 800, "rendered at a higher dpi"
        sliders = [w for w in _find(box, W.HBox).children if isinstance(w, (W.IntSlider, W.FloatSlider))]
        assert sliders and all(int(s.layout.width.removesuffix("px")) >= 350 for s in sliders)
    player = widgets.episode_player(hard[3].episodes[0])
    _assert_native(_find(player, W.Image))
    assert int(_find(player, W.IntSlider, "step").layout.width.removesuffix("px")) >= 500


@pytest.mark.slow  # 3 s: eight redraws of the widget (measured with --durations on a busy 2-core machine)
def test_bimodal_widget_sliders_never_move_each_other():
    box = widgets.bimodal_mse_widget()
    upper, lower = _find(box, W.FloatSlider, "upper"), _find(box, W.FloatSlider, "lower")
    for u, lo in ((290.0, 149.0), (150.0, 150.0), (129.0, 170.0), (100.0, 300.0)):
        upper.value, lower.value = u, lo
        assert (upper.value, lower.value) == (u, lo), "a slider moved the other one"


CLAIMS = {"MSE's": "mean", "L1's": "median", "Both": "both"}


def _mse_vs_l1_title(targets: np.ndarray, modes: tuple[float, float]) -> str:
    """The title ``plot_mse_vs_l1`` sets, without drawing the figure (a test below holds the two equal)."""
    return losses._minimisers_title(targets, float(targets.mean()), float(np.median(targets)), modes)


@pytest.mark.parametrize("upper, lower, weight", [(40.0, 362.0, 0.6), (362.0, 40.0, 0.3), (224.0, 224.0, 0.5),
                                                  (178.0, 224.0, 1.0), (86.0, 270.0, 0.5)])
def test_the_mse_vs_l1_title_is_the_one_drawn(upper, lower, weight):
    targets = losses.bimodal_targets(upper, lower, weight)
    assert losses.plot_mse_vs_l1(targets, modes=(upper, lower)).get_title() == _mse_vs_l1_title(targets, (upper, lower))


@pytest.mark.parametrize("weight", [0.0, 0.3, 0.5, 0.6, 1.0])
def test_mse_vs_l1_title_is_true_at_every_slider_state(weight):
    """Over a grid of the widget's slider states, the title names where the mean and the median land."""
    for upper in np.arange(40.0, 409.0, 46.0):
        for lower in np.arange(40.0, 409.0, 46.0):
            targets = losses.bimodal_targets(upper, lower, weight)
            lo, hi = sorted((upper, lower))
            mean, median = (base.PLACE_WORDS[str(base.gap_place(v, lo, hi))]
                            for v in (targets.mean(), np.median(targets)))
            title = _mse_vs_l1_title(targets, (upper, lower))
            first = title.split("\n")[0]
            if mean == median == "the wall" and "split" in first:
                assert first.endswith("for L1 every height between the clusters ties"), title  # L1 has no one minimum
            elif mean == median:
                assert first.endswith(f"both land in {mean}") or first.endswith(f"guesses land in {mean}"), title
            else:
                mse, l1 = first.split(";") if ";" in first else first.split(",")
                assert mse.endswith(mean) and l1.endswith(median), (upper, lower, weight, title)
            assert ("overlap" in title or "one opening" in title) == (hi - lo < ph.GAP_HEIGHT), title
            assert ("now below" in title) == (upper > lower), title


# ---------------------------------------------------------------- legible from the back row


def test_every_plot_function_is_legible_at_its_own_size_on_a_slide(hard):
    """Under the slide style, each plot function's own figure: no text under 18 px as shown on a 1280x720 slide
    (:func:`flappy.plots.base.shown_px`; legends and tick labels included), no main curve under 2 pt."""
    demos, policy, history, result = hard
    bc, expert = result.episodes[0], demos.episodes[0]
    draws = {
        "plot_scene": lambda: task.plot_scene(bc, t=bc.length // 2),
        "plot_pipes": lambda: task.plot_pipes("hard", num_pipes=4),
        "plot_pd_response": lambda: controller.plot_pd_response(0.1, kd=0.0),
        "plot_receding_horizon": lambda: chunking.plot_receding_horizon(bc),
        "plot_mse_vs_l1": lambda: losses.plot_mse_vs_l1(),
        "plot_training_curves": lambda: losses.plot_training_curves({"easy": history, "hard": history}),
        "plot_expert_branches": lambda: trap.plot_expert_branches(demos.episodes),
        "plot_bc_hits_the_wall": lambda: trap.plot_bc_hits_the_wall(demos.episodes, result.episodes),
        "plot_commit_targets": lambda: trap.plot_commit_targets(demos, policy),
        "plot_chunk_vs_expert": lambda: trap.plot_chunk_vs_expert(demos, policy),
        "plot_crash_causes": lambda: trap.plot_crash_causes({"BC, hard": result, "expert": result}),
        "plot_frame": lambda: frames.plot_frame(bc),
        "plot_frame (expert)": lambda: frames.plot_frame(expert, t=10),
    }
    with plt.rc_context(base.SLIDE_STYLE):
        for name, draw in draws.items():
            assert_legible(draw().figure, name)
            plt.close("all")


def test_the_legibility_check_fails_small_text_a_shrunk_figure_and_code_names():
    """The check is real: text under 18 px as shown on the slide fails it, in a legend too, and so does 14 pt
    text in a figure so wide that the slide shrinks it; so do a code name and a lower-case title."""
    from plot_checks import code_names, lower_case_captions, small_texts, smallest_text_px

    with plt.rc_context(base.SLIDE_STYLE):
        fig, ax = plt.subplots(figsize=(10.0, 4.4))
        ax.plot([0, 1], [0, 1], label="a curve")
        ax.set_title("Fine")
        assert small_texts(fig) == [] and smallest_text_px(fig) == pytest.approx(14 * 100 / 72)
        ax.legend(fontsize=12)  # 16.7 px
        assert [t.split(" at ")[0] for t in small_texts(fig)] == ["'a curve'"]
        ax.set_title("in the between_gaps")
        assert code_names(fig) == ["in the between_gaps"] and lower_case_captions(fig) == ["in the between_gaps"]
        plt.close(fig)
        wide, _ = plt.subplots(figsize=(14.0, 4.4))  # 1400 px, shown 1200 px wide: 14 pt is 16.7 px there
        wide.axes[0].set_title("Wide")
        assert base.shown_px(14, wide) == pytest.approx(14 * 100 / 72 * 1200 / 1400)
        assert small_texts(wide) and all(" at 14 pt" in t for t in small_texts(wide))  # the tick labels
        plt.close(wide)


def test_the_widgets_are_drawn_in_the_slide_style_at_a_slide_size(hard):
    for box in (widgets.pd_controller_widget(), widgets.bimodal_mse_widget(),
                widgets.chunking_widget(hard[1], steps=150)):
        image = _find(box, W.Image)
        width, height = _png_width(image.value), int.from_bytes(image.value[20:24], "big")
        assert width <= round(100 * base.SLIDE_FIGSIZE[0]) and height <= round(100 * base.SLIDE_FIGSIZE[1])
    canvas = widget_canvas.Canvas((10.0, 4.4), (0.1, 0.1, 0.9, 0.9))
    canvas.draw(lambda ax: controller.plot_pd_response(ax=ax))
    assert_legible(canvas.figure, "a widget's picture")


def test_no_widget_picture_cuts_off_its_axis_labels(hard):
    """Every text of a widget's picture (the x label's descenders included) lies inside the picture."""
    for box in (widgets.pd_controller_widget(), widgets.bimodal_mse_widget(),
                widgets.chunking_widget(hard[1], steps=150)):
        canvas = box.canvas
        renderer = canvas.figure.canvas.get_renderer()
        (ax,) = canvas.figure.axes
        for text in (ax.xaxis.label, ax.yaxis.label, ax.title):
            box_ = text.get_window_extent(renderer)
            assert box_.x0 >= 0 and box_.y0 >= 0, (text.get_text(), box_)
            assert box_.x1 <= canvas.figure.bbox.width and box_.y1 <= canvas.figure.bbox.height, (text.get_text(), box_)


def test_a_drag_in_a_kernel_draws_only_the_latest_value():
    """In a kernel the canvas draws in a thread: values set while it draws are dropped but the last one."""
    box = widgets.pd_controller_widget()
    box.canvas.background = True
    target = _find(box, W.FloatSlider, "target")
    drawn = []
    render = box.canvas._render
    box.canvas._render = lambda plot, *stale: drawn.append(1) or render(plot, *stale)
    for value in np.linspace(0.3, 0.6, 15).round(2):
        target.value = float(value)
    assert box.canvas.wait(10.0)
    assert len(drawn) <= 3, f"{len(drawn)} pictures drawn for one drag of 15 values"
    final = bytes(_find(box, W.Image).value)
    assert box.canvas._latest[0] == 0.6 and final == box.canvas._pictures[box.canvas._latest], "the last value's"
    target.value = 0.25  # the opening value: its picture is kept, shown without a draw
    assert box.canvas.wait(1.0) and bytes(_find(box, W.Image).value) != final and len(drawn) <= 3
