"""What every section builds with: renders through the store, images on disk, a progress bar.

A :class:`Context` is run twice over the sections. First ``dry``: ``render`` only records
what would be rendered (and whether the store already has it) and returns black images,
so the progress bar knows all the work ahead, weighted by samples, before anything runs.
Then for real: each render goes through :class:`compare.engine.store.Store` (a second build reads
every image back in seconds) and advances the bar by its weight.

A section never tests ``dry`` itself: whatever it computes from the images (a fit, a drawn plot,
a measured number) goes through :meth:`Context.measured`, which runs it on the real pass and on
the dry pass returns the stand-in the section gives, so that its sentences still format.
"""

from __future__ import annotations

import collections
import math
from pathlib import Path

import mitsuba as mi
import numpy as np

import mitsuba_scenes

from .. import metrics
from ..engine.methods import parse
from ..engine.reference import converge_reference, reference_method, render_reference
from ..engine.render import Render, SceneSpec, load_scene
from ..engine.store import Store, render_key
from ..image.io import write_exr, write_png
from ..studies.analysis import EMITTER_MASK_SPP
from .quality import Quality

__all__ = ["Context", "exposure_for", "exposure_within", "scene_reference"]

# cost of a sample relative to one of ray casting: global methods follow several bounces
_COST = {"local": 1.0, "global": 4.0}
_CACHED_WEIGHT = 0.02     # a render read back from the store, relative to rendering it


class Context:
    def __init__(self, out: Path, quality: Quality, store: Store, dry: bool = False, bar=None):
        self.out, self.quality, self.store, self.dry, self.bar = Path(out), quality, store, dry, bar
        self.planned = []            # (label, weight) of every render, in the dry pass
        self.section = None          # id of the section being built (images go in its folder)
        self.references = {}         # scene label -> (spp, seconds, noise, Convergence): every reference the page uses
        self.resolutions = []        # (section, scene label, method, width, height) of every render, for the manifest
        self._stored = set(store.keys()) if dry else set()    # what the store holds, read once

    # -- scenes and renders -------------------------------------------------------
    def spec(self, scene: str, long_side: int | None = None, **params) -> SceneSpec:
        params.setdefault("resolution", "x".join(map(str, self.quality.resolution(scene, long_side))))
        return SceneSpec.of(scene, **params)

    def render(self, scene, method="local", spp: int | None = None, seed: int = 0, **params) -> Render:
        """``method`` on ``scene`` (a name with ``params`` or a SceneSpec), through the store."""
        spec = scene if isinstance(scene, SceneSpec) else self.spec(scene, **params)
        method = parse(method)
        spp = spp or (self.quality.spp if method.side == "local" else self.quality.ref_spp)
        width, height = _resolution(spec)
        self.resolutions.append((self.section, spec.label, method.label, width, height))
        weight = width * height * spp * _COST[method.side] / 1e6
        if self.dry:
            cached = self._cached(spec, method, spp, seed)
            self.planned.append((f"{spec.label} {method.label}", _CACHED_WEIGHT * weight if cached else weight, cached))
            return _black(width, height, method, spp, seed)
        misses = self.store.misses
        result = self.store.render(spec, method, spp, seed)
        if self.bar is not None:
            step = weight if self.store.misses > misses else _CACHED_WEIGHT * weight
            if self.bar.n + step > self.bar.total:      # more work than planned: never show a bar past 100 %
                self.bar.total = self.bar.n + step
            self.bar.set_postfix_str(f"{spec.label} {method.label} {spp} spp", refresh=False)
            self.bar.update(step)
        return result

    def reference(self, scene, method: str = "path", ref_spp: int | None = None, gap_images=None, **params):
        """:meth:`halves`' reference as (Render, noise {mse, relmse})."""
        ref = self.halves(scene, method, ref_spp, gap_images, **params)
        return ref.render, _noise(ref)

    def halves(self, scene, method: str = "path", ref_spp: int | None = None, gap_images=None, **params):
        """The reference (a :class:`compare.engine.reference.Reference`, with its halves), from ``ref_spp`` (default: the preset's) doubled until its own noise is at
        most 1 % of the gap it measures or the preset's cap stops it
        (:func:`compare.engine.reference.converge_reference`).
        ``gap_images``: the images it measures (default: local at the preset's spp on the same scene).
        ``method`` is path unless path cannot converge on the scene (bdpt or ptracer for a caustic
        from a point light). The dry pass plans the first two halves only."""
        spec = scene if isinstance(scene, SceneSpec) else self.spec(scene, **params)
        start = ref_spp or self.quality.ref_spp
        render_half = lambda m, spp, seed: self.render(spec, m, spp, seed)
        if self.dry:
            ref, done = render_reference(render_half, start, 0, method), None
        else:
            if gap_images is None:
                gap_images = [self.render(spec, "local").image]
            ref, done = converge_reference(render_half, start, 0, method, gap_images,
                                           max(start, self.quality.ref_cap))
        noise = done.noise if done else {"mse": 0.0, "relmse": 0.0}
        name = spec.label + ("" if len(spec.params) <= 1 else " " + _params_text(spec))
        name += "" if method == "path" else f" ({method})"
        before = self.references.get(name)
        if before is None or (done is not None and (before[3] is None or done.ratio > before[3].ratio)):
            self.references[name] = (ref.render.spp, ref.render.seconds, noise, done)   # the page states the worst use
        return ref

    def emitters(self, scene, **params) -> np.ndarray:
        """HxW bool, True where the camera's first hit is an emitter: the emission-only render
        (``depth:1``, :func:`compare.studies.analysis.emitter_mask`'s definition), for missing_reflected."""
        image = self.render(scene, "depth:1", EMITTER_MASK_SPP, 0, **params).image
        return metrics.luminance(image) > 0

    def positions(self, scene, **params):
        """First-hit world position and geometric normal per pixel (HxWx3 each), for region masks.

        One sample per pixel at its centre-jittered position; pixels that see nothing are NaN."""
        spec = scene if isinstance(scene, SceneSpec) else self.spec(scene, **params)
        width, height = _resolution(spec)
        self.resolutions.append((self.section, spec.label, "aov:position,geo_normal", width, height))
        if self.dry:
            zeros = np.zeros((height, width, 3), np.float32)
            return zeros, zeros
        integrator = mi.load_dict({"type": "aov", "aovs": "p:position,n:geo_normal"})
        data = np.array(mi.render(load_scene(spec), integrator=integrator, spp=1, seed=0), dtype=np.float32)
        p, n = data[:, :, 0:3], data[:, :, 3:6]
        miss = np.all(n == 0, axis=2)
        p[miss], n[miss] = np.nan, np.nan
        return p, n

    def measured(self, compute, dry=None):
        """``compute()`` on the real pass, the metrics it evaluates remembered as :meth:`metric`'s are (FLIP after
        each display, :func:`compare.metrics.flip_after_display`); on the dry pass, whose images are black and which
        draws nothing, the stand-in ``dry`` (shaped like the result, so the section's sentences format)."""
        if self.dry:
            return dry
        with metrics.memo.remembering(self.store.metrics_root):
            return compute()

    # -- files --------------------------------------------------------------------
    def folder(self) -> Path:
        folder = self.out / (self.section or "misc")
        if not self.dry:
            folder.mkdir(parents=True, exist_ok=True)
        return folder

    def image(self, stem: str, image: np.ndarray, exposure: float = 0.0, exr: bool = True) -> str:
        """Write ``stem``.png (sRGB at ``exposure`` EV) and ``stem``.exr (kept from the last build when the pixels,
        exposure and display are the same: :func:`compare.metrics.memo.drawn`); the PNG's path relative to out."""
        folder = self.folder()
        path = folder / f"{stem}.png"
        if not self.dry:
            metrics.memo.drawn(folder, "lecture image", (np.asarray(image), float(exposure), stem, exr),
                               lambda: _write_image(folder, stem, image, exposure, exr))
        return path.relative_to(self.out).as_posix()

    def path(self, name: str) -> Path:
        """A file in the section's folder (for figures drawn by matplotlib)."""
        return self.folder() / name

    def rel(self, path: Path) -> str:
        return Path(path).relative_to(self.out).as_posix()

    # -- numbers ------------------------------------------------------------------
    def metric(self, name: str, reference, test, mask=None, **options) -> float:
        """Metric ``name`` of the pair (over ``mask``, with the ``options`` it takes), remembered in the
        store's ``metrics/`` folder as ``lightgap compare`` remembers its own (:func:`compare.metrics.memo.evaluate`):
        a warm build reads back exactly the value a cold one computed. 0 on the dry pass."""
        if self.dry:
            return 0.0
        with metrics.memo.remembering(self.store.metrics_root):
            return float(metrics.compute(reference, test, [name], mask=mask, **options)[name])

    def _cached(self, spec, method, spp, seed) -> bool:
        try:
            return render_key(spec, method, spp, seed, self.store.chunk_spp) in self._stored
        except Exception:       # a scene the store cannot key is rendered every time
            return False


def scene_reference(name: str, store: Store, resolution, methods, spp: int, ref_spp: int, cap: int):
    """The scene page's reference, doubled from ``ref_spp`` until its noise is ≤ 1 % of the smallest gap
    of ``methods`` (rendered as the comparison renders them: same keys, so read back there), at most
    ``cap`` spp: (Reference, Convergence). The lecture's sections share its renders through the store
    (:meth:`Context.reference` on the same scene is the same keys)."""
    spec = SceneSpec.of(name, resolution=resolution)
    tests = [store.render(spec, m, spp, 0).image for m in methods]
    return converge_reference(lambda m, s, seed: store.render(spec, m, s, seed), ref_spp, 0,
                              reference_method(spec), tests, max(cap, ref_spp))


def exposure_for(image: np.ndarray, percentile: float = 99.0) -> float:
    """The EV (in half stops, ≤ 0) that brings the image's bright end to display white: 0 unless
    the ``percentile`` of its luminance exceeds 1, i.e. unless it would clip."""
    y = metrics.luminance(np.nan_to_num(np.asarray(image, np.float64)))
    top = float(np.percentile(y, percentile)) if y.size else 0.0
    if not top > 1.0:
        return 0.0
    return -math.ceil(2.0 * math.log2(top)) / 2.0


def exposure_within(image: np.ndarray, clipped: float) -> float:
    """The brightest EV, in half stops from −8 to +8, at which at most the fraction ``clipped`` of the image's
    pixels clip (luminance × 2^EV > 1): a dim room shown bright enough to see, its few brightest pixels
    (a lamp, the light through a gap) given up to white.

    Examples
    --------
    >>> room = np.full((10, 10, 3), 0.01, np.float32)
    >>> room[0, :5] = 50.0                      # a lamp: 5 % of the pixels
    >>> exposure_within(room, 0.05), exposure_within(room, 0.0)
    (6.5, -6.0)
    """
    y = metrics.luminance(np.nan_to_num(np.asarray(image, np.float64))).reshape(-1)
    steps = np.arange(16, -17, -1) / 2.0
    share = [float(np.mean(y * 2.0 ** ev > 1.0)) for ev in steps]
    return next((float(ev) for ev, s in zip(steps, share) if s <= clipped), float(steps[-1]))


def _noise(ref) -> dict:
    return {name: float(metrics.METRICS[name].function(ref.half_a, ref.half_b) / 4.0) for name in ("mse", "relmse")}


def _params_text(spec: SceneSpec) -> str:
    return ", ".join(f"{k}={v}" for k, v in spec.params if k != "resolution")


def _resolution(spec: SceneSpec) -> tuple[int, int]:
    return mitsuba_scenes.parse_resolution(dict(spec.params).get("resolution", 64))


def _write_image(folder: Path, stem: str, image, exposure: float, exr: bool) -> list[Path]:
    files = [write_png(folder / f"{stem}.png", image, exposure=exposure)]
    if exr:
        files.append(write_exr(folder / f"{stem}.exr", np.ascontiguousarray(image, dtype=np.float32),
                               allow_negative=True))
    return files


def _black(width, height, method, spp, seed) -> Render:
    image = np.zeros((height, width, 3), np.float32)
    aovs = collections.defaultdict(lambda: np.zeros((height, width), np.float32))
    return Render(image, aovs, 0.0, spp, seed, {})
