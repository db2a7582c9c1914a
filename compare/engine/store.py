"""A content-addressed cache of renders: one multi-channel OpenEXR per render plus a JSON sidecar.

The key is a SHA-256 of everything that changes the pixels: scene spec, method,
spp, seed, variant, the versions of lightgap, Mitsuba and drjit and the bytes of the
code that draws them (:func:`compare.engine.render.code_digest`); for a user's
XML, the contents of the XML and of every file it loads (meshes, textures,
includes: :mod:`compare.engine.scenefiles`). A scene whose files cannot all be
identified is rendered but not cached.

Layout under the root (nothing else in it is ever touched)::

    .lightgap-cache        marker: this folder is a lightgap render cache
    ab/<key>.exr           the render: R, G, B and every AOV as named channels;
                           spp, seed, seconds and the provenance (JSON) in its header
    ab/<key>.json          sidecar: format, size and SHA-256 of the EXR's bytes
    metrics/ab/<key>.json  a metric's value for two images (and <key>.npy, its map), or the bytes of
                           the files a comparison drew, remembered by :mod:`compare.metrics.memo`
                           (``metrics_root``); cleared with the renders

Both files are written atomically (temporary file + rename), the sidecar last; a
read trusts an entry only if the sidecar is complete and the EXR's bytes match its
size and hash, so a process killed mid-write never leaves anything a later run
would read back. Anything else (a torn file, a sidecar that is ``{}``, a folder
where a file should be) is a miss: the render is redone and the entry replaced.
Temporary files of killed writers are swept once they are older than
``TEMP_MAX_AGE_S``. :meth:`Store.clear` removes only files of this layout and
refuses a folder without the marker (except the default folder, which lightgap
made before it wrote markers).

Nothing is fsync'ed: what a process wrote and renamed survives its being killed,
SIGKILL included (the data is the kernel's by then); after a power loss an entry
may be lost or torn, and a torn one fails its size and hash check: a miss. That
is a cache's need.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
import warnings
from pathlib import Path

from local_shading import atomic
from local_shading.backend import cache_dir
from local_shading.errors import InputError

from ..image.io import read_render_exr, write_render_exr
from . import chunked, methods as methods_mod, scenefiles
from .executor import Executor
from .render import (Render, SceneSpec, backend_provenance, check_seed, check_spp, code_digest, load_scene, render,
                     versions)

__all__ = ["default_root", "FORMAT", "MARKER", "render_key", "Store", "TEMP_MAX_AGE_S"]

_UNKEYABLE_WARNED: set[str] = set()   # the reasons already warned about in this process

FORMAT = 3                      # layout version of the entries (docs/CHANGELOG.md: what each version changed)
MARKER = ".lightgap-cache"
TEMP_MAX_AGE_S = 3600           # no writer takes an hour to write one EXR; older temporaries are orphans
_KEY = r"[0-9a-f]{64}"
_ENTRY = re.compile(rf"^(?P<key>{_KEY})\.(?:exr|json)$")
_TEMP = re.compile(rf"^\.{_KEY}\.(?:exr|json)\..+$")   # local_shading.atomic's temporaries of entries
_FORMAT_1_AOV = re.compile(rf"^{_KEY}\.[\w.]+\.exr$")      # format 1 kept each AOV in its own EXR
_SHARD = re.compile(r"^[0-9a-f]{2}$")
_MEMO_ENTRY = re.compile(rf"^{_KEY}\.(?:npy|json)$")
_MEMO_TEMP = re.compile(rf"^\.{_KEY}\.(?:npy|json)\..+$")       # local_shading.atomic's temporaries of memo entries
_SIDECAR_FIELDS = {"format": int, "key": str, "exr_sha256": str, "exr_bytes": int, "aovs": list}


def default_root() -> Path:
    return cache_dir() / "renders"


def render_key(spec: SceneSpec, method, spp: int, seed: int, chunk_spp: int | None = None) -> str:
    """The cache key of a render; raises :class:`compare.engine.scenefiles.Unkeyable` for an XML
    scene that references a file it cannot identify. A render above ``chunk_spp`` is a chunked one
    (:mod:`compare.engine.chunked`): the chunk size is in its key, where it ran is not."""
    method = methods_mod.parse(method)
    material = {"scene": spec.as_dict(), "method": method.as_dict(), "spp": check_spp(spp),
                "seed": check_seed(seed), **backend_provenance(), "versions": versions(), "code": code_digest(),
                "format": FORMAT}
    if chunk_spp is not None and chunked.plan(spp, seed, chunk_spp):
        material["chunk_spp"] = chunked.check_chunk_spp(chunk_spp)
    if spec.xml:   # a user's file: its bytes and those of every file it loads change the pixels too
        material["files_sha256"] = scenefiles.content_key(spec.xml, dict(spec.params))
    return hashlib.sha256(json.dumps(material, sort_keys=True).encode()).hexdigest()


_DAMAGED_WARNED: set[str] = set()     # entries already reported as damaged in this process


def _damaged(key: str, why: str) -> None:
    """Say once per entry and process that ``key``'s entry is not what its name says (it is a miss)."""
    if key not in _DAMAGED_WARNED:
        _DAMAGED_WARNED.add(key)
        warnings.warn(f"cache entry {key[:12]}… is damaged ({why}): rendered again", stacklevel=3)


def _sidecar_ok(meta) -> bool:
    return (isinstance(meta, dict) and meta.get("format") == FORMAT
            and all(isinstance(meta.get(k), t) for k, t in _SIDECAR_FIELDS.items()))


def _plain_json(value):
    return json.loads(json.dumps(value, sort_keys=True))


def _rendered_for(result: Render, spec: SceneSpec, method, spp: int, seed: int) -> bool:
    """Whether a stored render's provenance is that of rendering ``spec`` with ``method`` at
    ``spp`` and ``seed`` (what :func:`compare.engine.render.render_loaded` writes into it)."""
    p = result.provenance
    try:
        return (p["scene"] == _plain_json(spec.as_dict()) and p["method"] == _plain_json(method.as_dict())
                and p["spp"] == check_spp(spp) and p["seed"] == check_seed(seed))
    except (KeyError, TypeError):
        return False


class Store:
    """Renders on disk under ``root`` (default: the user's cache folder). A render above ``chunk_spp``
    (:data:`compare.engine.chunked.DEFAULT_CHUNK_SPP`) is rendered in chunks on ``executor`` (default:
    in this process) under one ``progress`` bar (:func:`compare.engine.chunked.render_all`)."""

    def __init__(self, root=None, executor: Executor | None = None, chunk_spp=chunked.DEFAULT_CHUNK_SPP,
                 progress=None):
        if root is not None and not str(root).strip():
            raise InputError("the cache folder is an empty string (an unset variable?); name a folder")
        self.root = Path(root) if root is not None else default_root()
        self.executor = executor or Executor("inprocess")
        self.chunk_spp = chunked.check_chunk_spp(chunk_spp)
        self.progress = progress
        self.hits = 0
        self.misses = 0
        self._swept = False

    @property
    def metrics_root(self) -> Path:
        """The folder of remembered metric results (:mod:`compare.metrics.memo`)."""
        return self.root / "metrics"

    def _paths(self, key: str):
        folder = self.root / key[:2]
        return folder / f"{key}.exr", folder / f"{key}.json"

    # -- reading -------------------------------------------------------------------------------

    def get(self, key: str) -> Render | None:
        """The stored render of ``key``, or None if there is none or it is not intact."""
        exr, sidecar = self._paths(key)
        try:
            meta = json.loads(sidecar.read_text(encoding="utf-8"))
            data = exr.read_bytes()
        except (OSError, ValueError):
            return None
        if not _sidecar_ok(meta) or len(data) != meta["exr_bytes"]:
            return None
        if hashlib.sha256(data).hexdigest() != meta["exr_sha256"]:
            return None
        try:
            image, aovs, attributes = read_render_exr(exr)
            provenance = json.loads(attributes["lightgap_provenance"])
            spp, seed, seconds = int(attributes["spp"]), int(attributes["seed"]), float(attributes["seconds"])
            recorded = (meta["key"], attributes["lightgap_key"])
        except (InputError, KeyError, ValueError, TypeError):
            return None
        if recorded != (key, key):    # another entry's files moved here (both halves intact): damaged
            _damaged(key, f"it holds the render of {str(recorded[0])[:12]}…")
            return None
        if sorted(aovs) != sorted(meta["aovs"]):
            return None
        return Render(image, aovs, seconds, spp, seed, provenance)

    # -- writing -------------------------------------------------------------------------------

    def _mark(self) -> None:
        """Create the root and its marker (once); an existing root keeps whatever else it holds."""
        marker = self.root / MARKER
        if not marker.is_file():
            with atomic.open_text(marker) as f:
                json.dump({"lightgap": "render cache", "format": FORMAT}, f)

    @staticmethod
    def _clear_way(path: Path) -> None:
        """An empty folder where an entry's file belongs is removed; anything else is left alone."""
        if path.is_dir() and not path.is_symlink():
            try:
                path.rmdir()
            except OSError:
                raise OSError(f"{path} is a folder that is not empty; lightgap leaves it alone") from None

    def put(self, key: str, result: Render) -> None:
        """Store ``result`` under ``key``: EXR first, sidecar last, each atomically.

        Any failure to write (an unwritable folder, a full disk: OpenEXR's RuntimeError "Failed
        to write pixel data") raises :class:`OSError` and leaves no half entry, so that every
        caller treats it alike: the render is not cached, nothing else is lost."""
        try:
            self._put(key, result)
        except OSError:
            self._drop(key)
            raise
        except Exception as exc:                        # the EXR library's own errors
            self._drop(key)
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise OSError(f"cannot write cache entry {key[:12]}… under {self.root}: {reason}") from None

    def _drop(self, key: str) -> None:
        """Remove what a failed put may have left of ``key``'s entry (its EXR without a sidecar)."""
        exr, sidecar = self._paths(key)
        if not sidecar.is_file():
            try:
                exr.unlink(missing_ok=True)
            except OSError:
                pass

    def _put(self, key: str, result: Render) -> None:
        self._mark()
        self.sweep()
        exr, sidecar = self._paths(key)
        for path in (exr, sidecar):
            self._clear_way(path)
        attributes = {"spp": int(result.spp), "lightgap_key": key,
                      # OpenEXR header numbers are 32-bit: a seed up to 2^32-1 and exact seconds go as text
                      "seed": str(int(result.seed)), "seconds": repr(float(result.seconds)),
                      "lightgap_provenance": json.dumps(result.provenance, sort_keys=True)}
        # RLE, not ZIP: lossless either way, and on noisy renders ZIP saved ~3 % of the bytes for
        # ~4x the time of the write (a sweep writes every render, and at 96x96 the write is its largest overhead)
        write_render_exr(exr, result.image, result.aovs, attributes, compression="rle")
        data = exr.read_bytes()
        meta = {"format": FORMAT, "key": key, "exr_sha256": hashlib.sha256(data).hexdigest(), "exr_bytes": len(data),
                "aovs": sorted(result.aovs)}
        with atomic.open_text(sidecar) as f:
            json.dump(meta, f, indent=1, sort_keys=True)

    def lookup(self, spec: SceneSpec, method, spp: int, seed: int, chunk_spp: int | None = None):
        """``(key, render)`` of a request: the stored render, or None (a miss; ``key`` None when the
        scene cannot be keyed, and then nothing is stored).

        A hit loads no scene: an entry whose provenance names this very request (scene, method,
        spp, seed) was rendered for it by :func:`compare.engine.render.render_loaded`, which refuses what
        the method cannot render (:func:`compare.engine.methods.check_scene`, a function of the scene
        and the method; lightgap's version is in the key). Any other entry under the key — one
        planted, or written by hand — is served only after that check on the loaded scene, so a
        refusal never vanishes behind the cache."""
        method = methods_mod.parse(method)
        try:
            key = render_key(spec, method, spp, seed, chunk_spp)
        except scenefiles.Unkeyable as exc:
            if str(exc) not in _UNKEYABLE_WARNED:     # once per scene and reason in a command
                _UNKEYABLE_WARNED.add(str(exc))
                warnings.warn(f"not cached: {exc}", stacklevel=3)
            self.misses += 1
            return None, None
        cached = self.get(key)
        if cached is not None and (cached.spp, cached.seed) != (check_spp(spp), check_seed(seed)):
            _damaged(key, f"it holds {cached.spp} spp of seed {cached.seed}, not {spp} of seed {seed}")
            cached = None
        if cached is None:
            self.misses += 1
            return key, None
        if not _rendered_for(cached, spec, method, spp, seed):
            methods_mod.check_scene(method, load_scene(spec), spec.label)
        self.hits += 1
        return key, cached

    def keep(self, key: str | None, result: Render) -> None:
        """Store ``result`` under ``key`` if there is one; a failure to write is a warning (the render is
        not cached, nothing else is lost)."""
        if key is None:
            return
        try:
            self.put(key, result)
        except (OSError, InputError) as exc:
            warnings.warn(f"render not cached: {exc}", stacklevel=3)
        # the provenance as a hit reads it back (JSON, keys sorted): a cold and a warm run write the same files
        result.provenance = _plain_json(result.provenance)

    def render(self, scene, method="path", spp: int = 16, seed: int = 0, **scene_params) -> Render:
        """Like :func:`compare.engine.render.render`, but returns a stored render when there is one
        (:meth:`lookup`); a render above the chunk size is chunked (:meth:`render_all`)."""
        spec = SceneSpec.of(scene, **scene_params)
        return self.render_all([(spec, method, spp, seed)])[0]

    def render_all(self, requests: list) -> list[Render]:
        """The renders of ``(spec, method, spp, seed)`` requests: those at or below the chunk size one by
        one, then all chunked ones together (their chunks in flight at once, one progress bar)."""
        out, large = [None] * len(requests), []
        for i, (spec, method, spp, seed) in enumerate(requests):
            method = methods_mod.parse(method)
            if chunked.plan(spp, seed, self.chunk_spp):
                large.append(i)
                continue
            key, cached = self.lookup(spec, method, spp, seed)
            if cached is None:
                cached = render(spec, method, spp, seed)
                self.keep(key, cached)
            out[i] = cached
        if large:
            done = chunked.render_all(self, [requests[i] for i in large], self.executor, self.chunk_spp,
                                      self.progress)
            for i, result in zip(large, done):
                out[i] = result
        return out

    # -- housekeeping --------------------------------------------------------------------------

    def _layout_files(self):
        """Files of this layout under the root: (path, is_temporary) pairs, the metric memo's too."""
        if not self.root.is_dir():
            return
        yield from self._memo_files()
        for shard in self.root.iterdir():
            if not (_SHARD.match(shard.name) and shard.is_dir() and not shard.is_symlink()):
                continue
            for path in shard.iterdir():
                ours = _ENTRY.match(path.name) or _FORMAT_1_AOV.match(path.name)
                if ours and path.name.startswith(shard.name) and path.is_file():
                    yield path, False
                elif _TEMP.match(path.name) and path.name[1:3] == shard.name and path.is_file():
                    yield path, True

    def _memo_files(self):
        """The metric memo's entries and temporaries: (path, is_temporary) pairs."""
        root = self.metrics_root
        if not root.is_dir() or root.is_symlink():
            return
        for shard in root.iterdir():
            if not (_SHARD.match(shard.name) and shard.is_dir() and not shard.is_symlink()):
                continue
            for path in shard.iterdir():
                if _MEMO_ENTRY.match(path.name) and path.name.startswith(shard.name) and path.is_file():
                    yield path, False
                elif _MEMO_TEMP.match(path.name) and path.name[1:3] == shard.name and path.is_file():
                    yield path, True

    def sweep(self, max_age_s: float = TEMP_MAX_AGE_S) -> int:
        """Remove temporary files of writers that were killed (older than ``max_age_s``); once
        per store unless ``max_age_s`` is given. Returns how many were removed."""
        if self._swept and max_age_s == TEMP_MAX_AGE_S:
            return 0
        self._swept = True
        now, removed = time.time(), 0
        for path, temporary in list(self._layout_files()):
            try:
                if temporary and now - path.stat().st_mtime > max_age_s:
                    path.unlink()
                    removed += 1
            except OSError:
                pass     # another process swept it first
        return removed

    def keys(self) -> list[str]:
        """Keys of the intact-looking entries: a complete sidecar and an EXR of the size it states."""
        keys = []
        for path, temporary in self._layout_files():
            if temporary or path.suffix != ".json":
                continue
            key = path.stem
            try:
                meta = json.loads(path.read_text(encoding="utf-8"))
                ok = _sidecar_ok(meta) and self._paths(key)[0].stat().st_size == meta["exr_bytes"]
            except (OSError, ValueError):
                ok = False
            if ok:
                keys.append(key)
        return sorted(keys)

    def info(self) -> dict:
        """Root, number of real entries, and bytes used by this layout's files."""
        size = 0
        for path, _ in self._layout_files():
            try:
                size += path.stat().st_size
            except OSError:
                pass
        return {"root": str(self.root), "renders": len(self.keys()), "bytes": size,
                "marked": (self.root / MARKER).is_file()}

    def _is_default_root(self) -> bool:
        """The user's own cache folder: lightgap made it, marker or not (format 1 wrote none)."""
        try:
            return self.root.resolve() == default_root().resolve()
        except (OSError, InputError):
            return False

    def clear(self) -> int:
        """Remove every file of this layout (entries and temporaries) and the shard folders left
        empty; nothing else. Refuses a folder that is not a lightgap cache. Returns entries removed."""
        if not self.root.exists():
            return 0
        if not self.root.is_dir():
            raise InputError(f"{self.root} is not a folder, so not a lightgap cache; nothing removed")
        if not (self.root / MARKER).is_file() and not self._is_default_root():
            raise InputError(f"{self.root} is not a lightgap render cache (no {MARKER} marker); nothing removed")
        count = len(self.keys())
        shards = set()
        for path, _ in list(self._layout_files()):
            shards.add(path.parent)
            try:
                path.unlink()
            except FileNotFoundError:
                pass
        for folder in [*shards, self.metrics_root]:
            try:
                folder.rmdir()          # only when empty: a file of the user's inside stays, with its folder
            except OSError:
                pass
        return count
