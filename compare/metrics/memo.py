"""Metric values and maps remembered on disk, keyed by everything they are a function of.

A metric is a pure function of its two images, its mask, its options and the code that computes
it. Inside :func:`remembering` (``lightgap compare`` opens it on the render store's ``metrics/``
folder), :func:`evaluate` keys each evaluation by a BLAKE2b digest of

- the pixels, shape and type of the reference, the test and the mask,
- the metric's name, its options (numbers by ``repr``, arrays by their pixels) and whether its map
  is asked for,
- the code: the bytes of every module of ``compare/metrics`` and ``compare/image``, numpy's version
  and the installed flip-evaluator, scikit-image, colour-science and scipy (path, size and time of
  each one's top module: :func:`_library_stamp`),

and reads the value (and the map, FLIP's) back instead of computing it: a second comparison of renders
the store already holds computes no FLIP, imports no scikit-image. A hit returns exactly what was
stored, so the tables and files of a warm run are those of a cold one. An entry that cannot be read
(torn, foreign) is a miss and is written again; a folder that cannot be written only loses the memo.

The files a comparison writes (images, error maps) are remembered the same way by :func:`drawn`:
keyed by the writer, the file names and the inputs' digests, the record holds the SHA-256 of each
file written; when every file is still there with those bytes, it is not drawn again (PNG encoding
and the maps' colour scales were most of a warm run's cost). A file changed or removed is drawn again.

Layout: ``FOLDER/ab/<key>.json`` (``value``, exact as JSON writes a float's repr; ``reason`` for
:class:`Undefined`; ``map``: its size, or why there is none) with ``FOLDER/ab/<key>.npy`` (the map),
and ``FOLDER/ab/<key>.json`` records of :func:`drawn`, each written atomically, the JSON last;
:class:`compare.engine.store.Store` clears them with its renders.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import importlib.util
import json
import os
from pathlib import Path

import numpy as np

from local_shading import atomic

from ..image import display
from .registry import Undefined
from .shared import _derived

__all__ = ["code_digest", "digest", "drawn", "evaluate", "remembering"]

_FOLDER: contextvars.ContextVar = contextvars.ContextVar("metric_memo_folder", default=None)
_LIBRARIES = ("flip_evaluator", "skimage", "colour", "scipy")      # the metrics' libraries, as modules
_CODE: list[str] = []                 # code_digest(), once per process


@contextlib.contextmanager
def remembering(folder):
    """While open, :func:`evaluate` reads and writes metric results under ``folder`` (None: not at all)."""
    token = _FOLDER.set(Path(folder) if folder is not None else None)
    try:
        yield
    finally:
        _FOLDER.reset(token)


def _library_stamp(module: str) -> str:
    """An installed library, identified without importing it or reading its metadata (importlib.metadata
    takes ~10 ms a package): its top module's path, size and modification time (an upgrade rewrites it)."""
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin:
        return f"{module}=absent"
    stat = os.stat(spec.origin)
    return f"{module}={spec.origin}:{stat.st_size}:{stat.st_mtime_ns}"


def code_digest() -> str:
    """A digest of the code a metric's result depends on (see the module doc)."""
    if not _CODE:
        h = hashlib.blake2b(b"lightgap metric memo 2", digest_size=32)
        here = Path(__file__).resolve().parent
        for path in sorted([*here.glob("*.py"), *(here.parent / "image").glob("*.py")]):
            h.update(path.name.encode() + b"\0" + path.read_bytes())
        h.update(np.__version__.encode())
        for module in _LIBRARIES:
            h.update(_library_stamp(module).encode())
        _CODE.append(h.hexdigest())
    return _CODE[0]


def _pixels(image: np.ndarray) -> str:
    array = np.ascontiguousarray(image)
    return hashlib.blake2b(f"{array.dtype.str}{array.shape}".encode() + array.tobytes(), digest_size=32).hexdigest()


def digest(value) -> str:
    """A canonical text of an option or image; raises TypeError for a value it cannot key."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return f"{type(value).__name__}:{value!r}"
    if isinstance(value, np.ndarray):
        return "array:" + _derived("memo-digest", value, _pixels)     # once per image inside sharing()
    if isinstance(value, (tuple, list)):                                 # FlipExposures is a tuple
        return f"{type(value).__name__}(" + ",".join(digest(v) for v in value) + ")"
    raise TypeError(f"no canonical key for {type(value).__name__}")


def _key(metric, reference, test, mask, options: dict, with_map: bool) -> str:
    parts = [code_digest(), metric.name, repr(with_map), digest(reference), digest(test), digest(mask)]
    parts += [f"{name}={digest(options[name])}" for name in sorted(options)]
    return hashlib.blake2b("\n".join(parts).encode(), digest_size=32).hexdigest()


def _read(path: Path, with_map: bool):
    entry = json.loads(path.read_text(encoding="utf-8"))
    value = Undefined(entry["reason"]) if entry["reason"] else float(entry["value"])
    if not with_map:
        return value
    drawn = entry["map"]
    if "reason" in drawn:
        return value, Undefined(drawn["reason"])
    array = path.with_suffix(".npy")
    if array.stat().st_size != drawn["bytes"]:
        raise ValueError("torn map")
    return value, np.load(array, allow_pickle=False)


def _write(path: Path, result, with_map: bool) -> None:
    """The map (an .npy) first, the entry (JSON: the value by repr, exact) last, each atomically."""
    value, drawn = result if with_map else (result, None)
    entry = {"value": None if isinstance(value, Undefined) else float(value), "reason": getattr(value, "reason", "")}
    if with_map and isinstance(drawn, np.ndarray):
        with atomic.target(path.with_suffix(".npy")) as tmp, open(tmp, "wb") as f:
            np.save(f, drawn, allow_pickle=False)
        entry["map"] = {"bytes": path.with_suffix(".npy").stat().st_size}
    elif with_map:
        entry["map"] = {"reason": getattr(drawn, "reason", "no map")}
    with atomic.open_text(path) as f:
        json.dump(entry, f)


def evaluate(metric, reference, test, mask, options: dict, with_map: bool):
    """``metric.unchecked(reference, test, mask, **options)`` (with ``return_map=True`` when
    ``with_map``), remembered under the folder of :func:`remembering` when one is open."""
    def compute():
        extra = {"return_map": True} if with_map else {}
        return metric.unchecked(reference, test, mask, **options, **extra)
    folder = _FOLDER.get()
    if folder is None:
        return compute()
    try:
        key = _key(metric, reference, test, mask, options, with_map)
    except TypeError:               # an option with no canonical form: computed, not remembered
        return compute()
    path = folder / key[:2] / f"{key}.json"
    try:
        return _read(path, with_map)
    except (OSError, ValueError, KeyError, TypeError, EOFError):    # absent, torn or foreign: a miss
        pass
    result = compute()
    with contextlib.suppress(OSError, ValueError):
        _write(path, result, with_map)
    return result



def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def drawn(out, writer: str, inputs: tuple, write) -> list[Path]:
    """``write()`` (which writes files into the folder ``out`` and returns their paths), unless, inside
    :func:`remembering`, the files it wrote last time from the same ``writer`` name and ``inputs`` (images,
    numbers: :func:`digest`) and the same display (``--exposure``/``--tonemap``: every PNG's tone curve,
    :func:`compare.image.display.current`) are all still in ``out`` with the bytes written then: then their
    paths."""
    folder, out = _FOLDER.get(), Path(out)
    try:
        shown = display.current()
        key = hashlib.blake2b("\n".join([code_digest(), writer, f"{shown.exposure!r} {shown.tonemap}",
                                         *map(digest, inputs)]).encode(),
                              digest_size=32).hexdigest() if folder is not None else None
    except TypeError:
        key = None
    if key is None:
        return write()
    record = folder / key[:2] / f"{key}.json"
    try:
        files = json.loads(record.read_text(encoding="utf-8"))["files"]
        if all(_sha256(out / name) == sha for name, sha in files):
            return [out / name for name, _ in files]
    except (OSError, ValueError, KeyError, TypeError):      # no record, a torn one, or a file gone
        pass
    paths = [Path(p) for p in write()]
    with contextlib.suppress(OSError, ValueError):
        files = [[p.name, _sha256(p)] for p in paths]
        if all(p.parent == out for p in paths):
            with atomic.open_text(record) as f:
                json.dump({"writer": writer, "files": files}, f)
    return paths
