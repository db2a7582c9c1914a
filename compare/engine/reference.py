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

__all__ = ["check_ref_spp", "from_halves", "Reference", "reference", "REFERENCE_METHOD", "reference_method",
           "REFERENCE_SEED_OFFSET", "reference_seeds", "render_reference", "SEED_RANGE"]

REFERENCE_METHOD = "path"
REFERENCE_SEED_OFFSET = 1_000_003   # the reference never shares random numbers with a test render
SEED_RANGE = 2 ** 32                # Mitsuba's seeds are 32-bit: the offsets wrap around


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
