"""One writer per output folder: a sweep, a research report, an explorer's saves.

Two lightgap processes writing one folder would interleave their rows and rewrite each other's
tables (a sweep run twice into one ``--out`` lost up to 32 of 32 rows). :func:`hold` takes an
exclusive ``flock`` on ``DIR/.lightgap.lock`` for as long as the work lasts; a second process
asking for the same folder is refused at once with one line naming the running one (its pid
and command), before it writes anything. The kernel drops the lock when the holder exits, even
by SIGKILL, so a crashed run never leaves the folder locked. A finished run removes the lock file
(still holding the lock, so no one can take a lock on a file about to vanish); a run that finds
its locked file is no longer the one at that path opens it again.

A save that writes a new folder each time (the explorer's "Save this view") takes no lock but
:func:`new_folder`: its own folder, made by ``os.mkdir`` (which fails when the name exists), so
two saves — of one explorer or of two — never write into one folder, and none is overwritten.

Examples
--------
>>> import tempfile
>>> folder = tempfile.mkdtemp()
>>> with hold(folder, "a sweep"):
...     try:
...         with hold(folder, "another sweep"):
...             pass
...     except InputError as exc:
...         print(str(exc).split(":")[0])
another sweep
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
from pathlib import Path

from local_shading.errors import InputError

__all__ = ["LOCK_NAME", "MAX_SIBLINGS", "hold", "new_folder"]

LOCK_NAME = ".lightgap.lock"
MAX_SIBLINGS = 1000          # saves sharing one stem (STEM, STEM-2, ...) before new_folder gives up


def _holder(handle) -> str:
    handle.seek(0)
    text = " ".join(handle.read(400).split())[:200]           # one line, whatever the file holds
    return text or "another lightgap process"


def _locked(path: Path, what: str, folder: Path):
    """An open handle on ``path`` with the exclusive lock, the very file at ``path`` (not one a
    finishing holder just removed)."""
    for _ in range(8):
        try:
            handle = open(path, "a+", encoding="utf-8", errors="replace")
        except OSError as exc:
            raise InputError(f"{what}: cannot lock {folder} ({exc.strerror or exc})") from None
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(handle)
            handle.close()
            raise InputError(f"{what}: {folder} is being written by {holder}; "
                             "wait for it to finish or choose another --out") from None
        try:
            if os.stat(path).st_ino == os.fstat(handle.fileno()).st_ino:
                return handle
        except FileNotFoundError:
            pass
        handle.close()               # the holder removed it as we opened it: try the new one
    raise InputError(f"{what}: cannot lock {folder}: its lock file keeps changing")


@contextlib.contextmanager
def hold(folder, what: str):
    """Hold ``folder`` (created if missing) for ``what`` (e.g. ``"sweep"``); InputError if another process holds it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_NAME
    handle = _locked(path, what, folder)
    with handle:
        try:
            handle.seek(0)
            handle.truncate()
            handle.write(f"pid {os.getpid()} ({' '.join(' '.join(sys.argv[:6]).split())[:200]})\n")
            handle.flush()
            yield folder
        finally:
            with contextlib.suppress(OSError):
                os.unlink(path)
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def new_folder(root, stem: str) -> Path:
    """A new, empty folder ``root/stem`` (or ``stem-2``, ``stem-3``, ... when that name is taken),
    created atomically by ``os.mkdir``: no other caller, in any process, gets the same one."""
    root = Path(root)
    for n in range(1, MAX_SIBLINGS + 1):
        path = root / (stem if n == 1 else f"{stem}-{n}")
        try:
            os.mkdir(path)
            return path
        except FileExistsError:
            continue
        except OSError as exc:
            raise InputError(f"cannot write to output folder {path}: {exc.strerror or exc}") from None
    raise InputError(f"cannot write to output folder {root}: {MAX_SIBLINGS} folders named {stem}* exist")
