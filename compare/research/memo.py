"""``DIR/memo.json``: what a report computed, keyed by exactly what it was computed from.

Re-running a report into the same folder with the renders in the cache should cost seconds, not
the metrics (FLIP alone is most of them) and figures again. Each entry's key is a SHA-256 of its
inputs: for a measured method, the store's keys of the reference's two halves and of the test
render (:func:`compare.engine.store.render_key`: scene and file contents, method, spp, seed, versions)
with the metric names and ε; for a figure, the same render keys, the inset and the display; for an
``--equal-time`` calibration, the scene, method, S, size and machine (:func:`calibration_key`). A
changed scene file, method, version or option is a different key, so a stale entry is never
read; an entry whose file is missing (a figure deleted by hand) is recomputed. A scene whose
files cannot be identified (:class:`compare.engine.scenefiles.Unkeyable`) is never memoised. A memo
that cannot be read is ignored (and rewritten); an entry that does not decode into what it stands
for (a row, a calibration, a scene's files: each reader passes its decoder to :meth:`Memo.get`)
is a miss, recomputed; :attr:`Memo.ignored` says what was ignored, and the page says it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from local_shading import atomic

from ..engine import scenefiles
from ..engine.chunked import DEFAULT_CHUNK_SPP
from ..engine.reference import reference_seeds
from ..engine.render import versions
from ..engine.store import render_key
from ..engine.util import json_safe
from .calibrate import CALIBRATION_SEED
from .provenance import machine

__all__ = ["calibration_key", "FORMAT", "key", "Memo", "NAME", "render_keys"]

NAME = "memo.json"
FORMAT = 1


def key(*parts) -> str:
    return hashlib.sha256(json.dumps(json_safe(list(parts)), sort_keys=True).encode()).hexdigest()


def render_keys(spec, reference_method, ref_spp: int, seed: int, method, spp: int, test_seed: int,
                chunk_spp: int = DEFAULT_CHUNK_SPP):
    """(reference half A, half B, test) store keys (renders above ``chunk_spp`` are chunked ones), or
    None for a scene that cannot be keyed."""
    try:
        a, b = reference_seeds(seed)
        return (render_key(spec, reference_method, ref_spp // 2, a, chunk_spp),
                render_key(spec, reference_method, ref_spp // 2, b, chunk_spp),
                render_key(spec, method, spp, test_seed, chunk_spp))
    except scenefiles.Unkeyable:
        return None


def calibration_key(spec, method, seconds: float, size) -> str | None:
    """The key of an ``--equal-time`` calibration: the scene and method as the store keys their
    renders (file contents, options, versions, variant), S, the film size and this machine (host,
    CPUs, render threads, system); None for a scene that cannot be keyed."""
    try:
        scene = render_key(spec, method, 1, CALIBRATION_SEED)
    except scenefiles.Unkeyable:
        return None
    return key("calibration", scene, float(seconds), list(size), machine())


# what a decoder raises on an entry that is not what it should be (a string, a missing field, 'many' spp)
INVALID = (KeyError, TypeError, ValueError, AttributeError, IndexError, OverflowError)


class Memo:
    def __init__(self, out: Path):
        self.path = Path(out) / NAME
        self.entries = {}
        self.ignored: list[str] = []    # what was read and not used: the file, or entries that did not decode
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            if isinstance(data, dict) and data.get("format") == FORMAT and isinstance(data.get("entries"), dict):
                self.entries = data["entries"]
            else:
                self.ignored.append(f"{NAME} is not a format-{FORMAT} memo: ignored")
        except FileNotFoundError:
            pass
        except (OSError, ValueError, RecursionError) as exc:
            self.ignored.append(f"{NAME} could not be read ({type(exc).__name__}): ignored")
        self.used = {}              # what this run read or computed: all that save() keeps
        self.hits = 0

    def get(self, k, decode=None):
        """The entry ``k`` as ``decode`` reads it (as stored without one); None for a miss or an entry
        that does not decode (it is recomputed, and counted in :attr:`ignored`)."""
        if k is None or k not in self.entries:
            return None
        try:
            value = self.entries[k] if decode is None else decode(self.entries[k])
        except INVALID as exc:
            self.ignored.append(f"an entry of {NAME} was invalid ({type(exc).__name__}: {str(exc)[:80]}): recomputed")
            return None
        if value is None:           # the decoder's miss: what the entry names is gone (a figure deleted)
            return None
        self.hits += 1
        self.used[k] = self.entries[k]
        return value

    def put(self, k, value) -> None:
        if k is not None:
            self.used[k] = self.entries[k] = json_safe(value)

    def save(self) -> Path:
        """Write this run's entries (those of earlier runs this one did not need are dropped)."""
        with atomic.open_text(self.path) as f:
            json.dump({"format": FORMAT, "versions": versions(), "entries": self.used}, f)
        return self.path
