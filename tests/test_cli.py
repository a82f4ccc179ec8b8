"""python -m flappy: one function per method, clear errors before any training."""

import json

import pytest

from flappy.cli import main as cli_main


def test_command_line_prints_json_and_writes_a_result_file(tmp_path, capsys):
    code = cli_main(["bc", "--env", "easy", "--episodes", "1", "--epochs", "2", "--eval-episodes", "3",
                     "--json", "--results-dir", str(tmp_path)])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert set(printed) >= {"mean", "std", "lengths", "success_rate", "crash_causes"}
    assert len(printed["lengths"]) == 3
    assert json.loads((tmp_path / "bc_easy.json").read_text()) == printed
    assert "crash causes" in (tmp_path / "bc_easy.txt").read_text()


@pytest.mark.parametrize("argv, words", [
    (["bc", "--env", "medium"], "invalid choice: 'medium'"),
    (["bc", "--env", "easy", "--seed", "-1"], "--seed: must be an integer in [0, 2**32), got '-1'"),
    (["bc", "--env", "easy", "--eval-seed", "-1"], "--eval-seed: must be an integer in [0, 2**32), got '-1'"),
    (["bc", "--env", "easy", "--episodes", "abc"], "--episodes: must be a positive integer, got 'abc'"),
    (["flow", "--env", "easy", "--steps", "0"], "--steps: must be a positive integer, got '0'"),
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
