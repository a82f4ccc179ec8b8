"""The lecturer tools write only inside their own folder: never SRC, never through a symlink, never the other's."""

from __future__ import annotations

import json
import os
import shutil

import nbformat
import pytest
from exercise_notebooks import write_lecture_folder

from flappy.exercises.__main__ import main
from flappy.exercises.manifest import BACKUP_FOLDER, MANIFEST_NAME


@pytest.fixture
def folders(tmp_path):
    return write_lecture_folder(tmp_path)


def tree(folder):
    """Every file and link under ``folder`` (links not followed), with its bytes or where it points."""
    found = {}
    for root, dirs, names in os.walk(folder):
        for name in dirs + names:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder)
            if os.path.islink(path):
                found[rel] = "-> " + os.readlink(path)
            elif os.path.isfile(path):
                with open(path, "rb") as handle:
                    found[rel] = handle.read()
    return found


def refused(capsys, argv, *words):
    """Run the tool; it must exit 2 with one line on stderr that holds ``words``; return that line."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for word in words:
        assert word in err, err
    return err


def fill_in(copy):
    nb = nbformat.read(copy, as_version=4)
    nb.cells[1].source += "\n# my own notes"
    nbformat.write(nb, copy)


@pytest.mark.parametrize("inside", ["exercises", "exercises/course", "other/course"])
def test_a_course_anywhere_under_src_is_refused(folders, capsys, inside):
    src, dst = folders
    assert main(["--src", str(src)]) == 0
    fill_in(dst / "03_tiny.ipynb")
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--nbgrader", str(src / inside)], "--nbgrader", "lecture folder", "outside")
    assert tree(src.parent) == before


def test_a_manifest_name_that_climbs_out_is_refused(folders, capsys):
    src, _ = folders
    course = src.parent / "course"
    assert main(["--src", str(src), "--nbgrader", str(course)]) == 0
    victim = src.parent / "victim.txt"
    victim.write_text("keep me")
    manifest = json.loads((course / MANIFEST_NAME).read_text())
    manifest["copies"]["../victim.txt"] = {"copy_sha256": "0" * 64, "source_sha256": ""}
    (course / MANIFEST_NAME).write_text(json.dumps(manifest))
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--nbgrader", str(course), "--force"], "'../victim.txt'", "..")
    assert victim.read_text() == "keep me" and tree(src.parent) == before


@pytest.mark.parametrize("name", ["/etc/passwd", "../01_intro.ipynb", "sub/../../x.ipynb", "a\\..\\b.ipynb"])
def test_a_student_manifest_name_must_be_a_plain_name(folders, capsys, name):
    src, dst = folders
    assert main(["--src", str(src)]) == 0
    manifest = json.loads((dst / MANIFEST_NAME).read_text())
    manifest["copies"][name] = {"copy_sha256": "0" * 64, "source_sha256": ""}
    (dst / MANIFEST_NAME).write_text(json.dumps(manifest))
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--force"], MANIFEST_NAME, repr(name))
    refused(capsys, ["--src", str(src), "--check"], MANIFEST_NAME, repr(name))
    assert tree(src.parent) == before


def test_an_assignment_folder_linked_to_the_lectures_is_refused(folders, capsys):
    src, _ = folders
    course = src.parent / "course"
    (course / "source").mkdir(parents=True)
    (course / "source" / "03_tiny").symlink_to(src, target_is_directory=True)
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--nbgrader", str(course), "--force"], "symlink", "source/03_tiny")
    assert tree(src.parent) == before


@pytest.mark.parametrize("tool", ["copies", "course"])
def test_a_backup_folder_linked_elsewhere_is_refused(folders, capsys, tool):
    src, dst = folders
    course = src.parent / "course"
    argv = ["--src", str(src)] + (["--nbgrader", str(course)] if tool == "course" else [])
    assert main(argv) == 0
    folder = course if tool == "course" else dst
    edited = folder / ("source/03_tiny/03_tiny.ipynb" if tool == "course" else "03_tiny.ipynb")
    fill_in(edited)
    (folder / BACKUP_FOLDER).symlink_to(src, target_is_directory=True)
    lecture = (src / "03_tiny.ipynb").read_bytes()
    (src / "03_tiny.ipynb").write_bytes(lecture.replace(b"What you will learn.", b"What you learn."))
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, [*argv, "--force"], "symlink", BACKUP_FOLDER)
    assert tree(src.parent) == before


def test_a_copy_linked_to_a_file_elsewhere_is_refused(folders, capsys):
    src, dst = folders
    assert main(["--src", str(src)]) == 0
    elsewhere = src.parent / "mine.ipynb"
    shutil.move(dst / "03_tiny.ipynb", elsewhere)
    (dst / "03_tiny.ipynb").symlink_to(elsewhere)
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--force"], "symlink", "03_tiny.ipynb")
    assert tree(src.parent) == before


def test_the_copies_are_no_lectures(folders, capsys):
    src, dst = folders
    assert main(["--src", str(src)]) == 0
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(dst)], "--src", "student copies", MANIFEST_NAME)
    refused(capsys, ["--src", str(dst), "--nbgrader", str(src.parent / "course")], "--src", "student copies")
    assert tree(src.parent) == before


def test_each_tool_reads_only_its_own_manifest(folders, capsys):
    src, dst = folders
    course, copies = src.parent / "course", src.parent / "copies"
    assert main(["--src", str(src), "--nbgrader", str(course)]) == 0
    assert main(["--src", str(src), "--dst", str(copies)]) == 0
    capsys.readouterr()
    assert json.loads((course / MANIFEST_NAME).read_text())["kind"] == "nbgrader course"
    assert json.loads((copies / MANIFEST_NAME).read_text())["kind"] == "student copies"
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--dst", str(course)], "nbgrader course", "student copies")
    refused(capsys, ["--src", str(src), "--dst", str(course), "--check"], "nbgrader course")
    refused(capsys, ["--src", str(src), "--nbgrader", str(copies)], "student copies", "nbgrader course")
    assert tree(src.parent) == before


def test_an_untagged_manifest_is_told_by_its_names(folders, capsys):
    src, dst = folders
    copies = src.parent / "copies"
    assert main(["--src", str(src), "--dst", str(copies)]) == 0
    manifest = json.loads((copies / MANIFEST_NAME).read_text())
    del manifest["kind"]  # as written before manifests were tagged
    (copies / MANIFEST_NAME).write_text(json.dumps(manifest))
    capsys.readouterr()
    before = tree(src.parent)
    refused(capsys, ["--src", str(src), "--nbgrader", str(copies)], "student copies")
    assert tree(src.parent) == before
    assert main(["--src", str(src), "--dst", str(copies), "--check"]) == 0


def test_a_notebook_not_named_like_a_lecture_is_reported(folders, capsys):
    src, _ = folders
    shutil.copy(src / "03_tiny.ipynb", src / "08-new-topic.ipynb")
    assert main(["--src", str(src)]) == 1
    err = capsys.readouterr().err
    assert "08-new-topic.ipynb" in err and "NN_topic.ipynb" in err and "no student copy" in err
    assert main(["--src", str(src), "--check"]) == 1
    assert "08-new-topic.ipynb" in capsys.readouterr().err


def test_two_lectures_with_one_number_are_reported(folders, capsys):
    src, _ = folders
    shutil.copy(src / "03_tiny.ipynb", src / "03_again.ipynb")
    assert main(["--src", str(src)]) == 1
    err = capsys.readouterr().err
    assert "03_again.ipynb" in err and "03_tiny.ipynb" in err and "number 3" in err
    assert main(["--src", str(src), "--check"]) == 1
    assert "number 3" in capsys.readouterr().err
