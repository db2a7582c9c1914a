"""Atomic file writes: the content goes to a temporary name in the same folder, then is renamed.

A rename within one folder is atomic, so a reader sees the old file or the new one, never
half of one; a write that fails or is killed (KeyboardInterrupt included) removes its
temporary file and leaves any previous file untouched.

- :func:`target`: a temporary path, for libraries that write by path (OpenEXR, matplotlib);
- :func:`open_text`: a text file object, for ``json.dump`` and ``write``.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def target(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        yield tmp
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
