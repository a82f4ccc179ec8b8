"""What grading one submission costs: real nbgrader autogrades one right submission per assignment.

    python benchmarks/bench_grading.py            # every assignment
    python benchmarks/bench_grading.py 02_imitation_and_the_expert
    python benchmarks/bench_grading.py --keep DIR  # keep the course, autograded/ included, in DIR

Builds the course in a temporary folder (``write_course``), releases each
assignment with ``nbgrader generate_assignment``, submits the lecture's own
answers typed into the released notebook as one student, and times
``nbgrader autograde`` on it. Prints seconds and points per assignment, and what
a course of 300 students costs on this machine, one submission after another.
Run it in the environment of ``make setup`` (nbgrader comes with the dev extras).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat

from flappy.exercises.nbgrader_course import COURSE_ID, write_course

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
STUDENTS = 300


def nbgrader(course: Path, *args: str) -> None:
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
    done = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=course, capture_output=True, text=True,
                          env=dict(os.environ, PATH=path))
    if done.returncode != 0:
        raise SystemExit(f"nbgrader {' '.join(args)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")


def answered(release: nbformat.NotebookNode, source: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """The released notebook with every answer typed in as the lecture notebook has it."""
    answers = {c.metadata["nbgrader"]["grade_id"]: c.source for c in source.cells
               if c.metadata.get("nbgrader", {}).get("solution")}
    for cell in release.cells:
        if cell.metadata.get("nbgrader", {}).get("solution"):
            cell.source = answers[cell.metadata["nbgrader"]["grade_id"]]
    return release


def main(only: list[str], keep: Path | None = None) -> None:
    from nbgrader.api import Gradebook

    with tempfile.TemporaryDirectory() as folder:
        course = Path(folder) if keep is None else keep
        course.mkdir(parents=True, exist_ok=True)
        sources = [s for s in write_course(NOTEBOOKS, course) if not only or s.parent.name in only]
        print(f"{'assignment':30} {'autograde':>10} {'points':>8}")
        total = 0.0
        for source in sources:
            name = source.parent.name
            nbgrader(course, "generate_assignment", name)
            release = nbformat.read(course / "release" / name / source.name, as_version=4)
            submitted = course / "submitted" / "student" / name
            submitted.mkdir(parents=True)
            nbformat.write(answered(release, nbformat.read(source, as_version=4)), submitted / source.name)
            started = time.perf_counter()
            nbgrader(course, "autograde", name)
            seconds = time.perf_counter() - started
            total += seconds
            with Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id=COURSE_ID) as gb:
                submission = gb.find_submission(name, "student")
                points = f"{submission.code_score:g}/{gb.find_assignment(name).max_code_score:g}"
            print(f"{name:30} {seconds:8.1f} s {points:>8}", flush=True)
        hours = total * STUDENTS / 3600
        errors = [f"{path.parent.name}: {output['ename']}" for path in sorted(course.glob("autograded/*/*/*.ipynb"))
                  for cell in nbformat.read(path, as_version=4).cells if cell.cell_type == "code"
                  for output in cell.outputs if output.get("output_type") == "error"]
        print(f"lecture cells that raised under grading: {', '.join(errors) or 'none'}")
        print(f"{'one student, every assignment':30} {total:8.1f} s")
        print(f"{STUDENTS} students: {STUDENTS} x {total:.0f} s = {total * STUDENTS:,.0f} s = {hours:.1f} h of "
              f"autograde, one submission after another on this machine ({os.cpu_count()} cores)")


if __name__ == "__main__":
    args = sys.argv[1:]
    kept = Path(args.pop(args.index("--keep") + 1)).resolve() if "--keep" in args else None
    main([a for a in args if a != "--keep"], kept)
