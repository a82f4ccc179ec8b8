"""The env and the expert against runs recorded from the course homework's own env and expert.

``tests/data/course_trajectories.json`` holds 18 runs (easy and hard; seeds 0, 1,
42; a constant target, a sine sweep and the course expert choosing the upper
gap). Same seed and same actions must give the same pipes, the same float32
observations bit for bit, the same rewards and episode ends, and the bird's
height and velocity to the 9 decimals recorded.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import flappy as fb
from flappy import physics as ph

RUNS = json.loads((Path(__file__).parent / "data" / "course_trajectories.json").read_text())["runs"]
SEEDS = sorted({run["seed"] for run in RUNS})
PX = 1e-9  # the recorded heights and velocities have 9 decimals


def run_id(run):
    return f"{run['difficulty']}-{run['seed']}-{run['program']}"


def replay_single(run):
    """Step one FlappyBirdEnv with the run's actions; everything it emitted, as arrays."""
    env = fb.FlappyBirdEnv(run["difficulty"])
    obs, info = env.reset(seed=run["seed"])
    initial_gaps = env.gaps[: ph.PIPES_AT_RESET].copy()
    out = {"obs": [obs], "bird_y": [env.bird_y], "bird_vel": [info["velocity"]],
           "rewards": [], "terminated": [], "truncated": []}
    for action in np.asarray(run["actions"], dtype=np.float32):
        obs, reward, terminated, truncated, info = env.step(action[None])
        for key, value in zip(["obs", "bird_y", "bird_vel", "rewards", "terminated", "truncated"],
                              [obs, env.bird_y, info["velocity"], reward, terminated, truncated]):
            out[key].append(value)
    out = {key: np.asarray(value) for key, value in out.items()}
    out["pipe_gaps"] = env.gaps[~np.isnan(env.gaps[:, 0])]
    out["initial_gaps"] = initial_gaps
    return out


def assert_same_run(mine, run):
    np.testing.assert_array_equal(mine["pipe_gaps"], run["pipe_gaps"])
    assert mine["obs"].dtype == np.float32
    np.testing.assert_array_equal(mine["obs"], np.asarray(run["obs"], dtype=np.float32))
    np.testing.assert_allclose(mine["bird_y"], run["bird_y"], rtol=0, atol=PX)
    np.testing.assert_allclose(mine["bird_vel"], run["bird_vel"], rtol=0, atol=PX)
    assert mine["rewards"].tolist() == run["rewards"]
    assert mine["terminated"].tolist() == run["terminated"]
    assert mine["truncated"].tolist() == run["truncated"]


@pytest.mark.parametrize("run", RUNS, ids=run_id)
def test_the_single_env_replays_the_course_run_exactly(run):
    mine = replay_single(run)
    centres = ph.pipe_x(np.arange(ph.PIPES_AT_RESET), 0)
    np.testing.assert_array_equal(np.column_stack([centres, mine["initial_gaps"]]), run["initial_pipes"])
    assert_same_run(mine, run)
    assert len(mine["rewards"]) == run["length"]


@pytest.mark.parametrize("difficulty", ["easy", "hard"])
@pytest.mark.parametrize("program", ["constant_0.5", "sine", "expert_upper"])
def test_every_sub_env_of_the_vector_env_replays_its_course_run(difficulty, program):
    runs = [next(r for r in RUNS if (r["difficulty"], r["seed"], r["program"]) == (difficulty, s, program))
            for s in SEEDS]
    n, steps = len(runs), max(r["length"] for r in runs)
    actions = np.full((steps, n), 0.5, dtype=np.float32)  # after an episode ends, anything
    for i, run in enumerate(runs):
        actions[: run["length"], i] = run["actions"]
    venv = fb.FlappyBirdVectorEnv(n, difficulty)
    obs, info = venv.reset(seed=SEEDS)
    records = [(obs, venv.bird_y, info["velocity"], None, None, None)]
    for t in range(steps):
        obs, reward, terminated, truncated, info = venv.step(actions[t])
        records.append((obs, venv.bird_y, info["velocity"], reward, terminated, truncated))
        for i in np.flatnonzero(terminated | truncated):
            if t + 1 == runs[i]["length"]:  # the ended episode's pipes stay until the next step
                np.testing.assert_array_equal(venv.gaps[i][~np.isnan(venv.gaps[i, :, 0])], runs[i]["pipe_gaps"])
    for i, run in enumerate(runs):
        rows = records[: run["length"] + 1]
        mine = {
            "obs": np.stack([r[0][i] for r in rows]),
            "bird_y": np.array([r[1][i] for r in rows]),
            "bird_vel": np.array([r[2][i] for r in rows]),
            "rewards": np.array([r[3][i] for r in rows[1:]]),
            "terminated": np.array([r[4][i] for r in rows[1:]]),
            "truncated": np.array([r[5][i] for r in rows[1:]]),
            "pipe_gaps": np.asarray(run["pipe_gaps"]),  # checked at the episode's end above
        }
        assert_same_run(mine, run)


@pytest.mark.parametrize("run", [r for r in RUNS if r["program"] == "expert_upper"], ids=run_id)
def test_the_upper_gap_expert_flies_the_course_experts_targets_to_the_last_float32_bit(run):
    env, expert = fb.FlappyBirdEnv(run["difficulty"]), fb.DeterministicExpert(run["difficulty"])
    obs, _ = env.reset(seed=run["seed"])
    expert.reset()
    targets = []
    for _ in range(run["length"]):
        target = np.float32(expert.act(obs))  # the course's runs sent float32 actions
        targets.append(target)
        obs, _, terminated, truncated, _ = env.step(np.array([target]))
        if terminated or truncated:
            break
    np.testing.assert_array_equal(np.array(targets, dtype=np.float32), np.asarray(run["actions"], dtype=np.float32))
    np.testing.assert_array_equal(obs, np.asarray(run["obs"][-1], dtype=np.float32))


def test_every_recorded_observation_is_inside_the_observation_space():
    space = fb.FlappyBirdEnv().observation_space
    every = np.concatenate([np.asarray(r["obs"], dtype=np.float32) for r in RUNS])
    assert all(space.contains(o) for o in every)
    assert every[:, 0].min() < 0  # inside a pipe, dist_to_pipe dips below zero
    assert every[:, 0].min() == pytest.approx(ph.DIST_TO_PIPE_MIN)  # and the bound is reached
