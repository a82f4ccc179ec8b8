"""Flights as files: the file is the flight, the env is the truth; a class's flights train BC."""

import json
import os

import numpy as np
import pytest

import flappy as fb
from flappy import classroom, files, flights
from flappy.cli import main as cli_main


def flown(difficulty="hard", seed=3, level=0.5):
    """Targets of a flight that holds one height until it crashes (it ends on its last target)."""
    episode = flights.replay(difficulty, seed, np.full(fb.MAX_STEPS, level), stop_at_crash=True)
    return np.full(episode.length, level)


def expert_targets(seed=0, side="upper"):
    (episode,) = fb.data.run_expert(fb.DeterministicExpert("hard", side=side), 1, seed)
    return np.round(episode.actions.astype(np.float64), 4)


def test_a_saved_flight_replays_to_the_same_steps_as_the_env(tmp_path):
    targets = flown()
    path = flights.save(tmp_path / "ada-first", difficulty="hard", seed=3, targets=targets, pilot="ada")
    assert path == tmp_path / "ada-first.flight" and path.exists()
    flight = flights.load(path)
    env = fb.FlappyBirdEnv("hard")
    obs, _ = env.reset(seed=3)
    for t, target in enumerate(targets):
        assert np.array_equal(flight.episode.obs[t], obs)
        obs, _, terminated, _, info = env.step(float(target))
    assert terminated and flight.end == info["crash_cause"] and flight.length == len(targets)
    assert flight.pilot == "ada" and flight.seed == 3 and flight.difficulty == "hard"
    assert np.array_equal(flight.targets, targets) and flight.episode.obs.shape == (len(targets) + 1, 4)


@pytest.mark.slow  # replays whole 1000-step flights (5-25 s on a busy 2-core machine)
def test_a_flight_that_reached_the_cap_saves_and_says_so(tmp_path):
    flight = flights.load(flights.save(tmp_path / "e", difficulty="hard", seed=0, targets=expert_targets()))
    assert flight.length == fb.MAX_STEPS and flight.end == "cap" and flight.pilot == "anonymous"
    assert set(flight.gaps_taken().values()) == {"upper"}
    lower = flights.load(flights.save(tmp_path / "l", difficulty="hard", seed=0,
                                      targets=expert_targets(side="lower")))
    assert set(lower.gaps_taken().values()) == {"lower"} and 0 in lower.gaps_taken()


@pytest.mark.parametrize("targets, words", [
    (np.full(30, 0.5), "has not ended"),  # neither crashed nor at the cap
    (np.full(400, 0.5), "ended at step"),  # targets after the crash
    ([0.5, float("nan")], "finite"),
    ([0.5, 1.5], "in [0, 1]"),
    ([], "shape (T,)"),
    ("0.5", "real number"),
])
def test_save_refuses_what_is_not_one_whole_flight(tmp_path, targets, words):
    with pytest.raises(ValueError, match=None) as error:
        flights.save(tmp_path / "x", difficulty="hard", seed=3, targets=targets)
    assert words in str(error.value)
    assert not list(tmp_path.iterdir())  # nothing written, not even a temporary file


def test_save_never_replaces_a_flight_and_checks_its_arguments(tmp_path):
    path = flights.save(tmp_path / "a", difficulty="hard", seed=3, targets=flown())
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="a flight is saved there already"):
        flights.save(path, difficulty="hard", seed=3, targets=flown())
    assert path.read_bytes() == before
    for bad, words in [({"difficulty": "medium"}, "difficulty"), ({"seed": -1}, "seed"),
                       ({"pilot": "../x"}, "pilot must be a name")]:
        with pytest.raises(ValueError, match=words):
            flights.save(tmp_path / "b", **{"difficulty": "hard", "seed": 3, "targets": flown(), **bad})


def test_a_write_that_fails_leaves_no_half_written_file(tmp_path, monkeypatch):
    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", full_disk)
    with pytest.raises(OSError):
        flights.save(tmp_path / "a", difficulty="hard", seed=3, targets=flown())
    assert not list(tmp_path.iterdir())


def edited(path, change):
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record))


@pytest.mark.parametrize("change, words", [
    (lambda r: r["targets"].__setitem__(10, 0.0), "edited"),  # another flight than the file says
    (lambda r: r.update(targets=r["targets"][:-5]), "edited"),
    (lambda r: r.update(targets=r["targets"][:-5], digest=flights.digest(r["targets"][:-5])), "cut short"),
    (lambda r: r.update(targets=r["targets"] + [0.5], digest=flights.digest(r["targets"] + [0.5])), "ended at step"),
    (lambda r: r.update(length=r["length"] - 1), "edited"),
    (lambda r: r.update(end="cap"), "edited"),
    (lambda r: r.update(physics="0" * 16), "other physics"),
    (lambda r: r.update(difficulty="easy"), "ended at step"),  # easy mode's gaps: it crashes earlier
    (lambda r: r.update(difficulty="medium"), "difficulty"),
    (lambda r: r.update(flappy_flight=2), "format"),
    (lambda r: r.update(seed="3"), "seed"),
    (lambda r: r.update(targets="0.5"), "targets"),
])
def test_a_file_that_does_not_replay_is_refused_naming_it(tmp_path, change, words):
    path = flights.save(tmp_path / "ada", difficulty="hard", seed=3, targets=flown())
    edited(path, change)
    with pytest.raises(flights.FlightError) as error:
        flights.load(path)
    message = str(error.value)
    assert message.startswith(str(path)) and words in message and "\n" not in message


@pytest.mark.parametrize("content", [b"", b"\x00\xff binary", b"[1, 2]", b'{"flappy_flight": 1'])
def test_a_damaged_file_is_one_line_naming_it(tmp_path, content):
    path = tmp_path / "bad.flight"
    path.write_bytes(content)
    with pytest.raises(flights.FlightError, match="bad.flight: not a flight file"):
        flights.load(path)


def test_the_physics_fingerprint_is_fixed_for_this_physics():
    # Recomputed from the env each run: a change to the rules changes it, and old flight files are then refused.
    assert flights.physics_fingerprint() == flights.physics_fingerprint.__wrapped__()
    assert len(flights.physics_fingerprint()) == 16


@pytest.mark.slow  # replays whole 1000-step flights (5-25 s on a busy 2-core machine)
def test_a_folder_of_flights_counts_the_gaps_and_skips_short_flights(tmp_path):
    classroom.scripted_class(tmp_path, classroom.pilots(2, 1))
    short = flights.save(tmp_path / "crash", difficulty="hard", seed=9, targets=flown("hard", 9, 0.0), pilot="ceiling")
    (tmp_path / "notes.txt").write_text("other files are left alone")
    (tmp_path / "sub").mkdir()
    assert len(classroom.load_folder(tmp_path).flights) == 4  # the quickest crash (37 steps) is longer than 20
    flown_class = classroom.load_folder(tmp_path, chunk=40)
    assert len(flown_class.flights) == 3 and [f.path for f in flown_class.skipped] == [short]
    assert flown_class.gap_counts()[0] == {"pipe": 0, "upper": 2, "lower": 1}
    assert "skipped 1 shorter than one chunk (40 steps): crash.flight" in flown_class.summary()
    demos = classroom.to_demos(flown_class)
    assert len(demos) == 3 * (fb.MAX_STEPS - 40 + 1) and demos.actions.shape[1] == 40
    flown_class = classroom.load_folder(tmp_path)
    demos = classroom.to_demos(flown_class)
    expert_windows = fb.window_chunks(flown_class.flights[0].episode.actions)
    assert np.array_equal(demos.actions[: len(expert_windows)], expert_windows)  # windowed as the expert's demos


@pytest.mark.slow  # replays whole 1000-step flights (5-25 s on a busy 2-core machine)
def test_a_scripted_class_is_written_once_and_replaces_nobody(tmp_path):
    classroom.scripted_class(tmp_path, classroom.pilots(1, 0))
    (path,) = tmp_path.glob("*.flight")
    stamp = path.stat().st_mtime_ns
    classroom.scripted_class(tmp_path, classroom.pilots(1, 0))
    assert path.stat().st_mtime_ns == stamp
    flights.save(path, difficulty="hard", seed=0, targets=flown("hard", 0), pilot="ada", overwrite=True)  # Ada's
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="a flight is saved there already"):
        classroom.scripted_class(tmp_path, classroom.pilots(1, 0))
    assert path.read_bytes() == before


def make(folder, *names):
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        flights.save(folder / name, difficulty="hard", seed=3, targets=flown())
    return folder


@pytest.mark.parametrize("setup, words", [
    (lambda d: d / "missing", "it does not exist"),
    (lambda d: make(d / "empty"), "holds no .flight files"),
    (lambda d: [(d / "f.flight").write_text("{}"), d][1], "f.flight: not a flight file"),
])
def test_a_bad_flight_folder_is_one_line_exit_2_and_nothing_trained(tmp_path, capsys, setup, words):
    folder = setup(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        cli_main(["bc", "--env", "hard", "--demos", str(folder), "--results-dir", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and words in err and "Traceback" not in err and not (tmp_path / "r").exists()


def refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        cli_main(argv)
    assert exit_.value.code == 2
    return capsys.readouterr().err


def test_a_folder_mixing_difficulties_or_of_the_other_mode_is_refused(tmp_path, capsys):
    folder = make(tmp_path / "c", "a")
    flights.save(folder / "b", difficulty="easy", seed=1, targets=flown("easy", 1, 0.0))
    assert "b.flight: a 'easy' flight" in refused(["bc", "--env", "hard", "--demos", str(folder)], capsys)
    (folder / "b.flight").unlink()
    assert "only 'easy' flights" in refused(["bc", "--env", "easy", "--demos", str(folder)], capsys)
    assert "leave --episodes out" in refused(["bc", "--env", "hard", "--demos", str(folder), "--episodes", "3"],
                                             capsys)


def test_only_short_flights_is_nothing_to_learn_from(tmp_path):
    flights.save(tmp_path / "c", difficulty="hard", seed=9, targets=flown("hard", 9, 0.0))
    with pytest.raises(flights.FlightError, match="shorter than one chunk"):
        classroom.load_folder(tmp_path, chunk=40)


@pytest.mark.slow  # trains BC on two scripted classes over two seeds (about 30 s on a busy 2-core machine)
def test_a_split_class_flies_into_the_wall_and_an_agreed_class_flies(tmp_path, capsys):
    """The lesson from the flights: one gap for every state flies; two gaps for one state average into the wall."""
    classes = {"agreed": classroom.pilots(10, 0), "split": classroom.pilots(5, 5)}
    out = {}
    for name, pilots_ in classes.items():
        classroom.scripted_class(tmp_path / name, pilots_)
        assert cli_main(["bc", "--env", "hard", "--demos", str(tmp_path / name), "--seeds", "0,1", "--json",
                         "--results-dir", str(tmp_path / "results")]) == 0
        out[name] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["agreed"]["mean_over_seeds"] >= 800
    split = out["split"]
    crashes = sum(sum(r["crash_causes"].values()) for r in split["per_seed"])
    wall = sum(r["crash_causes"]["between_gaps"] for r in split["per_seed"])
    assert wall > crashes / 2 and split["mean_over_seeds"] < out["agreed"]["mean_over_seeds"] - 300
    assert split["data"]["gaps_taken"][0] == {"pipe": 0, "upper": 5, "lower": 5}
    assert split["data"]["flights"] == 10 and split["label"] == "bc-flights" and "episodes" not in split
    assert sorted(os.listdir(tmp_path / "results")) == [
        "bc-flights_hard_seeds0-1_demos-agreed.json", "bc-flights_hard_seeds0-1_demos-agreed.txt",
        "bc-flights_hard_seeds0-1_demos-split.json", "bc-flights_hard_seeds0-1_demos-split.txt"]
    # the notebook's function gives the CLI's numbers
    results = classroom.bc_over_seeds(classroom.load_folder(tmp_path / "split"), seeds=(0, 1), progress=False)
    assert [r.mean for r in results.values()] == [r["mean"] for r in split["per_seed"]]
