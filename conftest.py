"""Settings for the whole test run: the kernels nbval starts, and how pytest-xdist shares the work.

At the repository root rather than in notebooks/, so that the folder students
open in JupyterLab holds only the lessons.

The kernel inherits this process's environment, so what is set here holds
inside every notebook run by ``pytest`` (``make test``), and nowhere else.
"""

import os

import pytest

# nbval waits this long for a cell's outputs once the kernel has replied (nbval's own default is 5 s);
# a machine busy with other work can be slower than that without anything being wrong.
OUTPUT_TIMEOUT = 60

# The work units that take longest, started first so that no worker is left with one of them at the end:
# a test whose node id contains an earlier entry starts earlier (measured with --durations on this 2-core
# machine; the README's Speed section). Everything else follows in pytest's order.
LONGEST_FIRST = (
    "tests/test_slides_browser.py",  # one group (a module-scoped browser and server): about 120 s
    "test_every_control_of_the_committed_file_is_current",  # controls --check, seed 0 of every control: ~7 min
    "tests/test_figures.py::test_committed_figures_match_the_code",  # heads the trained-once group: about 60 s
    "notebooks/07_escaping_the_trap.ipynb",
    "test_run_all_on_an_untouched_student_copy_completes[07",
    "test_nbgrader_grades_blank_wrong_and_right_submissions[02",
    "test_nbgrader_grades_blank_wrong_and_right_submissions[05",
    "test_nbgrader_grades_blank_wrong_and_right_submissions[06",
    "test_nbgrader_grades_blank_wrong_and_right_submissions[07",
    "test_a_free_text_answer_is_graded_by_hand",
    "test_run_all_on_an_untouched_student_copy_completes[06",
    "notebooks/06_the_multimodality_trap.ipynb",
    "tests/test_flow.py",
    "tests/test_dagger.py",
    "tests/test_exercises_nbgrader.py",
    "tests/test_exercises_sync.py",
    "tests/test_lesson.py",
    "tests/test_student_copies_run.py",
    "tests/test_benchmarks.py",
    "notebooks/",
)


KERNEL_STARTS = 3  # nbval's kernel starts tried before one that dies at start-up is a failure


def _retrying_kernel_start(setup):
    """nbval's notebook setup, started again when its kernel died before answering ``kernel_info``.

    That is jupyter_client's port race (ports picked free, released, then bound by the kernel; another
    process can take one in between: jupyter/jupyter_client#487), not the notebook: no cell has run yet.
    tests/test_student_copies_run.py retries its own kernels the same way.
    """
    def start(self):
        for attempt in range(1, KERNEL_STARTS + 1):
            try:
                return setup(self)
            except RuntimeError as error:
                if "before replying to kernel_info" not in str(error) or attempt == KERNEL_STARTS:
                    raise
    return start


def pytest_configure(config):
    # One torch thread a process: the workers (one per core) and their kernels would otherwise each start a
    # thread per core and spin against each other. fb.train and fb.evaluate use one thread anyway.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    # A progress bar writes to stderr, which nbval would compare; turn it off.
    os.environ.setdefault("TQDM_DISABLE", "1")
    # Plots render through the inline backend as PNG, which nbval does not compare.
    os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    try:
        from nbval.plugin import IPyNbFile
    except ImportError:  # the package alone, without the dev tools
        return
    if not getattr(IPyNbFile.setup, "retries_kernel_start", False):
        IPyNbFile.setup = _retrying_kernel_start(IPyNbFile.setup)
        IPyNbFile.setup.retries_kernel_start = True


def _shares_state_within_its_file(item: pytest.Item) -> bool:
    """A notebook's cells run in order in one kernel; a test on a module-scoped fixture shares it with its file."""
    if item.path.suffix == ".ipynb":
        return True
    fixtures = getattr(item, "_fixtureinfo", None)
    defs = fixtures.name2fixturedefs.values() if fixtures is not None else ()
    return any(d[-1].scope in ("module", "class", "package") for d in defs if d)


def _rank(item: pytest.Item) -> int:
    return next((i for i, key in enumerate(LONGEST_FIRST) if key in item.nodeid), len(LONGEST_FIRST))


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Under ``--dist loadgroup``: one xdist group per file whose tests share state, the longest files first.

    A test that shares nothing with its file (only function- or session-scoped
    fixtures) stays a unit of its own, so a file of independent slow tests
    (one notebook run each) spreads over the workers. A test that names its
    group (``@pytest.mark.xdist_group(TRAINED_ONCE)``, tests/trained_once.py)
    keeps it.
    """
    items.sort(key=_rank)  # stable: within a rank, pytest's order
    for item in items:
        if item.path.suffix == ".ipynb" and hasattr(item, "output_timeout"):
            item.output_timeout = OUTPUT_TIMEOUT
        if _shares_state_within_its_file(item) and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.path.relative_to(config.rootpath).as_posix()))
