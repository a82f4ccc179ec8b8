"""The lesson of the series, end to end: BC reaches the cap on easy and flies into the wall on hard."""

import numpy as np
import pytest

import flappy as fb


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_easy_mostly_reaches_the_cap_and_hard_flies_into_the_wall(seed):
    # On the course's task the recipe gives easy 887-934 over seeds 0-4 (its crashes: big jumps between
    # consecutive gaps that a stale 10-step chunk starts too late), hard 373-496 with 93-100% in the wall.
    easy = fb.recipes.bc_recipe("easy", seed=seed)
    assert easy.result.mean >= 850 and easy.result.crash_causes["between_gaps"] == 0, easy.result
    hard = fb.recipes.bc_recipe("hard", seed=seed)
    assert hard.result.mean <= 500, hard.result
    assert hard.result.crash_causes["between_gaps"] >= 0.6 * hard.result.crashes, hard.result


def test_the_same_seed_gives_the_same_lengths_run_after_run():
    runs = []
    for _ in range(2):
        policy = fb.BCPolicy()
        fb.train(policy, fb.mse_loss, fb.collect_demos("hard", episodes=10, seed=0), seed=0, progress=False)
        runs.append(fb.evaluate(policy, "hard", episodes=50, seed=1000).lengths)
    np.testing.assert_array_equal(*runs)
