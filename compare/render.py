"""Rendering one scene with one method: ``render(scene, method, spp, seed) -> Render``.

The image is float32 HxWx3 linear RGB; AOVs (if the method writes any) come
separately by name. ``seconds`` is wall time with the render forced to
completion (drjit runs kernels asynchronously). The provenance holds
everything needed to redo the render: scene spec, method, spp, seed, variant,
libLLVM and versions. The same inputs and seed give the same image, bit for bit.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import importlib.metadata
import json
import time
import warnings
from pathlib import Path

import numpy as np

import local_shading
from local_shading.errors import InputError

import mitsuba as mi
import mitsuba_scenes

from . import methods as methods_mod

MAX_SPP = 1 << 20
MAX_PIXELS = 4096 * 4096
MAX_WAVEFRONT = 2 ** 32 - 1      # Mitsuba renders all samples of a call in one wavefront


@dataclasses.dataclass(frozen=True)
class SceneSpec:
    """A scene by name and parameters, or a user's XML file (``xml``) with ``$param`` values."""
    name: str | None = None
    params: tuple = ()
    xml: str | None = None

    @classmethod
    def of(cls, scene, **params) -> "SceneSpec":
        if isinstance(scene, SceneSpec):
            if params:
                merged = {**dict(scene.params), **params}
                return dataclasses.replace(scene, params=tuple(sorted(merged.items())))
            return scene
        scene = str(scene)
        if scene.endswith(".xml"):
            return cls(xml=str(Path(scene).resolve()), params=tuple(sorted(params.items())))
        values = mitsuba_scenes.validate(scene, params)   # raises on bad names and values
        return cls(name=scene, params=tuple(sorted((k, _plain(v)) for k, v in values.items())))

    @property
    def label(self) -> str:
        return self.name or Path(self.xml).stem

    def as_dict(self) -> dict:
        if self.xml:
            return {"xml": self.xml, "params": dict(self.params)}
        return {"name": self.name, "params": dict(self.params)}

    def key(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=True)

    def scene_dict(self) -> dict:
        if self.xml:
            raise TypeError("an XML scene has no dict")
        return mitsuba_scenes.build(self.name, **dict(self.params))


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


@dataclasses.dataclass
class Render:
    image: np.ndarray
    aovs: dict
    seconds: float
    spp: int
    seed: int
    provenance: dict

    @property
    def resolution(self) -> tuple[int, int]:
        return self.image.shape[1], self.image.shape[0]


@functools.lru_cache(maxsize=1)
def _versions() -> tuple:
    out = {"lightgap": local_shading.__version__}
    for dist in ("mitsuba", "drjit", "numpy"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "unknown"
    return tuple(out.items())


def versions() -> dict:
    """Versions of lightgap and the stack it renders with (read once per process)."""
    return dict(_versions())


def backend_provenance() -> dict:
    b = local_shading.BACKEND
    return {"variant": mi.variant(), "libllvm": b.libllvm_path, "llvm_version": b.llvm_version}


# Loaded scenes are reused: mi.load_dict in a loop leaks (mitsuba3 issue 1890) and
# reloading would recompile every kernel.
_LOADED: "collections.OrderedDict[str, mi.Scene]" = collections.OrderedDict()
_LOADED_MAX = 4


def load_scene(spec: SceneSpec) -> "mi.Scene":
    key = spec.key() + "|" + mi.variant()
    if key in _LOADED:
        _LOADED.move_to_end(key)
        return _LOADED[key]
    if spec.xml:
        scene = mitsuba_scenes.load(spec.xml, **dict(spec.params))
    else:
        try:
            scene = mi.load_dict(spec.scene_dict())
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"scene '{spec.label}': {_first_line(exc)}") from None
    _LOADED[key] = scene
    while len(_LOADED) > _LOADED_MAX:
        _LOADED.popitem(last=False)
    return scene


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[-1] if text else type(exc).__name__


def check_film(mi_scene, spec: SceneSpec, spp: int = 1) -> tuple[int, int]:
    """The scene's image size; refused without a camera, above MAX_PIXELS pixels, or when
    pixels × spp exceeds the 2^32 samples Mitsuba renders in one wavefront."""
    if not mi_scene.sensors():
        raise InputError(f"scene '{spec.label}' has no sensor (camera) to render from")
    width, height = mi_scene.sensors()[0].film().crop_size()
    if width * height > MAX_PIXELS:
        raise InputError(f"scene '{spec.label}': {width}x{height} is more than {MAX_PIXELS} pixels")
    if width * height * spp > MAX_WAVEFRONT:
        raise InputError(f"{width}x{height} pixels at {spp} spp is {width * height * spp:.3g} samples in one "
                         f"pass, more than Mitsuba's 2^32; lower spp or the resolution")
    return width, height


def check_spp(spp) -> int:
    if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) and not str(spp).isdigit():
        raise InputError(f"spp must be a positive whole number, got {spp!r}")
    spp = int(spp)
    if not 1 <= spp <= MAX_SPP:
        raise InputError(f"spp must lie in 1..{MAX_SPP}, got {spp}")
    return spp


def check_seed(seed) -> int:
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise InputError(f"seed must be a whole number, got {seed!r}") from None
    if not 0 <= seed < 2 ** 32:
        raise InputError(f"seed must lie in 0..2^32-1, got {seed}")
    return seed


_warned_classic: set = set()


def _warn_classic(scene, method) -> None:
    """Warn once per scene when a global method renders the lecture's non-physical classic Phong."""
    from local_shading.phong import Phong
    if method.side != "global" or id(scene) in _warned_classic:
        return
    classic = [s.id() for s in scene.shapes() if isinstance(s.bsdf(), Phong) and not s.bsdf().normalized]
    if classic:
        _warned_classic.add(id(scene))
        warnings.warn(f"{method.label} renders classic (not energy-conserving) Phong materials "
                      f"on {len(classic)} shape(s): its comparison with local shading is not "
                      f"physically fair", stacklevel=3)


def render(scene, method="path", spp: int = 16, seed: int = 0, resolution=None, **scene_params) -> Render:
    """Render ``scene`` (a name, a :class:`SceneSpec` or an XML path) with ``method``.

    ``resolution`` (N, "WxH" or (W, H)) overrides the scene's; ``scene_params``
    are the scene's own parameters. Returns a :class:`Render`."""
    if resolution is not None:
        scene_params["resolution"] = resolution
    spec = SceneSpec.of(scene, **scene_params)
    return render_loaded(load_scene(spec), spec, method, spp, seed)


def render_loaded(mi_scene, spec: SceneSpec, method, spp: int, seed: int) -> Render:
    """Render an already loaded ``mi_scene`` (described by ``spec``), e.g. one a sweep changed in place."""
    method = methods_mod.parse(method)
    spp, seed = check_spp(spp), check_seed(seed)
    check_film(mi_scene, spec, spp)
    integrator = _integrator(method)
    _warn_classic(mi_scene, method)
    start = time.perf_counter()
    try:
        raw = mi.render(mi_scene, integrator=integrator, spp=spp, seed=seed)
        data = np.array(raw, dtype=np.float32)       # forces the kernel to finish
    except InputError:
        raise
    except RuntimeError as exc:
        if isinstance(exc.__cause__, InputError):    # a Python integrator's own error, wrapped by mi.render
            raise exc.__cause__ from None
        raise InputError(f"rendering '{spec.label}' with {method.label} failed: {_first_line(exc)}") from None
    seconds = time.perf_counter() - start
    image = np.ascontiguousarray(data[:, :, :3])
    aovs = {}
    names = list(integrator.aov_names()) if hasattr(integrator, "aov_names") else []
    for i, name in enumerate(names):
        aovs[name] = np.ascontiguousarray(data[:, :, 3 + i])
    return Render(image, aovs, seconds, spp, seed, {
        "scene": spec.as_dict(), "method": method.as_dict(), "method_label": method.label,
        "spp": spp, "seed": seed, **backend_provenance(), "versions": versions(),
    })


_INTEGRATORS: dict = {}


def _integrator(method):
    key = method.key() + "|" + mi.variant()
    if key not in _INTEGRATORS:
        try:
            _INTEGRATORS[key] = mi.load_dict(method.integrator())
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"method '{method.label}': {_first_line(exc)}") from None
    return _INTEGRATORS[key]
