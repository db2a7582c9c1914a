"""Small helpers every part of ``compare`` shares: JSON output and output paths checked up front.

- :func:`json_safe`: a copy of results that :func:`json.dumps` writes as strict JSON.
- :func:`check_output_dir`, :func:`check_output_file`: prove that a folder or a file can
  be written — with the same temporary name :mod:`local_shading.atomic` will use — before any
  render starts, so that a bad ``--out`` costs a second, not a run.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from local_shading.errors import InputError

__all__ = ["check_output_dir", "check_output_file", "json_safe", "PROBE_PREFIX"]

PROBE_PREFIX = ".write-test."


def json_safe(obj):
    """A JSON-safe copy: ±inf and NaN become the strings "inf", "-inf", "nan"; numpy scalars
    plain numbers; dataclasses (result rows) their fields as dicts.

    Examples
    --------
    >>> json_safe({"psnr": float("inf"), "rows": (np.float32(0.5),)})
    {'psnr': 'inf', 'rows': [0.5]}
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        as_dict = getattr(obj, "as_dict", None)
        return json_safe(as_dict() if as_dict else dataclasses.asdict(obj))
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else str(value)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def _failure(exc: OSError) -> str:
    return exc.strerror or str(exc)


def check_output_dir(out_dir) -> Path:
    """Create ``out_dir`` if needed and prove it writable, before any render starts.

    Returns the folder as a :class:`~pathlib.Path`; an unwritable or impossible folder
    (a file in its path, no permission, an empty name) is an :class:`InputError`."""
    if str(out_dir).strip() == "":
        raise InputError("output folder: an empty name (an unset variable?)")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=PROBE_PREFIX)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot write to output folder {out}: {_failure(exc)}") from None
    return out


def check_output_file(path, what: str = "output", suffixes: tuple = ()) -> Path:
    """Prove that the file ``path`` can be written atomically, before any work starts.

    Refused with one line: a name without one of ``suffixes`` (when given), a path that
    is a folder, a folder that cannot be created or written, and a name too long once
    :mod:`local_shading.atomic`'s temporary prefix and suffix are added. Nothing is left behind
    except the folders that had to be created for it."""
    if str(path).strip() == "":
        raise InputError(f"{what}: an empty file name (an unset variable?)")
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(f"{what} must name a {' or '.join(suffixes)} file, got '{path}'")
    if path.is_dir():
        raise InputError(f"{what} {path} is a folder; name a file inside it")
    folder = path.parent if str(path.parent) else Path(".")
    check_output_dir(folder)
    try:
        # the temporary name local_shading.atomic.target writes first, with the same length
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=path.suffix)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot write {what} {path}: {_failure(exc)}") from None
    return path
