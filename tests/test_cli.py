"""python -m flappy: one function per method, clear errors before any training."""

import json
import os
import shutil

import numpy as np
import pytest

from flappy import files
from flappy.cli import main as cli_main

TINY = ["--episodes", "1", "--epochs", "1", "--eval-episodes", "2"]


def last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def test_command_line_prints_json_and_writes_a_result_file(tmp_path, capsys):
    code = cli_main(["bc", "--env", "easy", "--episodes", "1", "--epochs", "2", "--eval-episodes", "3",
                     "--json", "--results-dir", str(tmp_path)])
    assert code == 0
    printed = last_json(capsys.readouterr().out)
    assert printed["seeds"] == [0] and printed["episodes"] == 1 and printed["epochs"] == 2
    assert printed["eval_seed"] == 1000 and printed["flappy_version"] and printed["method"] == "bc"
    (row,) = printed["per_seed"]
    assert set(row) >= {"seed", "mean", "std", "lengths", "success_rate", "crash_causes"} and len(row["lengths"]) == 3
    assert printed["mean_over_seeds"] == row["mean"] and printed["std_over_seeds"] == 0
    (written,) = tmp_path.glob("*.json")
    assert written.name == "bc_easy_seed0_episodes1_epochs2_eval-episodes3.json"
    assert json.loads(written.read_text()) == printed
    text = written.with_suffix(".txt").read_text()
    assert "crash causes" in text and "# seeds: [0]" in text and "# flappy_version" in text


@pytest.mark.slow  # 6 s: trains a recipe per seed (measured with --durations on a busy 2-core machine)
def test_seeds_train_each_seed_and_print_the_spread_over_seeds(tmp_path, capsys):
    assert cli_main(["dagger", "--env", "hard", *TINY, "--rounds", "1", "--rollout-episodes", "1",
                     "--seeds", "0,2", "--json", "--results-dir", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    printed = last_json(captured.out)
    assert [row["seed"] for row in printed["per_seed"]] == [0, 2] and printed["seeds"] == [0, 2]
    assert all(len(row["round_means"]) == 2 and set(row["crash_causes"]) for row in printed["per_seed"])
    means = np.array([row["mean"] for row in printed["per_seed"]])
    assert printed["mean_over_seeds"] == pytest.approx(means.mean())
    assert printed["std_over_seeds"] == pytest.approx(means.std(ddof=0)) and printed["std_over_seeds_ddof"] == 0
    assert "training seed 2 (2 of 2)" in captured.err, "progress goes to stderr"
    assert len(captured.out.strip().splitlines()) == 1

    assert cli_main(["bc", "--env", "easy", *TINY, "--seeds", "0-1", "--results-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "over 2 seeds: mean" in out and "ddof=0" in out
    (written,) = tmp_path.glob("bc_*.json")
    assert written.name == "bc_easy_seeds0-1_episodes1_epochs1_eval-episodes2.json"


def test_a_run_with_other_arguments_keeps_the_previous_result(tmp_path):
    for seed in ("0", "1"):
        assert cli_main(["bc", "--env", "easy", *TINY, "--seed", seed, "--results-dir", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("*.json"))) == 2 and len(list(tmp_path.glob("*.txt"))) == 2


def test_the_two_result_files_land_together_or_not_at_all(tmp_path, monkeypatch, capsys):
    real = os.replace
    calls = []

    def second_fails(a, b):
        calls.append(b)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(b))
        return real(a, b)

    monkeypatch.setattr(files.os, "replace", second_fails)
    assert cli_main(["bc", "--env", "easy", *TINY, "--results-dir", str(tmp_path)]) == 2
    assert list(tmp_path.iterdir()) == [], "neither file, and no temporary file"
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err


def test_a_full_disk_is_found_before_training(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(files.shutil, "disk_usage", lambda folder: shutil._ntuple_diskusage(100, 100, 0))
    monkeypatch.setattr("flappy.cli.train_one", lambda *a: pytest.fail("trained before checking the disk"))
    with pytest.raises(SystemExit) as exit_:
        cli_main(["bc", "--env", "easy", "--results-dir", str(tmp_path)])
    assert exit_.value.code == 2 and "full" in capsys.readouterr().err


def test_ctrl_c_is_one_line_and_exit_130(tmp_path, monkeypatch, capsys):
    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr("flappy.cli.train_one", interrupted)
    assert cli_main(["bc", "--env", "easy", "--results-dir", str(tmp_path)]) == 130
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err


@pytest.mark.parametrize("argv, words", [
    (["bc", "--env", "medium"], "invalid choice: 'medium'"),
    (["bc", "--env", "easy", "--seed", "-1"], "--seed: must be an integer in [0, 2**32), got '-1'"),
    (["bc", "--env", "easy", "--eval-seed", "-1"], "--eval-seed: must be an integer in [0, 2**32), got '-1'"),
    (["bc", "--env", "easy", "--episodes", "abc"], "--episodes: must be a positive integer, got 'abc'"),
    (["flow", "--env", "easy", "--steps", "0"], "--steps: must be a positive integer, got '0'"),
    (["bc", "--env", "easy", "--seeds", "4-0"], "--seeds: must be a range like 0-4 or a list like 0,2,5"),
    (["bc", "--env", "easy", "--seeds", "0,x"], "--seeds: must be a range like 0-4"),
    (["bc", "--env", "easy", "--seeds", "1,1"], "--seeds: names a seed twice"),
    (["bc", "--env", "easy", "--seeds", "0-4", "--seed", "1"], "not allowed with argument"),
    (["bc", "--env", "easy", "--results-dir", ""], "--results-dir: must name a path"),
    (["dagger", "--env", "easy", "--seed", "4294967295"], "--seed must be an integer in [0, 2**32 - 9) here"),
    (["bc", "--env", "easy", "--seeds", "4294967290-4294967295"], "--seeds must be an integer in [0, 2**32 - 9)"),
])
def test_command_line_rejects_bad_options_in_one_line_before_training(argv, words, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli_main(argv)
    assert exit_.value.code == 2
    assert words in capsys.readouterr().err


def test_command_line_finds_an_unwritable_results_dir_before_training(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(SystemExit) as exit_:
        cli_main(["bc", "--env", "easy", "--results-dir", str(blocker / "results")])
    assert exit_.value.code == 2 and "--results-dir" in capsys.readouterr().err


def test_help_states_every_default_in_plain_text(capsys):
    with pytest.raises(SystemExit):
        cli_main(["dagger", "--help"])
    text = capsys.readouterr().out
    assert "``" not in text and "(default results/)" in text and "(default 4)" in text
