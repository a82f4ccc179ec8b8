"""notebooks/exercises/ kept in sync without losing a student's work: manifest, edits kept, --force, --check."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from exercise_notebooks import write_lecture_folder
from nbformat.v4 import new_markdown_cell

from flappy.exercises.__main__ import main
from flappy.exercises.manifest import BACKUP_FOLDER, MANIFEST_NAME, read_manifest
from flappy.exercises.notebooks import file_hash, lecture_notebooks
from flappy.exercises.sync import check_student_copies, write_student_copies

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def folders(tmp_path):
    return write_lecture_folder(tmp_path)


def fill_in(path: Path, answer: str = "    return 42  # my answer") -> None:
    """What a student does: write an answer into the copy and save it from Jupyter."""
    nb = nbformat.read(path, as_version=4)
    nb.cells[1].source += "\n" + answer
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", name="stdout", text="ran\n")]
    nbformat.write(nb, path)


def change_lecture(src: Path, name: str = "03_tiny.ipynb") -> None:
    lecture = nbformat.read(src / name, as_version=4)
    lecture.cells[0].source += "\nOne more line."
    nbformat.write(lecture, src / name)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_copies_are_byte_identical_and_a_clean_regeneration_changes_nothing(folders, tmp_path):
    src, dst = folders
    first = write_student_copies(src, dst)
    assert [p.name for p in first.written] == ["01_intro.ipynb", "03_tiny.ipynb"]
    other = tmp_path / "again"
    write_student_copies(src, other)
    assert snapshot(dst) == snapshot(other)
    before = snapshot(dst)
    again = write_student_copies(src, dst)
    assert again.written == again.removed == again.kept == again.backups == []
    assert snapshot(dst) == before
    copy = nbformat.read(dst / "03_tiny.ipynb", as_version=nbformat.NO_CONVERT)
    assert [cell.id for cell in copy.cells] == [f"tiny-{i}" for i in range(5)]
    assert (dst / "03_tiny.ipynb").read_text(encoding="utf-8").endswith("}\n")


def test_the_manifest_records_the_hashes_of_copy_and_source(folders):
    src, dst = folders
    write_student_copies(src, dst)
    manifest = read_manifest(dst)
    assert sorted(manifest) == ["01_intro.ipynb", "03_tiny.ipynb"]
    for path in lecture_notebooks(src):
        assert manifest[path.name].source_sha256 == file_hash(path)
        assert manifest[path.name].copy_sha256 == file_hash(dst / path.name)
    data = json.loads((dst / MANIFEST_NAME).read_text())
    assert data["format"] == 1 and "about" in data


def test_a_copy_as_last_generated_follows_its_lecture(folders):
    src, dst = folders
    write_student_copies(src, dst)
    change_lecture(src)
    assert any("03_tiny.ipynb: stale" in p for p in check_student_copies(src, dst).problems)
    done = write_student_copies(src, dst)
    assert done.written == [dst / "03_tiny.ipynb"] and done.kept == []
    assert "One more line." in (dst / "03_tiny.ipynb").read_text()
    assert check_student_copies(src, dst, strict=True).problems == []


def test_a_filled_in_copy_and_a_duplicate_survive_regeneration(folders, capsys):
    src, dst = folders
    write_student_copies(src, dst)
    fill_in(dst / "03_tiny.ipynb")
    shutil.copy(dst / "03_tiny.ipynb", dst / "03_tiny-Copy1.ipynb")  # File > Duplicate in Jupyter
    (dst / "01_mine.ipynb").write_text("not even a notebook")
    mine = {name: (dst / name).read_bytes() for name in ("03_tiny.ipynb", "03_tiny-Copy1.ipynb", "01_mine.ipynb")}

    assert main(["--src", str(src), "--dst", str(dst)]) == 0
    change_lecture(src, "01_intro.ipynb")  # even when other copies are regenerated
    assert main(["--src", str(src), "--dst", str(dst)]) == 0
    out = capsys.readouterr().out
    assert {name: (dst / name).read_bytes() for name in mine} == mine
    assert f"kept {(dst / '03_tiny.ipynb').as_posix()}" in out and "--force" in out
    assert f"left alone {(dst / '03_tiny-Copy1.ipynb').as_posix()}" in out
    assert f"wrote {(dst / '01_intro.ipynb').as_posix()}" in out
    assert not (dst / BACKUP_FOLDER).exists()

    checked = check_student_copies(src, dst)
    assert checked.problems == [] and len(checked.students) == 3
    assert len(check_student_copies(src, dst, strict=True).problems) == 3


def test_a_filled_in_copy_is_never_stale_even_when_its_lecture_changes(folders, capsys):
    """The sync rule: only a copy as the tool wrote it can be stale; a student's work is kept and passes."""
    src, dst = folders
    write_student_copies(src, dst)
    fill_in(dst / "03_tiny.ipynb")
    mine = (dst / "03_tiny.ipynb").read_bytes()
    change_lecture(src)
    assert main(["--src", str(src), "--dst", str(dst)]) == 0
    out = capsys.readouterr().out
    assert (dst / "03_tiny.ipynb").read_bytes() == mine
    assert "kept" in out and "--force" in out and BACKUP_FOLDER in out
    assert main(["--check", "--src", str(src), "--dst", str(dst)]) == 0
    out = capsys.readouterr().out
    assert "03_tiny.ipynb changed since" in out and "a student's work" in out
    assert main(["--check", "--strict", "--src", str(src), "--dst", str(dst)]) == 1


def test_force_keeps_a_backup_first(folders, capsys):
    src, dst = folders
    write_student_copies(src, dst)
    fill_in(dst / "03_tiny.ipynb")
    mine = (dst / "03_tiny.ipynb").read_bytes()
    assert main(["--force", "--src", str(src), "--dst", str(dst)]) == 0
    out = capsys.readouterr().out
    backups = list((dst / BACKUP_FOLDER).glob("*/03_tiny.ipynb"))
    assert len(backups) == 1 and backups[0].read_bytes() == mine
    assert f"as {backups[0].as_posix()}" in out
    assert "my answer" not in (dst / "03_tiny.ipynb").read_text()
    assert check_student_copies(src, dst, strict=True).problems == []
    assert lecture_notebooks(dst) == [dst / "01_intro.ipynb", dst / "03_tiny.ipynb"], "a backup is no lesson"

    saved = []
    for answer in ("    return 43", "    return 44"):  # twice in the same second: two backup folders
        fill_in(dst / "03_tiny.ipynb", answer)
        saved += [backup for _, backup in write_student_copies(src, dst, force=True, now=1e9).backups]
    assert [p.parent.name for p in saved] == ["20010909-014640", "20010909-014640-2"] or len(set(saved)) == 2
    assert "return 43" in saved[0].read_text() and "return 44" in saved[1].read_text()


def test_generated_copies_of_a_removed_lecture_go_and_edited_ones_stay(folders):
    src, dst = folders
    (src / "05_gone.ipynb").write_bytes((src / "03_tiny.ipynb").read_bytes())
    (src / "06_gone.ipynb").write_bytes((src / "03_tiny.ipynb").read_bytes())
    write_student_copies(src, dst)
    fill_in(dst / "06_gone.ipynb")
    (src / "05_gone.ipynb").unlink()
    (src / "06_gone.ipynb").unlink()
    problems = check_student_copies(src, dst).problems
    assert len(problems) == 1 and "05_gone.ipynb: extra" in problems[0]
    done = write_student_copies(src, dst)
    assert done.removed == [dst / "05_gone.ipynb"] and done.kept == [dst / "06_gone.ipynb"]
    assert (dst / "06_gone.ipynb").exists() and "05_gone.ipynb" not in read_manifest(dst)
    done = write_student_copies(src, dst, force=True)
    assert done.removed == [dst / "06_gone.ipynb"] and len(done.backups) == 1
    assert sorted(read_manifest(dst)) == ["01_intro.ipynb", "03_tiny.ipynb"]


def test_check_names_missing_stale_and_unlisted_copies(folders, capsys):
    src, dst = folders
    assert check_student_copies(src, dst).problems[0].endswith("missing; run `python -m flappy.exercises` to write it")
    assert main(["--src", str(src), "--dst", str(dst)]) == 0
    assert main(["--check", "--strict", "--src", str(src), "--dst", str(dst)]) == 0
    assert "2 student copies" in capsys.readouterr().out

    change_lecture(src)
    assert main(["--check", "--src", str(src), "--dst", str(dst)]) == 1
    err = capsys.readouterr().err
    assert "03_tiny.ipynb: stale, " in err and "03_tiny.ipynb changed since it was generated" in err

    write_student_copies(src, dst)
    (dst / MANIFEST_NAME).unlink()
    problems = check_student_copies(src, dst).problems
    assert len(problems) == 2 and all("not listed in .generated.json" in p for p in problems)
    (dst / MANIFEST_NAME).write_text("{")
    assert main(["--check", "--src", str(src), "--dst", str(dst)]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_a_new_generator_makes_every_copy_stale(folders, monkeypatch):
    src, dst = folders
    write_student_copies(src, dst)
    manifest = json.loads((dst / MANIFEST_NAME).read_text())
    manifest["copies"]["01_intro.ipynb"]["copy_sha256"] = "0" * 64  # what an older generator wrote
    (dst / MANIFEST_NAME).write_text(json.dumps(manifest))
    problems = check_student_copies(src, dst).problems
    assert len(problems) == 1 and "out of date for 01_intro.ipynb" in problems[0]


def test_empty_and_missing_source_folders(tmp_path, capsys):
    (tmp_path / "notebooks").mkdir()
    with pytest.raises(FileNotFoundError, match="no lecture notebooks"):
        check_student_copies(tmp_path / "notebooks")
    assert main(["--check", "--src", str(tmp_path / "notebooks")]) == 2
    assert "no lecture notebooks (NN_topic.ipynb) in" in capsys.readouterr().err
    assert main(["--check", "--src", str(tmp_path / "nowhere")]) == 2
    assert "no lecture notebook folder" in capsys.readouterr().err


def _make(target: str, root: Path) -> subprocess.CompletedProcess:
    """``make target`` in ``root``, with this environment's tools and without rebuilding ``.venv``."""
    return subprocess.run(
        ["make", "-o", "setup", target, f"BIN={Path(sys.executable).parent}"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=900,  # make execute runs every notebook: 56 s measured on a busy 2-core machine
    )


@pytest.mark.slow  # runs make in a copy of the repository: 40-60 s each on a busy 2-core machine
@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
@pytest.mark.parametrize("target", ["exercises", "execute"])
def test_make_targets_keep_a_students_work(tmp_path, target):
    root = tmp_path / "repo"
    root.mkdir()
    shutil.copy(REPO / "Makefile", root)
    src, dst = write_lecture_folder(root)
    for path in lecture_notebooks(src):  # executable by a fresh kernel
        nb = nbformat.read(path, as_version=4)
        nb.cells = [cell for cell in nb.cells if cell.cell_type != "code" or cell.source == "1 + 1"]
        nb.cells.append(new_markdown_cell("Presenter: say hi.", id="presenter"))
        nbformat.write(nb, path)
    first = _make(target, root)
    assert first.returncode == 0, first.stdout + first.stderr
    assert not any(c.id == "presenter" for c in nbformat.read(dst / "03_tiny.ipynb", as_version=4).cells)
    fill_in(dst / "03_tiny.ipynb", "my answer")
    shutil.copy(dst / "03_tiny.ipynb", dst / "03_tiny-Copy1.ipynb")
    mine = snapshot(dst)
    again = _make(target, root)
    assert again.returncode == 0, again.stdout + again.stderr
    assert snapshot(dst) == mine
    assert "kept" in again.stdout and "left alone" in again.stdout


def test_make_targets_never_force():
    makefile = (REPO / "Makefile").read_text()
    assert "flappy.exercises" in makefile and "--force" not in makefile


def test_the_repository_copies_are_in_sync():
    """Stale copies, missing ones, broken ones and leaks fail everywhere (in CI too); a filled-in copy never does.

    A copy a student filled in, committed or not, is their work: it is listed and left alone.
    """
    checked = check_student_copies(REPO / "notebooks")
    assert checked.problems == [], "\n".join(checked.problems)
