"""Rendering one scene with one method: ``render(scene, method, spp, seed) -> Render``.

The image is float32 HxWx3 linear RGB; AOVs (if the method writes any) come
separately by channel name (Mitsuba's ``diffuse.R``, ``depth``, ...). A render with NaN
or infinite pixels is refused, naming the scene parameter that is not a number. ``seconds`` is wall time with the render forced to
completion (drjit runs kernels asynchronously); the provenance's ``cpu_seconds`` is the process's CPU time over the same span
(all its threads), which a busy machine's other processes do not inflate. The provenance holds
everything needed to redo the render: scene spec, method, spp, seed, variant,
libLLVM and versions. The same inputs and seed give the same image, bit for bit.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import importlib.util
import json
import time
from pathlib import Path

import mitsuba as mi
import numpy as np

import local_shading
import mitsuba_scenes
from local_shading.errors import InputError

from . import methods as methods_mod, scenefiles

__all__ = ["backend_provenance", "check_film", "check_seed", "check_spp", "failure_reason", "film_filter",
           "load_scene", "LOADED_SCENES", "MAX_PIXELS", "MAX_SEED", "MAX_SPP", "MAX_WAVEFRONT",
           "NAMED_CULPRITS", "Render", "render", "render_loaded", "SceneSpec", "versions"]

MAX_SPP = 1 << 20
MAX_PIXELS = 4096 * 4096
MAX_WAVEFRONT = 2 ** 32 - 1      # Mitsuba renders all samples of a call in one wavefront
MAX_SEED = 2 ** 32 - 1           # Mitsuba's samplers take a 32-bit unsigned seed
LOADED_SCENES = 4                # scenes kept loaded; each holds its compiled kernels and geometry
NAMED_CULPRITS = 5               # a NaN in a shared texture can touch many parameters; name the first few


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

    @classmethod
    def from_key(cls, key: str) -> "SceneSpec":
        """The spec whose :meth:`key` is ``key``."""
        d = json.loads(key)
        params = tuple(sorted(d["params"].items()))
        return cls(xml=d["xml"], params=params) if "xml" in d else cls(name=d["name"], params=params)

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


# The code between a scene's parameters and its pixels: the plugins, the scenes (and their meshes) and how
# a render is run. lightgap's version number does not change with each edit, so a cache keyed by it alone
# would hand back images an earlier scene or plugin drew.
_PIXEL_CODE = (("local_shading", "**/*.py"), ("global_shading", "**/*.py"), ("mitsuba_scenes", "**/*.py"),
               ("mitsuba_scenes", "data/*.obj"))
_ENGINE_CODE = ("render.py", "methods.py", "chunked.py")


def pixel_code_files() -> list[tuple[str, Path]]:
    """(name, path) of every file of the code that turns a scene spec into pixels, sorted by name."""
    files = []
    for package, pattern in _PIXEL_CODE:
        root = Path(importlib.util.find_spec(package).submodule_search_locations[0])
        files += [(f"{package}/{path.relative_to(root).as_posix()}", path) for path in root.glob(pattern)
                  if "__pycache__" not in path.parts]
    files += [(f"compare/engine/{name}", Path(__file__).parent / name) for name in _ENGINE_CODE]
    return sorted(files)


def digest_files(files) -> str:
    """A BLAKE2b digest of the names and bytes of ``files``, (name, path) pairs."""
    h = hashlib.blake2b(b"lightgap pixel code 1", digest_size=32)
    for name, path in files:
        h.update(name.encode() + b"\0" + Path(path).read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """The digest of :func:`pixel_code_files` (read once per process, ~10 ms), a part of every render's key.

    Examples
    --------
    >>> len(code_digest()), code_digest() == digest_files(pixel_code_files())
    (64, True)
    """
    return digest_files(pixel_code_files())


def backend_provenance() -> dict:
    b = local_shading.BACKEND
    return {"variant": mi.variant(), "libllvm": b.libllvm_path, "llvm_version": b.llvm_version}


def film_filter(mi_scene) -> dict:
    """The film's reconstruction filter, as Mitsuba names its class, and its radius in pixels.

    Only a filter of radius 0.5 (``box``: each sample in one pixel) repeats a seed bit for bit on
    a busy machine: a wider one (Mitsuba's default ``gaussian``, radius 2) adds neighbouring
    samples into a pixel with atomics from several threads, in the threads' order (~1 ulp).
    """
    rfilter = mi_scene.sensors()[0].film().rfilter()
    return {"film_filter": rfilter.class_name(), "film_filter_radius": float(rfilter.radius())}


def _content(spec: SceneSpec) -> str:
    """What a loaded scene depends on beyond its spec: for a user's XML, the contents of
    every file it loads (an edited mesh is a different scene); "" if they cannot be read."""
    if not spec.xml:
        return ""
    try:
        return scenefiles.content_key(spec.xml, dict(spec.params))
    except scenefiles.Unkeyable:
        return ""   # the loader reports what is missing


# Loaded scenes are reused: mi.load_dict in a loop leaks (mitsuba3 issue 1890) and
# reloading would recompile every kernel. The cache is keyed by strings (the spec's JSON,
# the variant, the files' content hash): a spec's parameters may hold lists, which do not hash.
@functools.lru_cache(maxsize=LOADED_SCENES)
def _load(spec_key: str, variant: str, content: str) -> "mi.Scene":
    spec = SceneSpec.from_key(spec_key)
    if spec.xml:
        return mitsuba_scenes.load(spec.xml, **dict(spec.params))
    try:
        return mitsuba_scenes.load_dict(spec.scene_dict())
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"scene '{spec.label}': {failure_reason(exc)}") from None


def load_scene(spec: SceneSpec) -> "mi.Scene":
    """The loaded Mitsuba scene of ``spec``, shared by every render of it in this process."""
    return _load(spec.key(), mi.variant(), _content(spec))


def failure_reason(exc: BaseException) -> str:
    """The line of an exception's text that says why: the last one. Mitsuba wraps a plugin's
    error in its own context lines and puts the plugin's message last."""
    lines = [line for line in str(exc).strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else type(exc).__name__


def check_film(mi_scene, spec: SceneSpec, spp: int = 1) -> tuple[int, int]:
    """The scene's image size; refused without a camera, with 0 pixels, above MAX_PIXELS pixels, or when
    pixels × spp exceeds the 2^32 samples Mitsuba renders in one wavefront."""
    if not mi_scene.sensors():
        raise InputError(f"scene '{spec.label}' has no sensor (camera) to render from")
    width, height = mi_scene.sensors()[0].film().crop_size()
    if width == 0 or height == 0:
        raise InputError(f"scene '{spec.label}': its film is {width}x{height} pixels; nothing to render")
    if width * height > MAX_PIXELS:
        raise InputError(f"scene '{spec.label}': {width}x{height} is more than {MAX_PIXELS} pixels")
    if width * height * spp > MAX_WAVEFRONT:
        raise InputError(f"{width}x{height} pixels at {spp} spp is {width * height * spp:.3g} samples in one "
                         f"pass, more than Mitsuba's 2^32; lower spp or the resolution")
    return width, height


def check_spp(spp) -> int:
    if isinstance(spp, bool):
        raise InputError(f"spp must be a positive whole number, got {spp!r}")
    if not isinstance(spp, (int, np.integer)):
        text = str(spp).strip()
        if not (text.isascii() and text.isdigit()):    # isdigit alone accepts '²', which int() refuses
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
    if not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed must lie in 0..{MAX_SEED}, got {seed}")
    return seed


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
    methods_mod.check_scene(method, mi_scene, spec.label)
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        raw = mi.render(mi_scene, integrator=integrator, spp=spp, seed=seed)
        data = np.array(raw, dtype=np.float32)       # forces the kernel to finish
    except InputError:
        raise
    except RuntimeError as exc:
        if isinstance(exc.__cause__, InputError):     # raised inside a Python integrator's render
            raise exc.__cause__ from None
        raise InputError(f"rendering '{spec.label}' with {method.label} failed: {failure_reason(exc)}") from None
    seconds = time.perf_counter() - start
    cpu_seconds = time.process_time() - cpu_start     # every thread of this process: the neighbours' load is not counted
    _check_finite(data, mi_scene, spec, method)
    image = np.ascontiguousarray(data[:, :, :3])
    out_of_gamut = {}
    if "spectral" in mi.variant():
        # spectra outside the sRGB gamut (a sodium line, a saturated red under A) come out of the
        # film's XYZ -> linear sRGB with negative channels; images are radiance >= 0, so clip, and say so
        out_of_gamut = {"out_of_gamut_pixels": int((image < 0).any(axis=2).sum())}
        image = np.maximum(image, 0.0)
    aovs = {}
    names = []
    if hasattr(integrator, "aov_names"):
        names = list(integrator.aov_names())
    for i, name in enumerate(names):
        aovs[name] = np.ascontiguousarray(data[:, :, 3 + i])     # channels 0-2 are the image
    extra = getattr(integrator, "last_info", None)    # e.g. radiosity: patches, iterations, residual
    return Render(image, aovs, seconds, spp, seed, {
        "scene": spec.as_dict(), "method": method.as_dict(), "method_label": method.label,
        "spp": spp, "seed": seed, "cpu_seconds": cpu_seconds, **backend_provenance(), "versions": versions(),
        **out_of_gamut,
        **film_filter(mi_scene),
        **({"integrator": extra} if extra else {}),
    })


def _non_finite_parameters(mi_scene) -> list[str]:
    """Names of the scene's parameters (``mi.traverse``) holding a NaN or an infinity."""
    names = []
    params = mi.traverse(mi_scene)
    for name in params.keys():
        value = params[name]
        value = getattr(value, "matrix", value)      # a transform's numbers are its matrix
        try:
            values = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError, RuntimeError):
            continue     # objects that are not numbers to check
        if values.size and not np.isfinite(values).all():
            names.append(name)
    return names


def _check_finite(data: np.ndarray, mi_scene, spec: SceneSpec, method) -> None:
    """Refuse a render with NaN or infinite pixels, naming the render and, when the scene holds
    one, the parameter that is not a number (a NaN light intensity in a user's XML)."""
    bad = ~np.isfinite(data[:, :, :3])
    if not bad.any():
        return
    count = int(bad.any(axis=2).sum())
    culprits = _non_finite_parameters(mi_scene)
    why = "check the scene's numbers (intensities, radii, transforms)"
    if culprits:
        why = f"the scene's parameter(s) {', '.join(culprits[:NAMED_CULPRITS])} are NaN or infinite"
    raise InputError(f"rendering '{spec.label}' with {method.label} gave {count} NaN or infinite pixel(s): {why}")


_INTEGRATORS: dict = {}


def _integrator(method):
    key = method.key() + "|" + mi.variant()
    if key not in _INTEGRATORS:
        try:
            _INTEGRATORS[key] = mi.load_dict(method.integrator())
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"method '{method.label}': {failure_reason(exc)}") from None
    return _INTEGRATORS[key]
