"""Notebook 07's figures: each runs on small real data, returns its Axes, writes nothing; the shares add up."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from plot_checks import draws_on_given_axes, title_of

import flappy as fb  # noqa: E402
from flappy import physics as ph  # noqa: E402
from flappy.dagger import dagger  # noqa: E402
from flappy.evaluate import EvalResult  # noqa: E402
from flappy.losses import mse_loss  # noqa: E402
from flappy.plots import escape  # noqa: E402
from flappy.plots import flow as flow_plots  # noqa: E402


class Bimodal:
    """A fake sampling policy: of every 10 chunks, 6 end at the upper gap, 3 at the lower one, 1 in the wall."""

    def reseed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, states: np.ndarray) -> np.ndarray:
        k = np.arange(len(states)) % 10
        wall = (states[:, 1] + states[:, 2]) / 2
        ends = np.where(k < 6, states[:, 1], np.where(k < 9, states[:, 2], wall))  # (B,)
        ends = self.rng.permutation(ends) + self.rng.normal(0.0, 4.0 / ph.SCREEN_HEIGHT, len(ends))
        ramp = np.linspace(0.0, 1.0, fb.ACTION_CHUNK)
        return (states[:, 3:4] * (1 - ramp) + ends[:, None] * ramp).astype(np.float32)  # (B, 20)


pytestmark = pytest.mark.usefixtures("no_files_no_show")


def into_the_wall(states: np.ndarray) -> np.ndarray:
    """A fake BC policy: every chunk ends at the wall's centre, like the mean of two gaps."""
    return np.repeat(((states[:, 1] + states[:, 2]) / 2)[:, None], fb.ACTION_CHUNK, axis=1).astype(np.float32)


@pytest.fixture(scope="module")
def hard():
    """Two hard expert episodes, a flow and a BC policy trained for one epoch each, and a 1-round DAgger."""
    demos = fb.collect_demos("hard", episodes=2, seed=0)
    flow = fb.recipes.flow_recipe("hard", demo_episodes=2, epochs=1, eval_episodes=3, record=True)
    bc = fb.BCPolicy()
    fb.train(bc, mse_loss, demos, epochs=1, progress=False)
    rounds = dagger(bc, demos, rounds=1, rollout_episodes=2, epochs=1, eval_episodes=2)
    return demos, flow, bc, rounds


def test_commit_state_is_in_front_of_a_double_pipe_just_inside_the_commit_distance(hard):
    state = flow_plots.commit_state(hard[0], index=2)
    assert state.shape == (4,) and state.dtype == np.float32
    assert fb.expert.COMMIT_DISTANCE - 0.03 <= state[0] < fb.expert.COMMIT_DISTANCE
    assert (state[2] - state[1]) * ph.SCREEN_HEIGHT == pytest.approx(ph.DOUBLE_GAP_SEPARATION, abs=1)
    with pytest.raises(ValueError, match="hard-mode"):
        flow_plots.commit_state(fb.collect_demos("easy", episodes=1, seed=0))
    with pytest.raises(ValueError, match="index"):
        flow_plots.commit_state(hard[0], index=10_000)


def test_sample_shares_of_a_bimodal_policy(hard):
    state = flow_plots.commit_state(hard[0])
    assert flow_plots.sample_shares(Bimodal(), state) == {"upper": 0.6, "lower": 0.3, "between": 0.1, "outside": 0.0}
    assert flow_plots.sample_shares(into_the_wall, state, num_samples=7) == {
        "upper": 0.0, "lower": 0.0, "between": 1.0, "outside": 0.0}
    same = flow_plots.sample_chunks(Bimodal(), state, seed=3), flow_plots.sample_chunks(Bimodal(), state, seed=3)
    assert np.array_equal(*same), "the same seed must give the same samples"
    with pytest.raises(ValueError, match="double-gap"):
        flow_plots.sample_shares(Bimodal(), np.array([0.17, 0.5, 0.5, 0.5], dtype=np.float32))


def test_a_target_within_gap_half_of_a_centre_is_near_that_gap():
    state = np.array([0.17, 150 / 448, 300 / 448, 0.5], dtype=np.float32)
    last = np.array([150 - 37, 150 + 37, 225, 300 + 37, 300 - 37, 150 - 40, 300 + 40]) / ph.SCREEN_HEIGHT
    chunks = np.repeat(last[:, None], fb.ACTION_CHUNK, axis=1)
    ends = flow_plots.chunk_ends(state, chunks)
    assert list(ends) == ["upper", "upper", "between", "lower", "lower", "outside", "outside"]


def test_flow_samples_return_their_axes_and_title_the_takeaway(hard):
    demos, flow, bc, _ = hard
    state = flow_plots.commit_state(demos)
    draws_on_given_axes(lambda ax: flow_plots.plot_flow_samples(flow.policy, state, demos, bc, num_samples=20, ax=ax))
    ax = flow_plots.plot_flow_samples(Bimodal(), state, demos, into_the_wall)
    assert title_of(ax) == "Flow samples commit to one gap or the other; BC predicts the wall"
    assert ax.get_ylim()[0] > ax.get_ylim()[1], "screen y is drawn with the top of the screen up"
    assert title_of(flow_plots.plot_flow_samples(into_the_wall, state)) == "100% of the flow samples miss both gaps"


def test_policy_branches_colour_each_passage_by_the_gap_it_went_through(hard):
    demos, flow, _, _ = hard
    draws_on_given_axes(lambda ax: escape.plot_policy_branches(flow.result.episodes, ax=ax))
    passages = fb.plots.passages.double_gap_passages(demos.episodes)
    assert [escape.passage_outcome(p) for p in passages] == [("upper", "lower")[p["choice"]] for p in passages]
    ax = escape.plot_policy_branches(demos.episodes)
    assert title_of(ax) == "Every passage commits to one gap, and both gaps are used"
    assert sum(int(t.get_text().rsplit("(", 1)[1][:-1]) for t in ax.get_legend().get_texts()) == len(passages)
    assert title_of(escape.plot_policy_branches(demos.episodes, title="mine")) == "mine"


def test_dagger_rounds_draw_the_mean_over_seeds_with_its_spread_and_name_who_escaped(hard):
    draws_on_given_axes(lambda ax: escape.plot_dagger_rounds({"tiny": [hard[3].means]}, ax=ax))
    escapes, trapped = [[400, 800, 1000], [420, 900, 990]], [[400, 450, 340], [420, 250, 252]]
    ax = escape.plot_dagger_rounds({"deterministic relabeller": escapes, "stochastic relabeller": trapped})
    assert title_of(ax) == "DAgger escapes the trap only with the deterministic relabeller, on all 2 seeds"
    (curve,) = [line for line in ax.get_lines() if line.get_label().startswith("deterministic")]
    np.testing.assert_allclose(curve.get_ydata(), [410, 850, 995])  # the mean over seeds of each round
    band = ax.collections[0].get_paths()[0].vertices  # its spread: the population std over seeds, within the cap
    assert {400.0, 800.0, 900.0, 1000.0} <= set(np.round(band[:, 1], 6)) and band[:, 1].max() == 1000
    assert any("ddof=0" in t.get_text() for t in ax.get_legend().get_texts())
    one_seed_short = [[400, 800, 1000], [420, 430, 440]]  # the mean escapes, one seed does not
    runs = {"deterministic relabeller": one_seed_short, "stochastic relabeller": trapped}
    assert title_of(escape.plot_dagger_rounds(runs)) == "DAgger escapes the trap only with the deterministic relabeller"
    assert title_of(escape.plot_dagger_rounds({"s": trapped})) == "No DAgger run escapes the trap"
    with pytest.raises(ValueError, match="empty"):
        escape.plot_dagger_rounds({})
    with pytest.raises(ValueError, match="seeds, rounds"):
        escape.plot_dagger_rounds({"one seed's rounds, flat": [400, 800, 1000]})


def test_the_experiment_figure_draws_every_seed_and_titles_the_takeaway():
    results = {v: [EvalResult("hard", m, 10.0, np.full(50, m), 0.0, {"between_gaps": 1}) for m in ms]
               for v, ms in {5: [300, 500, 400], 10: [420, 440, 430]}.items()}
    run = fb.experiment.Experiment("episodes", (5, 10), "hard", (0, 1, 2), results)
    ax = draws_on_given_axes(lambda ax: escape.plot_experiment(run, ax=ax))
    assert title_of(ax) == run.takeaway() == "No number of demo episodes tried gets BC past the trap"
    seeds = [line for line in ax.get_lines() if line.get_marker() == "o"]  # one per seed, a point per value
    assert sorted(y for line in seeds for y in line.get_ydata()) == sorted([300, 500, 400, 420, 440, 430])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["5", "10"]
    assert any("ddof=0" in t.get_text() and "seeds 0-2" in t.get_text() for t in ax.get_legend().get_texts())


def test_results_table_lines_up_every_method_and_difficulty(hard):
    flow, rounds = hard[1], hard[3]
    table = escape.results_table({"flow matching": {"hard": flow.result}, "DAgger": {"hard": rounds.result}})
    lines = table.splitlines()
    assert len(lines) == 4 and len({len(line) for line in lines}) == 1
    assert lines[2].startswith("flow matching") and f"{flow.result.mean:.0f} ± {flow.result.std:.0f}" in lines[2]
    assert lines[3].endswith(f"{rounds.result.crash_causes['between_gaps']} of 2")


def test_notebook_07s_figures_are_legible_on_a_slide_and_its_branches_share_the_headlines_stage(hard):
    """Each at its own size under the slide style: text >= 18 px as shown, no code name; the policy's and the
    expert's branches put the stage in the headline figure's box, at its limits."""
    import matplotlib.pyplot as plt
    from plot_checks import assert_legible

    from flappy.plots import trap
    from flappy.plots.base import SLIDE_STYLE

    demos, flow, bc, _ = hard
    rounds = {"deterministic relabeller": [[300.0, 900.0], [320.0, 1000.0]]}
    with plt.rc_context(SLIDE_STYLE):
        branches = escape.plot_policy_branches(flow.result.episodes)
        assert_legible(branches.figure, "plot_policy_branches")
        assert_legible(escape.plot_dagger_rounds(rounds).figure, "plot_dagger_rounds")
        assert_legible(flow_plots.plot_flow_samples(flow.policy, flow_plots.commit_state(demos), demos, bc).figure,
                       "plot_flow_samples")
        hero = trap.plot_bc_hits_the_wall(demos.episodes, flow.result.episodes)
        expert = trap.plot_expert_branches(demos.episodes)
        for ax in (branches, expert):
            assert tuple(ax.figure.get_size_inches()) == tuple(hero.figure.get_size_inches())
            assert ax.get_position().bounds == pytest.approx(hero.get_position().bounds)
            assert ax.get_xlim() == hero.get_xlim() and ax.get_ylim() == hero.get_ylim()
        plt.close("all")
