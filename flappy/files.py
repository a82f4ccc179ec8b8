"""Writing the files a person cares about the way a database does: whole, or not at all.

Every writer of the package (student copies, the manifest, the nbgrader course,
result files, figures, decks) goes through :func:`write_text` or
:func:`write_bytes`: the data goes into a temporary file beside the target, is
flushed to disk (``fsync``), then ``os.replace`` swaps it in, which is atomic on
POSIX and Windows. An interrupted write (Ctrl-C, a full disk, a crash) leaves
the old file as it was and no half-written one. :func:`write_together` writes
several files so that all of them land or none does.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

TEMP_PREFIX = ".tmp-"  # hidden by Jupyter's file browser and by `ls`
MIN_FREE_BYTES = 1 << 20  # a result file or a notebook is far smaller; less than this means a full disk


@contextlib.contextmanager
def _temporary_beside(path: Path) -> Iterator[Path]:
    """A fresh temporary file in ``path``'s folder (same file system, so ``os.replace`` is atomic)."""
    handle, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{path.name}.", dir=path.parent)
    os.close(handle)
    temp = Path(name)
    try:
        yield temp
    finally:
        with contextlib.suppress(FileNotFoundError):
            temp.unlink()


def _write_synced(temp: Path, data: bytes, like: Path) -> None:
    with open(temp, "wb") as file:
        file.write(data)
        file.flush()
        os.fsync(file.fileno())
    with contextlib.suppress(OSError):  # keep the mode of the file it replaces (mkstemp makes 0600)
        if like.exists():
            shutil.copymode(like, temp)
        else:
            os.chmod(temp, 0o666 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _sync_folder(folder: Path) -> None:
    """Make the rename itself durable (POSIX; a no-op where folders cannot be opened)."""
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_bytes(path: Path | str, data: bytes, *, unchanged: Callable[[], bool] | None = None) -> bool:
    """Write ``data`` to ``path`` atomically: a temporary file beside it, fsync, ``os.replace``.

    Args:
        path: the target; its folder must exist.
        data: the whole new content.
        unchanged: called right before the replace; if it returns False the
            target changed since the caller looked at it (a student's autosave):
            nothing is replaced and :func:`write_bytes` returns False.

    Returns:
        True if ``path`` now holds ``data``, False if ``unchanged`` said no.

    Raises:
        OSError: the folder is missing or read-only, the disk is full, ...; the
            target is then as it was.
    """
    path = Path(path)
    with _temporary_beside(path) as temp:
        _write_synced(temp, data, path)
        if unchanged is not None and not unchanged():
            return False
        os.replace(temp, path)
    _sync_folder(path.parent)
    return True


def write_text(path: Path | str, text: str, *, unchanged: Callable[[], bool] | None = None) -> bool:
    """:func:`write_bytes` of ``text`` in UTF-8, line ends as given (``\\n``)."""
    return write_bytes(path, text.encode("utf-8"), unchanged=unchanged)


def write_together(files: dict[Path, bytes]) -> None:
    """Write every file of ``files`` so that all land or none does.

    Each is first written in full to a temporary file beside its target; only
    when all are on disk are they swapped in, one ``os.replace`` each. If a
    replace fails (after every byte was written, so almost never), the files
    already replaced are put back as they were.
    """
    staged: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            handle, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{path.name}.", dir=path.parent)
            os.close(handle)
            staged.append((path, Path(name)))
            _write_synced(Path(name), data, path)
        replaced: list[tuple[Path, bytes | None]] = []  # (target, what it held before), to put back
        try:
            for path, temp in staged:
                before = path.read_bytes() if path.exists() else None
                os.replace(temp, path)
                replaced.append((path, before))
        except OSError:
            for path, before in replaced:
                with contextlib.suppress(OSError):
                    if before is None:
                        path.unlink()
                    else:
                        write_bytes(path, before)
            raise
    finally:
        for _, temp in staged:
            with contextlib.suppress(FileNotFoundError):
                temp.unlink()
    for folder in {path.parent for path in files}:
        _sync_folder(Path(folder))


def check_writable(folder: Path | str, what: str, min_free: int = MIN_FREE_BYTES) -> Path:
    """``folder``, created if need be, once a file could be written into it; else an OSError saying why.

    It creates and removes a small probe file (``os.access`` says yes to root on
    a read-only mount) and checks that at least ``min_free`` bytes are free.

    Args:
        folder: where files will be written.
        what: how the message names it (``--results-dir results``).
    """
    folder = Path(folder)
    if str(folder) == "":
        raise OSError(f"{what}: an empty path; name a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OSError(f"{what}: {folder} is a file, not a folder; name a folder") from None
    except OSError as error:
        raise OSError(f"{what}: cannot create {folder} ({error.strerror}); name a folder you can write") from None
    try:
        with _temporary_beside(folder / "probe") as temp:
            temp.write_bytes(b"probe")
    except OSError as error:
        raise OSError(f"{what}: cannot write into {folder} ({error.strerror}); name a folder you can write") from None
    free = shutil.disk_usage(folder).free
    if free < min_free:
        raise OSError(f"{what}: the disk holding {folder} is full ({free} bytes free); free some space first")
    return folder


_HINTS = {
    errno.EACCES: "you may not write there: make it writable or choose another folder",
    errno.EPERM: "you may not write there: make it writable or choose another folder",
    errno.EROFS: "the file system is read-only: choose another folder",
    errno.ENOSPC: "the disk is full: free some space and run again",
    errno.EDQUOT: "your disk quota is used up: free some space and run again",
    errno.EISDIR: "a folder is where a file should be: move it away",
    errno.ENOTDIR: "a file is where a folder should be: move it away",
    errno.EEXIST: "something is already there: move it away",
    errno.ENOENT: "it does not exist: check the path",
}


def describe(error: OSError) -> str:
    """An OSError as one line naming the path and what to do."""
    if error.filename is None:
        return str(error)
    hint = _HINTS.get(error.errno, "check the path and run again")
    return f"{Path(error.filename).as_posix()}: {error.strerror}; {hint}"


def run_tool(prog: str, main: Callable[[], int]) -> int:
    """Run a command line's ``main`` so that no failure ends in a traceback.

    An OSError becomes one line naming the path and what to do (exit 2),
    Ctrl-C one line (exit 130), anything else one line and exit 1 (set
    ``FLAPPY_TRACEBACK=1`` to see the traceback). Every write of the package
    is atomic, so an interrupted run leaves each file whole: as it was, or new.
    """
    try:
        return main()
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; every file is as it was or complete, none half written", file=sys.stderr)
        return 130
    except OSError as error:
        print(f"{prog}: error: {describe(error)}", file=sys.stderr)
        return 2
    except Exception as error:  # the last line of defence of a command line: one line, not a traceback
        if os.environ.get("FLAPPY_TRACEBACK"):
            raise
        print(f"{prog}: unexpected failure: {type(error).__name__}: {error} (a bug: please report it with the "
              "command you ran; FLAPPY_TRACEBACK=1 shows where)", file=sys.stderr)
        return 1
