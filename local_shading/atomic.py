"""Atomic file writes: the content goes to a temporary name in the same folder, then is renamed.

A rename within one folder is atomic, so a reader sees the old file or the new one, never
half of one; a write that fails or is killed (KeyboardInterrupt included) removes its
temporary file and leaves any previous file untouched. The new file gets the mode an
ordinary ``open()`` would give it (0o666 less the umask), not ``mkstemp``'s private 0o600.

- :func:`target`: a temporary path, for libraries that write by path (OpenEXR, matplotlib);
- :func:`open_text`: a text file object, for ``json.dump`` and ``write``.

It lives in ``local_shading`` because the backend writes its probe verdicts with it; the comparison
engine imports it from here too (its one home).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
import threading
from pathlib import Path

from .errors import InputError

__all__ = ["current_umask", "open_text", "target", "temp_name", "TEMP_PREFIX"]

TEMP_PREFIX = "."          # temporaries are hidden files: ``.<name>.<random><suffix>``
_umask_lock = threading.Lock()


def current_umask() -> int:
    """The process's umask, read without changing it where Linux allows (``/proc/self/status``).

    Elsewhere it is read by setting and restoring it under a lock (``os.umask`` has no
    read-only form)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            m = re.search(r"^Umask:\s*([0-7]+)$", f.read(), re.M)
        if m:
            return int(m.group(1), 8)
    except OSError:
        pass
    with _umask_lock:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def temp_name(path) -> tuple[str, str]:
    """The (prefix, suffix) of :func:`target`'s temporary files for ``path``."""
    path = Path(path)
    return f"{TEMP_PREFIX}{path.name}.", path.suffix


def _cannot_write(path: Path, exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return f"{path}: the file name is too long (with the temporary suffix of an atomic write)"
    return f"cannot write {path}: {exc.strerror or exc}"


@contextlib.contextmanager
def target(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    A folder that cannot be made or written, or a name too long, is an :class:`InputError`
    before anything is written."""
    path = Path(path)
    prefix, suffix = temp_name(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=suffix)
    except OSError as exc:
        raise InputError(_cannot_write(path, exc)) from None
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def open_text(path, encoding: str = "utf-8"):
    """Yield a text file open for writing; on success it replaces ``path``."""
    with target(path) as tmp, open(tmp, "w", encoding=encoding) as f:
        yield f
