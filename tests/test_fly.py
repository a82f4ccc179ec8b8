"""fb.widgets.fly without a browser: the kernel's side steps FlappyBirdEnv exactly, and saves whole flights only.

The front end's messages are sent to the widget's handler as JupyterLab would
send them (``{"kind": "start"}``, ``{"kind": "step", "target": t}``); the browser
itself is tests/test_fly_browser.py's.
"""

import base64
import io
import json

import numpy as np
import pytest
from PIL import Image

import flappy as fb
from flappy import fly as fly_module
from flappy import widgets

# A scripted pilot: a slow wave through the screen, rounded as the front end rounds (4 decimals).
WAVE = [round(0.5 + 0.3 * np.sin(t / 25), 4) for t in range(fb.MAX_STEPS)]


def direct(difficulty, seed, targets):
    """(length, crash cause or None) of ``targets`` flown straight in FlappyBirdEnv."""
    env = fb.FlappyBirdEnv(difficulty)
    env.reset(seed=seed)
    for t, target in enumerate(targets, 1):
        _, _, terminated, truncated, info = env.step(target)
        if terminated or truncated:
            return t, info.get("crash_cause")
    raise AssertionError("the targets ran out before the episode ended")


def fly_through_handler(box, targets):
    """Send start, then one step per target, to the widget's handler; the scenes it sent back."""
    sent = []
    box.canvas.send = sent.append  # what would go to the browser
    box.canvas.handle({"kind": "start", "view": "test"})
    for target in targets:
        box.canvas.handle({"kind": "step", "target": target})
        if sent[-1]["done"]:
            break
    return sent


@pytest.mark.parametrize("difficulty, seed", [("hard", 0), ("hard", 3), ("easy", 1)])
def test_the_handler_steps_the_env_exactly(difficulty, seed):
    box = widgets.fly(difficulty, seed)
    scenes = fly_through_handler(box, WAVE)
    length, cause = direct(difficulty, seed, WAVE)
    end = scenes[-1]
    assert (end["step"], end["cause"], end["done"]) == (length, cause, True)
    assert [s["step"] for s in scenes] == list(range(length + 1))  # the start, then one scene per step
    assert box.flights == [fly_module.Finished(seed, tuple(WAVE[:length]), length, cause)]
    assert end["words"] == fly_module.CAUSE_WORDS[cause]


def test_a_scene_shows_the_env_state():
    game = fly_module.Game("hard", 0)
    game.start()
    for _ in range(200):
        scene = game.step(0.4)
    env = fb.FlappyBirdEnv("hard")
    env.reset(seed=0)
    for _ in range(200):
        env.step(0.4)
    assert scene["y"] == env.bird_y
    x = [p[0] for p in scene["pipes"]]
    assert x == sorted(x) and all(-30 < a < 830 for a in x) and len(x) >= 3
    on_screen = [k for k in range(len(env.gaps)) if not np.isnan(env.gaps[k, 0])
                 and abs(fb.physics.pipe_x(k, 200) - 400) < 430]
    assert [p[1:] for p in scene["pipes"]] == [list(env.gaps[k]) for k in on_screen]


def test_messages_while_no_flight_runs_do_nothing():
    box = widgets.fly("hard", 0)
    game = box.game
    before = dict(game.scene)
    assert game.step(0.1) == before  # before the first start
    sent = fly_through_handler(box, WAVE)
    after = dict(game.scene)
    for target in (0.0, 0.9, float("nan"), "up", None, True):
        box.canvas.handle({"kind": "step", "target": target})
    assert sent[-1] == {"kind": "scene", **after} and game.scene == after and len(game.flights) == 1
    assert game.env.bird_y == after["y"]
    box.canvas.handle({"kind": "hover"})  # unknown kinds are ignored
    box.canvas.handle("not a dict")
    assert game.scene == after


def test_restarts_fly_the_next_seeds():
    game = fly_module.Game("hard", 5)
    for n in range(3):
        assert game.start()["seed"] == 5 + n
        while not game.step(0.0)["done"]:
            pass
    assert [f.seed for f in game.flights] == [5, 6, 7]
    assert all(f.cause == "ceiling" for f in game.flights)


def test_a_finished_flight_is_saved_and_replays(tmp_path):
    box = widgets.fly("hard", 2, folder=tmp_path, name="ada")
    scenes = fly_through_handler(box, WAVE)
    (path,) = tmp_path.iterdir()
    assert path.name == "ada-hard-seed2-000.flight"
    assert box.canvas.status == f"saved to {path}"
    flight = fb.flights.load(path)
    assert flight.episode.length == scenes[-1]["step"] and flight.episode.crash_cause == scenes[-1]["cause"]
    assert (flight.pilot, flight.seed, flight.difficulty) == ("ada", 2, "hard")
    assert flight.targets.tolist() == WAVE[: scenes[-1]["step"]]
    # the next flight, on seed 3; the same seed again later takes the next free number
    fly_through_handler(box, WAVE)
    again = widgets.fly("hard", 2, folder=tmp_path, name="ada")
    fly_through_handler(again, WAVE)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "ada-hard-seed2-000.flight", "ada-hard-seed2-001.flight", "ada-hard-seed3-000.flight"]


def test_a_flight_at_the_step_cap_is_saved(tmp_path):
    game = fly_module.Game("easy", 0, folder=tmp_path)
    env, expert = fb.FlappyBirdEnv("easy"), fb.DeterministicExpert("easy")  # the expert flies easy to the cap
    obs, _ = env.reset(seed=0)
    scene = game.start()
    while not scene["done"]:
        target = round(expert.act(obs), 4)
        scene = game.step(target)
        obs = env.step(target)[0]
    assert scene["step"] == fb.MAX_STEPS and scene["cause"] is None and scene["words"] == "reached 1000 steps"
    (path,) = tmp_path.iterdir()
    assert fb.flights.load(path).episode.length == fb.MAX_STEPS


def test_closing_mid_flight_writes_nothing(tmp_path):
    box = widgets.fly("hard", 0, folder=tmp_path)
    sent = []
    box.canvas.send = sent.append
    box.canvas.handle({"kind": "start", "view": "v"})
    for target in WAVE[:50]:
        box.canvas.handle({"kind": "step", "target": target})
    box.close()
    assert not box.game.running and box.game.flights == []
    assert box.game.step(0.5) == box.game.scene  # a late message steps nothing
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["a b", "", "../up", "ünï", "x" * 41, "a.flight"])
def test_a_bad_name_is_refused_and_nothing_saved(tmp_path, name):
    box = widgets.fly("hard", 0, folder=tmp_path)
    box.pilot.value = name
    assert "letters, digits, - or _" in box.canvas.status and repr(name) in box.canvas.status
    fly_through_handler(box, WAVE)
    assert list(tmp_path.iterdir()) == [] and len(box.game.flights) == 1
    assert "not saved" in box.canvas.status
    box.pilot.value = "fixed-name_2"
    assert box.canvas.status == ""
    fly_through_handler(box, WAVE)
    assert [p.name for p in tmp_path.iterdir()] == ["fixed-name_2-hard-seed1-000.flight"]


def test_the_start_picture_is_in_the_mimebundle():
    box = widgets.fly("hard", 0)
    data = box._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in data
    frame = np.asarray(Image.open(io.BytesIO(base64.b64decode(data["image/png"]))).convert("RGB"))
    env = fb.FlappyBirdEnv("hard", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(fly_module.OPENING_STEP):
        env.step(0.5)
    # the env's own frame with the first flight's pipes on screen; the instructions cover only its top
    assert frame.shape == (448, 800, 3) and np.array_equal(frame[120:], env.render()[120:])
    assert (env.render()[120:] == fb.plots.screen.PIPE_GREEN).all(axis=-1).any()  # a pipe is in the picture
    scene = box.canvas.scene
    assert (scene["step"], scene["running"], scene["y"]) == (0, False, 224.0)


def test_the_front_end_is_sent_the_games_constants():
    c = fly_module.constants()
    assert (c["width"], c["height"], c["bird_x"], c["bird_radius"]) == (800, 448, 80, 15)
    assert c["drawn_gap_half"] == 52.5 and c["max_steps"] == fb.MAX_STEPS
    assert c["sky"] == "rgb({}, {}, {})".format(*fb.plots.screen.SKY)
    json.dumps(c)
    source = (fly_module.Path(fly_module.__file__).with_name("fly.js")).read_text()
    for number in ("800", "448", "52.5", "80", "1000"):  # the JS takes the geometry from Python
        assert f" {number}" not in source.replace("1e4", ""), number


def test_bad_arguments_say_what_to_pass():
    with pytest.raises(ValueError, match="difficulty"):
        widgets.fly("medium")
    with pytest.raises(ValueError, match="seed"):
        widgets.fly("hard", seed=-1)
