"""The environment's contract: spec, registration, physics, determinism, bad input."""

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import flappy as fb
from flappy import physics as ph
from flappy.data import run_expert
from flappy.env import OBS_NAMES
from flappy.plots import screen

DIFFICULTIES = ["easy", "hard"]


def run_single(difficulty, seed, actions):
    """Step one FlappyBirdEnv with a fixed action sequence; record everything."""
    env = fb.FlappyBirdEnv(difficulty)
    obs, info = env.reset(seed=seed)
    records = [(obs, 0.0, False, False, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        records.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return records


def docstring_table(doc):
    rows = re.findall(r"^\s*\|\s*(\d+)\s*\|\s*(\w+)\s*\|\s*(-?[\d.]+)\s*\|\s*(-?[\d.]+)\s*\|", doc, re.M)
    return [(int(i), name, float(lo), float(hi)) for i, name, lo, hi in rows]


def test_docstring_observation_table_matches_the_space():
    env = fb.FlappyBirdEnv()
    rows = docstring_table(fb.FlappyBirdEnv.__doc__)
    assert [r[0] for r in rows] == list(range(env.observation_space.shape[0]))
    assert tuple(r[1] for r in rows) == OBS_NAMES
    np.testing.assert_array_equal(np.float32([r[2] for r in rows]), env.observation_space.low)
    np.testing.assert_array_equal(np.float32([r[3] for r in rows]), env.observation_space.high)
    assert fb.FlappyBirdVectorEnv(2).single_observation_space == env.observation_space
    for section in ["Description", "Action Space", "Observation Space", "Rewards", "Starting State",
                    "Episode End", "Arguments", "Version History"]:
        assert f"## {section}" in fb.FlappyBirdEnv.__doc__


@pytest.mark.parametrize("difficulty", DIFFICULTIES)
def test_check_env_passes_with_warnings_as_errors(difficulty):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(fb.ENV_ID, difficulty=difficulty).unwrapped)
        check_env(gym.make(fb.ENV_ID, difficulty=difficulty, render_mode="rgb_array").unwrapped)


@pytest.mark.parametrize("difficulty", DIFFICULTIES)
def test_registered_id_makes_the_env_and_the_native_vector_env(difficulty):
    env = gym.make(fb.ENV_ID, difficulty=difficulty)
    assert isinstance(env.unwrapped, fb.FlappyBirdEnv)
    assert env.spec.max_episode_steps == 1000
    venv = gym.make_vec(fb.ENV_ID, num_envs=50, difficulty=difficulty)
    assert isinstance(venv, fb.FlappyBirdVectorEnv)
    assert venv.num_envs == 50 and venv.max_episode_steps == 1000
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (50, 4) and obs.dtype == np.float32


@pytest.mark.parametrize("difficulty", DIFFICULTIES)
def test_whole_episodes_stay_in_the_observation_space(difficulty):
    rng = np.random.default_rng(0)
    env = fb.FlappyBirdEnv(difficulty)
    for seed in range(5):
        expert = fb.Expert(difficulty, seed=seed)
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            assert env.observation_space.contains(obs), obs
            action = expert.act(obs) if seed < 3 else rng.uniform()
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        assert env.observation_space.contains(obs), obs


@pytest.mark.slow  # 7 s: whole episodes, one env at a time (measured with --durations on a busy 2-core machine)
def test_vector_env_equals_single_envs_seeded_seed_plus_i_over_whole_episodes():
    n, seed = 6, 40
    rng = np.random.default_rng(3)
    for difficulty in DIFFICULTIES:
        # wobbly open-loop targets crash at different times; replayed expert runs reach the cap
        actions = np.clip(0.5 + 0.25 * np.sin(np.arange(1000)[:, None] / 9 + rng.uniform(0, 6, n)), 0, 1)
        actions[:, 0] = 0.0  # flies into the ceiling
        for i in (1, 2):
            expert_run = run_expert(fb.Expert(difficulty, seed=i), 1, seed=seed + i)[0]
            actions[:, i] = expert_run.actions
        venv = fb.FlappyBirdVectorEnv(n, difficulty)
        vobs, vinfo = venv.reset(seed=seed)
        singles = [run_single(difficulty, seed + i, actions[:, i]) for i in range(n)]
        finished = np.zeros(n, dtype=bool)
        vrew = vterm = vtrunc = None
        for t in range(len(actions) + 1):
            for i in np.flatnonzero(~finished):
                obs, reward, terminated, truncated, info = singles[i][t]
                np.testing.assert_array_equal(vobs[i], obs)
                assert vinfo["velocity"][i] == info["velocity"]
                assert vinfo["pipe_x"][i] == info["pipe_x"]
                if t > 0:
                    assert (vrew[i], vterm[i], vtrunc[i]) == (reward, terminated, truncated)
                    assert vinfo["crash_cause"][i] == info.get("crash_cause", "")
                finished[i] = t == len(singles[i]) - 1
            if finished.all():
                break
            vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions[t])
        assert finished.all()
        lengths = [len(s) - 1 for s in singles]
        assert min(lengths) < 1000 and max(lengths) == 1000, lengths


def test_vector_env_autoresets_on_the_next_step():
    venv = fb.FlappyBirdVectorEnv(2, "easy")
    venv.reset(seed=0)
    targets = np.array([0.0, 0.5])
    for _ in range(200):
        obs, reward, terminated, truncated, info = venv.step(targets)
        if terminated[0]:
            break
    assert terminated[0] and info["crash_cause"][0] == "ceiling" and info["_crash_cause"][0]
    obs, reward, terminated, truncated, info = venv.step(targets)
    assert reward[0] == 0.0 and not terminated[0]
    assert obs[0, 3] == pytest.approx(ph.START_Y / ph.SCREEN_HEIGHT)
    assert obs[0, 0] == pytest.approx(1.0)  # the first pipe of a new episode


def test_episode_is_truncated_at_1000_steps_and_that_counts_as_success():
    env, expert = fb.FlappyBirdEnv("easy"), fb.Expert("easy", seed=0)
    obs, _ = env.reset(seed=0)
    rewards = []
    for t in range(1, 1001):
        obs, reward, terminated, truncated, info = env.step(expert.act(obs))
        rewards.append(reward)
        assert not terminated
        assert truncated == (t == 1000)
    assert "crash_cause" not in info
    assert sum(rewards) == info["pipes_passed"] == 11 and set(rewards) == {0.0, 1.0}
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0.5)


def test_the_reward_is_one_on_the_step_a_pipe_is_passed_and_minus_one_on_a_crash():
    records = run_single("hard", 0, np.full(1000, 0.5))  # passes pipe 1 (single, centred), crashes at pipe 2
    rewards = np.array([r[1] for r in records[1:]])
    passed = np.array([r[4]["pipes_passed"] for r in records])
    np.testing.assert_array_equal(rewards[:-1], np.diff(passed)[:-1])
    assert rewards[-1] == -1.0 and records[-1][2]
    first = int(np.flatnonzero(rewards == 1.0)[0]) + 1  # the step that passed pipe 0
    assert ph.pipe_x(0, first) + ph.PIPE_HALF_WIDTH < ph.BIRD_X <= ph.pipe_x(0, first - 1) + ph.PIPE_HALF_WIDTH


def test_a_crash_on_the_last_allowed_step_is_both_terminated_and_truncated_as_in_the_course():
    crash_step = len(run_single("easy", 0, np.zeros(300))) - 1
    env = fb.FlappyBirdEnv("easy", max_episode_steps=crash_step)
    env.reset(seed=0)
    for _ in range(crash_step):
        _, reward, terminated, truncated, info = env.step(0.0)
    assert terminated and truncated and reward == -1.0 and info["crash_cause"] == "ceiling"


@pytest.mark.parametrize(
    "target, cause", [(0.0, "ceiling"), (1.0, "floor")]
)
def test_flying_into_the_edges_names_the_cause(target, cause):
    records = run_single("easy", 0, np.full(300, target))
    obs, reward, terminated, truncated, info = records[-1]
    assert terminated and reward == -1.0 and info["crash_cause"] == cause


def test_between_gaps_and_pipe_crashes_are_told_apart():
    gaps = np.array([[[100.0, 250.0]]])  # one double-gap pipe: openings at 100 and 250 px
    at_pipe = np.array([(ph.FIRST_PIPE_X - ph.BIRD_X) // ph.PIPE_SPEED + 1])
    cases = {175.0: "between_gaps", 100.0: "", 250.0: "", 137.5: "", 137.6: "between_gaps", 320.0: "pipe",
             40.0: "pipe"}
    for y, cause in cases.items():
        assert ph.crash_cause(np.array([y]), gaps, at_pipe)[0] == cause, y


def test_a_pipe_can_be_hit_while_the_birds_body_overlaps_it_a_90_px_zone_of_30_steps():
    gaps = np.array([[[100.0, 250.0]]])
    t = np.arange(300)  # pipe 0 only: pipe 1 reaches the bird later
    hit = ph.crash_cause(np.full(300, 175.0), np.broadcast_to(gaps, (300, 1, 2)), t) == "between_gaps"
    centres = ph.pipe_x(0, t[hit])
    assert hit.sum() == 30 and np.all(np.diff(t[hit]) == 1)
    assert centres.max() < ph.BIRD_X + ph.BIRD_RADIUS + ph.PIPE_HALF_WIDTH <= centres.max() + ph.PIPE_SPEED
    assert centres.min() > ph.BIRD_X - ph.BIRD_RADIUS - ph.PIPE_HALF_WIDTH >= centres.min() - ph.PIPE_SPEED


def test_the_ceiling_and_floor_are_touched_only_past_the_edge():
    gaps, t = np.array([[[224.0, 224.0]]] * 4), np.zeros(4, dtype=np.int64)
    y = np.array([15.0, 14.9, 433.0, 433.1])
    assert ph.crash_cause(y, gaps, t).tolist() == ["", "ceiling", "", "floor"]


def test_dist_to_pipe_dips_below_zero_while_the_bird_is_inside_the_pipe():
    gaps = np.full((1, 8, 2), 224.0)
    t = np.arange(600)
    dist = np.array([ph.observe(np.array([224.0]), gaps, np.array([s]))[0, 0] for s in t])
    assert dist.min() == np.float32(ph.DIST_TO_PIPE_MIN) and dist.max() == np.float32(ph.DIST_TO_PIPE_MAX)
    jumps = np.flatnonzero(np.diff(dist) > 0) + 1  # a new pipe becomes the next one
    np.testing.assert_allclose(dist[jumps], 0.2125, atol=0.004)
    assert np.all(dist[jumps - 1] < 0)


def test_pd_controller_cancels_gravity_and_pushes_both_ways():
    y, v = np.array([224.0]), np.array([0.0])
    assert ph.thrust(y, v, y / ph.SCREEN_HEIGHT)[0] == pytest.approx(ph.HOVER_THRUST)
    y1, v1 = ph.step_bird(y, v, y / ph.SCREEN_HEIGHT)
    assert (y1[0], v1[0]) == (224.0, 0.0)  # hovering at the target is an equilibrium
    assert ph.thrust(y, v, np.array([0.0]))[0] > ph.HOVER_THRUST  # target above: push up
    assert ph.thrust(y, v, np.array([1.0]))[0] < 0  # target far below: push down
    for _ in range(200):
        y, v = ph.step_bird(y, v, np.array([0.3]))
    assert y[0] == pytest.approx(0.3 * ph.SCREEN_HEIGHT, abs=1.0) and abs(v[0]) < 0.1


def draw_many(difficulty, count, seed=0):
    rng, pending, gaps = np.random.default_rng(seed), None, []
    for k in range(count):
        pair, pending = ph.draw_pipe(rng, difficulty, k, pending)
        gaps.append(pair)
    return np.array(gaps)


def test_pipes_follow_the_course_geometry_double_single_double():
    easy, hard = draw_many("easy", 400), draw_many("hard", 401)
    np.testing.assert_array_equal(easy[:, 0], easy[:, 1])
    for gaps in (easy, hard):
        np.testing.assert_array_equal(gaps, np.round(gaps))  # whole pixels
        assert gaps.min() >= ph.GAP_MARGIN and gaps.max() < ph.SCREEN_HEIGHT - ph.GAP_MARGIN
    assert easy.max() == 390 and hard[0::2, 0].max() == 240  # the tops of rng.integers' half-open ranges
    double, single = hard[0::2], hard[1::2]
    np.testing.assert_array_equal(single[:, 0], single[:, 1])
    np.testing.assert_array_equal(double[:, 1] - double[:, 0], ph.DOUBLE_GAP_SEPARATION)
    np.testing.assert_array_equal(single[:, 0], double[1:].mean(axis=1))  # centred on the next double's wall


def test_pipes_are_drawn_one_integer_per_pipe_in_spawn_order_and_reset_without_a_seed_continues():
    env = fb.FlappyBirdEnv("hard")
    env.reset(seed=5)
    for _ in range(600):
        _, _, terminated, truncated, _ = env.step(0.5)
        if terminated or truncated:
            break
    first = env.gaps[~np.isnan(env.gaps[:, 0])].copy()
    env.reset()
    second = env.gaps[: ph.PIPES_AT_RESET].copy()
    rng, pending, expected = np.random.default_rng(5), None, []
    for k in range(len(first)):
        pair, pending = ph.draw_pipe(rng, "hard", k, pending)
        expected.append(pair)
    np.testing.assert_array_equal(first, expected)
    upper = float(rng.integers(*ph.HARD_UPPER_GAP_RANGE))  # the new episode's pipe 0 is the next draw
    np.testing.assert_array_equal(second[0], [upper, upper + ph.DOUBLE_GAP_SEPARATION])


def test_info_carries_velocity_and_the_next_pipe():
    env = fb.FlappyBirdEnv("hard")
    _, info = env.reset(seed=1)
    assert info["pipe_x"] == ph.FIRST_PIPE_X and info["pipes_passed"] == 0 and info["double_gap"]  # pipe 0: double
    _, _, _, _, info = env.step(0.2)
    assert info["velocity"] < 0 and info["pipe_x"] == ph.FIRST_PIPE_X - ph.PIPE_SPEED
    assert set(info) >= {"velocity", "pipes_passed", "pipe_x", "gap1_px", "gap2_px", "double_gap"}


def test_rgb_array_frames_are_drawn_with_numpy():
    env = fb.FlappyBirdEnv("hard", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(300):
        env.step(0.5)
    frame = env.render()
    assert frame.shape == (448, 800, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 3  # sky, pipes, bird
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert fb.FlappyBirdEnv("easy").render() is None
    venv = fb.FlappyBirdVectorEnv(2, render_mode="rgb_array")
    venv.reset(seed=0)
    assert [f.shape for f in venv.render()] == [(448, 800, 3)] * 2


@pytest.mark.parametrize("difficulty", DIFFICULTIES)
def test_the_drawn_bird_overlaps_a_drawn_pipe_only_when_it_crashed(difficulty):
    expert = fb.DeterministicExpert(difficulty)
    rng = np.random.default_rng(1)
    for seed, wobble in [(1, 0.08), (2, 0.15)]:  # wobbling, it grazes gap edges, and crashes
        env = fb.FlappyBirdEnv(difficulty)
        obs, _ = env.reset(seed=seed)
        expert.reset()
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, _ = env.step(np.clip(expert.act(obs) + rng.normal(0, wobble), 0, 1))
            t = int(env._world.t[0])
            if ph.overlapping_pipe_index(t) < 0:
                continue  # no pipe level with the bird
            overlap = (screen.pipe_pixels(env.gaps, t) & screen.bird_pixels(env.bird_y)).any()
            assert overlap <= terminated, (seed, t)


@pytest.mark.parametrize("kwargs, match", [
    ({"difficulty": "medium"}, "difficulty must be 'easy' or 'hard'"),
    ({"render_mode": "human"}, "render_mode must be None or 'rgb_array'"),
])
def test_unknown_arguments_name_the_allowed_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fb.FlappyBirdEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        fb.FlappyBirdVectorEnv(2, **kwargs)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, [np.nan]])
def test_non_finite_actions_are_errors_not_perfect_episodes(bad):
    env = fb.FlappyBirdEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(bad)
    venv = fb.FlappyBirdVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([0.5, np.asarray(bad).reshape(-1)[0]]))


def test_a_whole_chunk_passed_to_step_says_to_execute_it_one_target_at_a_time():
    env = fb.FlappyBirdEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="one at a time"):
        env.step(np.full(20, 0.5))
    venv = fb.FlappyBirdVectorEnv(3)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 20\)"):
        venv.step(np.full((3, 20), 0.5))


def test_out_of_range_targets_are_clamped():
    a = run_single("easy", 0, [1.7, -3.0])
    b = run_single("easy", 0, [1.0, 0.0])
    for (oa, *_), (ob, *_) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)


def test_reset_with_the_same_seed_gives_the_same_episode():
    a = run_single("hard", 7, np.linspace(0.2, 0.8, 400))
    b = run_single("hard", 7, np.linspace(0.2, 0.8, 400))
    assert len(a) == len(b)
    for (oa, *_), (ob, *_) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
    c = run_single("hard", 8, np.linspace(0.2, 0.8, 400))
    assert not np.array_equal(a[0][0], c[0][0])


@pytest.mark.parametrize("bad", [0, -1, 1.5, "10", True])
def test_max_episode_steps_must_be_a_positive_int_or_none(bad):
    for make in (lambda: fb.FlappyBirdEnv(max_episode_steps=bad),
                 lambda: fb.FlappyBirdVectorEnv(2, max_episode_steps=bad)):
        with pytest.raises(ValueError, match=r"max_episode_steps must be a positive integer, or None"):
            make()
    assert fb.FlappyBirdEnv(max_episode_steps=None).max_episode_steps is None


@pytest.mark.parametrize("bad", [1.5, "x", -1])
def test_a_seed_that_is_not_a_non_negative_int_is_named_in_the_error(bad):
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32\), or None, got"):
        fb.FlappyBirdEnv().reset(seed=bad)
    venv = fb.FlappyBirdVectorEnv(2)
    for seed in (bad, [0, bad]):
        with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*32\), or None, got"):
            venv.reset(seed=seed)


def test_the_vector_env_takes_one_seed_per_sub_env():
    venv = fb.FlappyBirdVectorEnv(2, "hard")
    a, _ = venv.reset(seed=[7, 3])
    b, _ = venv.reset(seed=3)
    np.testing.assert_array_equal(a[1], b[0])
    with pytest.raises(ValueError, match="3 seeds for 2 sub-envs"):
        venv.reset(seed=[1, 2, 3])
