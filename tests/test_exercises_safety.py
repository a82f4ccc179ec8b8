"""flappy.exercises never loses work nor ends in a traceback: the lecture folder, races, broken files, OS errors."""

from __future__ import annotations

import json
import os

import nbformat
import pytest
from exercise_notebooks import write_lecture_folder

from flappy import files
from flappy.exercises.__main__ import main
from flappy.exercises.manifest import BACKUP_FOLDER, MANIFEST_NAME
from flappy.exercises.nbgrader_course import update_course, write_course
from flappy.exercises.sync import check_student_copies, write_student_copies


@pytest.fixture
def folders(tmp_path):
    return write_lecture_folder(tmp_path)


def snapshot(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def one_error_line(capsys, *words: str) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for word in words:
        assert word in err, err
    return err


@pytest.mark.parametrize("where", ["src", "parent", "inside"])
def test_the_lecture_folder_is_never_written(folders, capsys, where):
    src, _ = folders
    dst = {"src": src, "parent": src.parent, "inside": src / "other"}[where]
    lectures = snapshot(src)
    assert main(["--src", str(src), "--dst", str(dst), "--force"]) == 2
    one_error_line(capsys, "--dst", "lecture folder")
    assert snapshot(src) == lectures
    with pytest.raises(ValueError, match="--dst"):
        write_student_copies(src, dst, force=True)


def test_a_save_between_the_check_and_the_write_is_kept(folders, monkeypatch):
    src, dst = folders
    write_student_copies(src, dst)
    change_lecture = nbformat.read(src / "03_tiny.ipynb", as_version=4)
    change_lecture.cells[0].source += "\nNew."
    nbformat.write(change_lecture, src / "03_tiny.ipynb")
    target, real = dst / "03_tiny.ipynb", files._write_synced

    student_save = target.read_bytes().replace(b"tiny-1", b"tiny-1-saved")

    def autosave_meanwhile(temp, data, like):
        real(temp, data, like)
        if like == target:
            target.write_bytes(student_save)  # Jupyter's autosave, between the tool's hash and its replace

    monkeypatch.setattr(files, "_write_synced", autosave_meanwhile)
    done = write_student_copies(src, dst)
    assert done.saved_meanwhile == [target] and target not in done.written
    assert target.read_bytes() == student_save
    assert not list(dst.glob(".tmp-*")), "no temporary file is left behind"


def test_a_half_written_copy_is_reported_never_kept_silently(folders, capsys):
    src, dst = folders
    write_student_copies(src, dst)
    target = dst / "03_tiny.ipynb"
    target.write_bytes(target.read_bytes()[:200])  # a write cut off half way
    assert main(["--src", str(src), "--dst", str(dst)]) == 1
    captured = capsys.readouterr()
    assert "cannot be opened" in captured.err and "03_tiny.ipynb" in captured.err and "--force" in captured.err
    assert main(["--check", "--src", str(src), "--dst", str(dst)]) == 1
    assert "03_tiny.ipynb: cannot be opened" in capsys.readouterr().err
    broken = target.read_bytes()
    assert main(["--force", "--src", str(src), "--dst", str(dst)]) == 0
    assert [p.read_bytes() for p in (dst / BACKUP_FOLDER).glob("*/03_tiny.ipynb")] == [broken]
    nbformat.read(target, as_version=4)


def test_the_manifest_and_copies_are_written_atomically(folders, monkeypatch):
    src, dst = folders
    write_student_copies(src, dst)
    before = snapshot(dst)
    nb = nbformat.read(src / "03_tiny.ipynb", as_version=4)
    nb.cells[0].source += "\nNew."
    nbformat.write(nb, src / "03_tiny.ipynb")

    def disk_full(*args):
        raise OSError(28, "No space left on device", str(args[0]))

    monkeypatch.setattr(files.os, "replace", disk_full)
    with pytest.raises(OSError):
        write_student_copies(src, dst)
    assert snapshot(dst) == before and not list(dst.glob(".tmp-*"))


def append_to_cell(path, index: int, text: str) -> None:
    nb = nbformat.read(path, as_version=4)
    nb.cells[index].source += text
    nbformat.write(nb, path)


def test_an_unwritable_folder_is_one_line_naming_the_path(folders, capsys, monkeypatch):
    src, dst = folders
    write_student_copies(src, dst)
    append_to_cell(src / "03_tiny.ipynb", 0, "\nNew.")  # the lecture changed: its copy must be rewritten
    monkeypatch.setattr(files.tempfile, "mkstemp",
                        lambda prefix, dir: (_ for _ in ()).throw(PermissionError(13, "Permission denied", dir)))
    assert main(["--src", str(src), "--dst", str(dst)]) == 2
    one_error_line(capsys, dst.as_posix(), "Permission denied", "writable")


@pytest.mark.parametrize("case", ["dst is a file", "backup is a file", "manifest is a folder", "nbgrader is a file"])
def test_os_errors_are_one_line_and_exit_2(folders, capsys, case):
    src, dst = folders
    write_student_copies(src, dst)
    append_to_cell(dst / "03_tiny.ipynb", 1, "\n# mine")  # the student's edit: only --force replaces it
    argv = ["--src", str(src), "--dst", str(dst), "--force"]
    if case == "dst is a file":
        other = src.parent / "copies"
        other.write_text("a file")
        argv = ["--src", str(src), "--dst", str(other)]
        shown = other.as_posix()
    elif case == "backup is a file":
        (dst / BACKUP_FOLDER).write_text("a file")
        shown = BACKUP_FOLDER
    elif case == "manifest is a folder":
        (dst / MANIFEST_NAME).unlink()
        (dst / MANIFEST_NAME).mkdir()
        shown = MANIFEST_NAME
    else:
        course = src.parent / "course"
        course.write_text("a file")
        argv = ["--src", str(src), "--nbgrader", str(course)]
        shown = course.as_posix()
    mine = (dst / "03_tiny.ipynb").read_bytes()
    assert main(argv) == 2
    one_error_line(capsys, shown)
    assert (dst / "03_tiny.ipynb").read_bytes() == mine, "nothing is replaced without its backup"


def test_a_folder_named_like_a_notebook(folders, capsys):
    src, dst = folders
    (src / "09_folder.ipynb").mkdir()  # in the lectures: no lecture
    dst.mkdir(parents=True)
    (dst / "01_intro.ipynb").mkdir()  # where a copy goes: reported, the rest written
    assert main(["--src", str(src), "--dst", str(dst)]) == 1
    captured = capsys.readouterr()
    assert "01_intro.ipynb is a folder" in captured.err and "09_folder" not in captured.out + captured.err
    assert (dst / "03_tiny.ipynb").is_file()


def test_a_non_utf8_notebook_is_named(folders, capsys):
    src, dst = folders
    (src / "01_intro.ipynb").write_bytes(b'{"cells": ["\xff"]}')
    assert main(["--src", str(src), "--dst", str(dst)]) == 2
    one_error_line(capsys, "01_intro.ipynb", "not UTF-8")


@pytest.mark.parametrize("argv, words", [
    (["--dst", ""], "--dst: must name a path"),
    (["--src", ""], "--src: must name a path"),
    (["--nbgrader", ""], "--nbgrader: must name a path"),
    (["--nbgrader", "course", "--check"], "--check is about the student copies"),
    (["--nbgrader", "course", "--dst", "x"], "--dst is about the student copies"),
    (["--strict"], "add --check"),
])
def test_bad_arguments_exit_2_before_writing(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2 and words in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_is_one_line_and_exit_130(folders, capsys, monkeypatch):
    src, dst = folders

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("flappy.exercises.__main__.write_student_copies", interrupted)
    assert main(["--src", str(src), "--dst", str(dst)]) == 130
    one_error_line(capsys, "interrupted")


def test_the_course_keeps_a_lecturers_edits_and_backs_them_up_with_force(folders, tmp_path, capsys):
    src, _ = folders
    course = tmp_path / "course"
    (source,) = write_course(src, course)
    nb = json.loads(source.read_text())
    nb["cells"][0]["source"] = "# Tiny, as I teach it"
    edited = json.dumps(nb, indent=1) + "\n"
    source.write_text(edited)
    lecture = nbformat.read(src / "03_tiny.ipynb", as_version=4)
    lecture.cells[0].source += "\nNew."
    nbformat.write(lecture, src / "03_tiny.ipynb")

    assert main(["--src", str(src), "--nbgrader", str(course)]) == 0
    assert source.read_text() == edited and "kept" in capsys.readouterr().out
    assert main(["--src", str(src), "--nbgrader", str(course), "--force"]) == 0
    assert "New." in source.read_text()
    assert [p.read_text() for p in (course / BACKUP_FOLDER).glob("*/03_tiny.ipynb")] == [edited]

    again = update_course(src, course)
    assert again.written == again.kept == again.backups == []


def test_a_removed_lectures_assignment_leaves_the_course(folders, tmp_path):
    src, _ = folders
    (src / "05_gone.ipynb").write_bytes((src / "03_tiny.ipynb").read_bytes())
    course = tmp_path / "course"
    assert [p.parent.name for p in write_course(src, course)] == ["03_tiny", "05_gone"]
    (src / "05_gone.ipynb").unlink()
    done = update_course(src, course)
    assert done.removed == [course / "source/05_gone/05_gone.ipynb"]
    assert not (course / "source" / "05_gone").exists()
    assert "05_gone" not in (course / "nbgrader_config.py").read_text()


def test_a_copy_the_check_cannot_open_fails_it(folders):
    src, dst = folders
    write_student_copies(src, dst)
    (dst / "01_intro.ipynb").write_text("{")
    problems = check_student_copies(src, dst).problems
    assert len(problems) == 1 and "01_intro.ipynb: cannot be opened" in problems[0]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_one_line(folders, capsys):
    src, dst = folders
    dst.mkdir(parents=True)
    dst.chmod(0o555)
    try:
        assert main(["--src", str(src), "--dst", str(dst)]) == 2
        one_error_line(capsys, dst.as_posix())
    finally:
        dst.chmod(0o755)
