"""A content-addressed cache of renders: OpenEXR images plus JSON sidecars.

The key is a SHA-256 of everything that changes the pixels: scene spec,
method, spp, seed, variant and the versions of lightgap, Mitsuba and drjit.
Each entry is ``<key>.exr`` (image and AOVs) and ``<key>.json`` (provenance,
seconds, and the SHA-256 of the EXR's bytes). Both are written atomically
(temporary file + rename), the sidecar last; a read trusts an entry only if the
sidecar exists and the EXR's bytes match its hash — so a process killed mid-write
never leaves anything a later run would read back.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np

from local_shading.backend import cache_dir

from . import atomic
from .images import read_exr, write_exr
from .render import Render, SceneSpec, backend_provenance, check_seed, check_spp, load_scene, render, versions
from . import methods as methods_mod


def default_root() -> Path:
    return cache_dir() / "renders"


def render_key(spec: SceneSpec, method, spp: int, seed: int) -> str:
    method = methods_mod.parse(method)
    material = {"scene": spec.as_dict(), "method": method.as_dict(), "spp": check_spp(spp),
                "seed": check_seed(seed), **backend_provenance(), "versions": versions()}
    if spec.xml:   # a user's file: its bytes change the pixels too
        material["xml_sha256"] = hashlib.sha256(Path(spec.xml).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(material, sort_keys=True).encode()).hexdigest()


class Store:
    """Renders on disk under ``root`` (default: the user's cache folder)."""

    def __init__(self, root=None):
        self.root = Path(root) if root is not None else default_root()
        self.hits = 0
        self.misses = 0

    def _paths(self, key: str):
        folder = self.root / key[:2]
        return folder / f"{key}.exr", folder / f"{key}.json"

    def get(self, key: str) -> Render | None:
        exr, sidecar = self._paths(key)
        try:
            meta = json.loads(sidecar.read_text())
            data = exr.read_bytes()
        except (OSError, ValueError):
            return None
        if hashlib.sha256(data).hexdigest() != meta.get("exr_sha256"):
            return None
        image = read_exr(exr)
        aovs = {}
        for name in meta.get("aovs", []):
            aov_path = exr.with_name(f"{key}.{name}.exr")
            aovs[name] = read_exr(aov_path)[:, :, 0]
        return Render(image, aovs, meta["seconds"], meta["spp"], meta["seed"], meta["provenance"])

    def put(self, key: str, result: Render) -> None:
        exr, sidecar = self._paths(key)
        for name, aov in result.aovs.items():
            write_exr(exr.with_name(f"{key}.{name}.exr"), np.repeat(aov[:, :, None], 3, axis=2),
                      allow_negative=True)
        write_exr(exr, result.image)
        meta = {"exr_sha256": hashlib.sha256(exr.read_bytes()).hexdigest(), "seconds": result.seconds,
                "spp": result.spp, "seed": result.seed, "aovs": sorted(result.aovs),
                "provenance": result.provenance}
        with atomic.open_text(sidecar) as f:
            json.dump(meta, f, indent=1, sort_keys=True)

    def render(self, scene, method="path", spp: int = 16, seed: int = 0, **scene_params) -> Render:
        """Like :func:`compare.render.render`, but returns a stored render when there is one."""
        spec = SceneSpec.of(scene, **scene_params)
        methods_mod.check_scene(methods_mod.parse(method), load_scene(spec), spec.label)   # cached or not
        key = render_key(spec, method, spp, seed)
        cached = self.get(key)
        if cached is not None:
            self.hits += 1
            return cached
        self.misses += 1
        result = render(spec, method, spp, seed)
        self.put(key, result)
        return result

    def info(self) -> dict:
        files = list(self.root.rglob("*.json")) if self.root.exists() else []
        size = sum(p.stat().st_size for p in self.root.rglob("*") if p.is_file()) if self.root.exists() else 0
        return {"root": str(self.root), "renders": len(files), "bytes": size}

    def clear(self) -> int:
        count = self.info()["renders"]
        if self.root.exists():
            shutil.rmtree(self.root)
        return count
