"""The reference every comparison and sweep measures against: one definition.

The reference is Mitsuba's ``path`` (unbounded, Russian roulette; ``volpath`` in a scene with a
participating medium, which ``path`` ignores: :func:`reference_method`) at ``ref_spp`` samples,
as the mean of two independent renders of ``ref_spp / 2`` samples each, with seeds no
test render uses. The two halves give the reference's own noise
(:func:`compare.studies.analysis.reference_noise`) and each metric's ±. A comparison renders it
through the store (:func:`reference`); a sweep, which changes one loaded scene in place,
through its own render function (:func:`render_reference`) — the same images either way. Halves above
the store's chunk size are rendered in chunks (:mod:`compare.engine.chunked`): the two halves of the
chunk set.

:func:`converge_reference` doubles a reference's samples until its own noise (the two halves'
relMSE / 4) is at most ``target`` (1 %) of the gap it measures (a test image's relMSE against it),
or a cap stops it. Level 0 is :func:`render_reference`'s two halves; level j ≥ 1 adds to each half
one render of ``2^(j−1)`` times level 0's half with seeds of its own (:func:`level_seeds`), so
every doubling keeps what was rendered, each half stays independent of the other, and every
render is one store entry: a scene whose references several sections ask for is rendered once,
each asker reusing the levels before it.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Callable

import numpy as np

from local_shading.errors import InputError
from local_shading.media import scene_has_media

from .. import metrics
from .render import Render, SceneSpec, check_seed, check_spp, load_scene
from .store import Store

__all__ = ["check_ref_spp", "Convergence", "converge_reference", "from_halves", "level_seeds", "NOISE_TARGET",
           "Reference", "reference", "REFERENCE_METHOD", "reference_method",
           "REFERENCE_SEED_OFFSET", "reference_seeds", "render_reference", "SEED_RANGE"]

REFERENCE_METHOD = "path"
REFERENCE_SEED_OFFSET = 1_000_003   # the reference never shares random numbers with a test render
SEED_RANGE = 2 ** 32                # Mitsuba's seeds are 32-bit: the offsets wrap around
NOISE_TARGET = 0.01                 # a reference's own relMSE at most this share of the gap it measures


@dataclasses.dataclass
class Reference:
    """The path-traced reference: ``render`` (the mean) and its two independent halves."""
    render: Render
    half_a: np.ndarray
    half_b: np.ndarray

    @property
    def image(self) -> np.ndarray:
        return self.render.image

    @functools.cached_property
    def exposures(self):
        """FLIP's exposures for this reference, fixed for every test image measured against it."""
        return metrics.flip_exposures(self.image)


def check_ref_spp(ref_spp) -> int:
    """The reference's sample count: even, since it is two halves of ``ref_spp / 2``."""
    ref_spp = check_spp(ref_spp)
    if ref_spp % 2:
        raise InputError(f"the reference's spp must be even (two independent halves), got {ref_spp}; "
                         f"use {max(2, ref_spp - 1)} or {ref_spp + 1}")
    return ref_spp


def reference_seeds(seed: int) -> tuple[int, int]:
    """The seeds of the reference's two halves: never those of a test render with ``seed``."""
    return (seed + REFERENCE_SEED_OFFSET) % SEED_RANGE, (seed + 2 * REFERENCE_SEED_OFFSET) % SEED_RANGE


def level_seeds(seed: int, level: int) -> tuple[int, int]:
    """The seeds of the halves' renders added at doubling ``level`` (0: :func:`reference_seeds`)."""
    return reference_seeds((seed + 2 * level * REFERENCE_SEED_OFFSET) % SEED_RANGE)


def reference_method(scene) -> str:
    """``path``, or ``volpath`` when the scene (a :class:`SceneSpec` or a loaded scene) has a
    participating medium (path ignores media)."""
    loaded = load_scene(scene) if isinstance(scene, SceneSpec) else scene
    return "volpath" if scene_has_media(loaded) else REFERENCE_METHOD


def render_reference(render_half: Callable[[str, int, int], Render], ref_spp: int, seed: int,
                     method: str = REFERENCE_METHOD) -> Reference:
    """The reference from ``render_half(method, spp, seed)``, however the caller renders
    (through the store, or a scene a sweep changed in place)."""
    ref_spp = check_ref_spp(ref_spp)
    seed_a, seed_b = reference_seeds(check_seed(seed))
    return from_halves(render_half(method, ref_spp // 2, seed_a), render_half(method, ref_spp // 2, seed_b))


def from_halves(a: Render, b: Render) -> Reference:
    """The reference whose halves are ``a`` and ``b``: their mean, float64 then float32 once."""
    ref_spp = a.spp + b.spp
    image = ((a.image.astype(np.float64) + b.image) / 2.0).astype(np.float32)
    provenance = {**a.provenance, "spp": ref_spp, "seeds": [a.seed, b.seed]}
    if "chunks" in a.provenance or "chunks" in b.provenance:      # each half's chunking and workers
        provenance["chunks"] = [a.provenance.get("chunks"), b.provenance.get("chunks")]
    mean = Render(image, {}, a.seconds + b.seconds, ref_spp, a.seed, provenance)
    return Reference(mean, a.image, b.image)


def reference(store: Store, spec: SceneSpec, ref_spp: int, seed: int, method=None) -> Reference:
    """The reference of ``spec``, rendered through ``store`` (once, then reused), by ``method``
    (default :func:`reference_method`: path, or volpath in a medium). Another method is for
    scenes path cannot converge on, e.g. bdpt or ptracer on a caustic."""
    method = reference_method(spec) if method is None else method
    ref_spp = check_ref_spp(ref_spp)
    seeds = reference_seeds(check_seed(seed))
    # both halves asked at once: when they are chunked, all their chunks are in flight together
    return from_halves(*store.render_all([(spec, method, ref_spp // 2, s) for s in seeds]))


@dataclasses.dataclass
class Convergence:
    """How far :func:`converge_reference` went: the spp reached, its own noise, the gap and their ratio."""
    spp: int
    noise: dict         # {"mse", "relmse"} of the reference against the truth (halves' / 4)
    gap: float          # relMSE of the test image(s) it measures against it (the smallest)
    ratio: float        # noise["relmse"] / gap
    target: float
    cap: int
    capped: bool        # the cap stopped the doubling before the ratio reached the target

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def text(self) -> str:
        """The page's words: the ratio and, when the cap stopped it, the cap."""
        said = f"noise / gap = {100 * self.ratio:.2g} % at {self.spp} spp"
        if self.capped:
            return said + f" (stopped by the cap of {self.cap} spp before {100 * self.target:g} %)"
        return said + f" (≤ {100 * self.target:g} %)"


def _mean(images, weights) -> np.ndarray:
    total = np.zeros(images[0].shape, np.float64)
    for image, w in zip(images, weights):
        total += w * image.astype(np.float64)
    return (total / sum(weights)).astype(np.float32)


def _noise(half_a, half_b) -> dict:
    return {name: float(metrics.METRICS[name].function(half_a, half_b) / 4.0) for name in ("mse", "relmse")}


def converge_reference(render_half: Callable[[str, int, int], Render], ref_spp: int, seed: int,
                       method: str, gap_images, cap: int, target: float = NOISE_TARGET):
    """The reference doubled until its noise ≤ ``target`` × the gap (module doc): (Reference, Convergence).

    ``gap_images``: the test images the reference measures; the gap is the smallest of their
    relMSEs against it. Each step predicts the spp that reaches the target (noise ∝ 1/spp) and
    jumps to the power of two above it, at most ``cap`` (rounded down to a power-of-two multiple
    of ``ref_spp``). Deterministic: the same images give the same levels."""
    ref_spp, cap = check_ref_spp(ref_spp), check_spp(cap)
    half = ref_spp // 2
    renders = {0: [render_half(method, half, s) for s in reference_seeds(check_seed(seed))]}
    top = max(0, int(np.floor(np.log2(max(cap, ref_spp) / ref_spp))))
    while True:
        level = max(renders)
        weights = [half] + [half << (j - 1) for j in range(1, level + 1)]
        a = _mean([renders[j][0].image for j in range(level + 1)], weights)
        b = _mean([renders[j][1].image for j in range(level + 1)], weights)
        image = ((a.astype(np.float64) + b) / 2.0).astype(np.float32)
        noise = _noise(a, b)
        gap = min((float(metrics.METRICS["relmse"].function(image, t)) for t in gap_images), default=float("inf"))
        ratio = noise["relmse"] / gap if gap > 0 else float("inf")
        wanted = level if ratio <= target else level + max(1, int(np.ceil(np.log2(ratio / target))))
        if wanted <= level or level >= top:
            break
        for j in range(level + 1, min(wanted, top) + 1):
            renders[j] = [render_half(method, half << (j - 1), s) for s in level_seeds(seed, j)]
    spp = ref_spp << level
    first = renders[0][0]
    seconds = sum(r.seconds for pair in renders.values() for r in pair)
    provenance = {**first.provenance, "spp": spp, "seeds": [r.seed for pair in renders.values() for r in pair]}
    mean = Render(image, {}, seconds, spp, first.seed, provenance)
    done = Convergence(spp, noise, gap, ratio, target, ref_spp << top, ratio > target)
    return Reference(mean, a, b), done
