"""``python -m flappy.controls``: the check that the committed file is the code's, and the trap_anatomy table."""

import json

import pytest

import flappy as fb
from flappy import controls, measures


def tiny_control(seed: int) -> dict:
    """A control that costs nothing: two rows, one a summary-like dict, one a plain number; seeds barely differ."""
    return {"a row": {"mean": 100.0 + 0.1 * seed, "where": {"cap": 1}}, "another row": 0.5 * seed}


@pytest.fixture
def tiny_file(tmp_path, monkeypatch):
    """A copy of the committed file with ``tiny``'s rows in it, made on this machine, and ``tiny`` a control."""
    data = json.loads(controls.PATH.read_text(encoding="utf-8"))
    data["controls"]["tiny"] = {row: [tiny_control(s)[row] for s in controls.SEEDS] for row in tiny_control(0)}
    data.setdefault("fingerprints", {})["tiny"] = controls.fingerprint()
    path = tmp_path / "controls.json"
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    monkeypatch.setitem(controls.CONTROLS, "tiny", tiny_control)
    monkeypatch.setattr(controls, "PATH", path)
    return path, data


def test_an_untouched_file_matches(tiny_file, capsys):
    assert controls.main(["--check", "tiny"]) == 0
    assert "tiny: matches" in capsys.readouterr().out


def test_a_tampered_file_is_reported_as_differing_at_its_row(tiny_file, capsys):
    path, data = tiny_file
    data["controls"]["tiny"]["a row"][0]["mean"] += 1  # seed 0, the one the check recomputes
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    assert controls.main(["--check", "tiny"]) == 1
    out, err = capsys.readouterr()
    assert "tiny: differs at rows ['a row']" in out and "another row" not in out
    assert "make controls" in err and "python -m flappy.controls tiny" in err


def nudged(tiny_file, by: float, fingerprint: str) -> None:
    """Seed 0's mean of ``tiny`` moved by a relative ``by``, the file made on a machine of ``fingerprint``."""
    path, data = tiny_file
    data["controls"]["tiny"]["a row"][0]["mean"] *= 1 + by
    data.setdefault("fingerprints", {})["tiny"] = fingerprint
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")


def test_on_the_files_own_machine_every_digit_must_match(tiny_file, capsys):
    nudged(tiny_file, 0.01, controls.fingerprint())
    assert controls.main(["--check", "tiny"]) == 1
    assert "tiny: differs at rows ['a row']" in capsys.readouterr().out


def test_on_another_cpu_a_mean_within_the_tolerance_matches_and_a_larger_move_does_not(tiny_file, capsys):
    nudged(tiny_file, 0.01, "another machine")
    assert controls.main(["--check", "tiny"]) == 0
    assert "tiny: matches on another CPU than the file's (moved 0." in capsys.readouterr().out
    nudged(tiny_file, 0.10, "another machine")
    assert controls.main(["--check", "tiny"]) == 1
    assert "tiny: differs at rows ['a row']" in capsys.readouterr().out


def test_a_chaotic_row_may_move_within_two_spreads_of_the_other_seeds_on_another_cpu(tiny_file, capsys):
    path, data = tiny_file
    data["controls"]["tiny"]["a row"] = [{"mean": m} for m in (600.0, 900.0, 300.0, 900.0, 300.0)]  # others: 600 ± 300
    data["fingerprints"]["tiny"] = "another machine"
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    fresh = {"a row": {"mean": 600.0 - 250}, "another row": 0.0}  # seed 0 moved by 250: within two spreads
    controls.CONTROLS["tiny"] = lambda seed: fresh  # the fixture's monkeypatch restores CONTROLS
    assert controls.main(["--check", "tiny"]) == 0
    fresh["a row"] = {"mean": 600.0 + 700}  # beyond two spreads of the other seeds' mean
    assert controls.main(["--check", "tiny"]) == 1
    assert "differs at rows ['a row']" in capsys.readouterr().out


def test_the_fingerprint_is_the_same_run_after_run():
    first = controls.fingerprint()
    assert first == controls.fingerprint() and len(first) == 16 and int(first, 16) >= 0


def test_a_control_missing_from_the_file_is_reported(tiny_file, capsys):
    path, data = tiny_file
    del data["controls"]["tiny"]
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    assert controls.main(["--check", "tiny"]) == 1
    assert "tiny: is not in the file" in capsys.readouterr().out


def test_an_unknown_control_is_refused_with_the_names_to_choose_from(capsys):
    with pytest.raises(SystemExit) as exit_:
        controls.main(["--check", "no_such_control"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "'no_such_control'" in err and all(name in err for name in controls.CONTROLS)


def test_trap_anatomy_measures_the_policies_of_the_other_controls():
    """The trap's numbers come from the same trained policies as the rows the notebooks print beside them."""
    trap = controls.rows("trap_anatomy")
    assert trap["hard, BC recipe"] == controls.rows("execute")["hard, execute 10 of 20"]
    assert trap["hard, 50 episodes"] == controls.rows("data")["hard, 50 episodes"]
    assert set(measures.TRAP_COLUMNS.values()) <= set(trap)


def test_trap_anatomy_table_has_a_line_per_seed_and_the_mean_min_max():
    lines = controls.trap_anatomy_table("loss").splitlines()
    assert lines[0].split() == ["seed", "loss", "easy", "loss", "hard"]
    assert [line.split()[0] for line in lines[1:]] == [*map(str, controls.SEEDS), "mean", "min", "max"]
    with pytest.raises(ValueError, match="no columns"):
        controls.trap_anatomy_table("no such column")


def test_wall_share_needs_commit_states():
    with pytest.raises(ValueError, match="commit states"):
        measures.wall_share(fb.BCPolicy(), fb.collect_demos("easy", episodes=1, seed=0))


@pytest.mark.slow  # trains one policy
def test_a_tampered_real_control_is_reported(tmp_path, monkeypatch, capsys):
    data = json.loads(controls.PATH.read_text(encoding="utf-8"))
    row = "hard, unimodal demos (always the upper gap)"
    data["controls"]["unimodal"][row][0]["mean"] /= 2  # beyond another CPU's allowance too, so any machine says so
    path = tmp_path / "controls.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    monkeypatch.setattr(controls, "PATH", path)
    assert controls.main(["--check", "unimodal"]) == 1
    assert f"unimodal: differs at rows [{row!r}]" in capsys.readouterr().out


@pytest.mark.slow  # recomputes seed 0 of every control: see the cost in flappy.controls' docstring
def test_every_control_of_the_committed_file_is_current(capsys):
    code = controls.main(["--check"])
    out = capsys.readouterr().out
    assert code == 0, out
    for name in controls.CONTROLS:
        assert f"{name}: matches" in out, out
