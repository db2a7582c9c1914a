r"""The diffuse stand-in of a material: its hemispherical reflectance, measured by sampling its BSDF.

Radiosity treats every surface as Lambertian. For a diffuse BSDF its albedo is exact
(``eval_diffuse_reflectance``, textures included). For any other BSDF that value is not an
albedo (Mitsuba returns about 25 for ``roughconductor`` and ``roughdielectric``), so the
stand-in's ρ is the material's *bi-hemispherical reflectance*: the share of a uniform incident
radiance that it reflects back into the same hemisphere,

.. math:: ρ = \frac{1}{π} \int_{H^2} \int_{H^2} f(ω_i, ω_o) \cos θ_i \cos θ_o \, dω_o \, dω_i
           = \int_0^1 ρ_{dh}(μ) \, 2μ \, dμ ,

the directional albedo ρ_dh(μ) averaged over incidence cosines μ with weight 2μ (the incidence
a diffuse environment gives). It is estimated once per material and side: μ = √u over
:data:`INCIDENCES` stratified u (azimuth φ stratified as well), and at each incidence
:data:`SAMPLES` draws of ``bsdf.sample``; ρ is the mean of the sample weight f cos θ_o / pdf over
all draws, a draw that leaves through the surface (transmission) counting 0. A material with only
delta lobes (``conductor``, ``dielectric``) is black: a mirror reflects nothing diffusely.

Where the BSDF's own ``eval_diffuse_reflectance`` agrees with its sampled diffuse lobes (to
:data:`AGREEMENT`: our ``phong``'s k_d), that reflectance is kept, textures included, and only the
non-diffuse lobes' albedo is added from sampling. Each material's class is recorded
(:class:`StandIn`): ``diffuse`` (its own albedo), ``sampled`` (the estimate above) or ``delta`` (black).
"""

from __future__ import annotations

import dataclasses
import math

import drjit as dr
import mitsuba as mi
import numpy as np

INCIDENCES = 64          # stratified incidence directions (cosine-weighted)
SAMPLES = 1024           # BSDF samples per incidence
KINDS = ("diffuse", "sampled", "delta")


# eval_diffuse_reflectance is trusted (and its texture followed) where it agrees with the sampled
# diffuse lobes to this much: true for phong's k_d, false for a rough conductor's ~25
AGREEMENT = 0.01


@dataclasses.dataclass
class StandIn:
    """How a material became diffuse: ``kind`` (one of :data:`KINDS`) and, unless diffuse, its ρ.
    ``textured``: ρ = the BSDF's own (textured) diffuse reflectance + ``albedo``, the sampled
    albedo of its non-diffuse lobes (a phong with k_s > 0); else ρ = ``albedo`` everywhere."""
    kind: str
    albedo: tuple | None = None
    textured: bool = False


def classify(bsdf) -> str:
    """``diffuse`` (only diffuse lobes), ``delta`` (only delta lobes) or ``sampled`` (anything else)."""
    flags = bsdf.flags()
    smooth = mi.has_flag(flags, mi.BSDFFlags.Smooth)
    glossy = mi.has_flag(flags, mi.BSDFFlags.Glossy)
    delta = mi.has_flag(flags, mi.BSDFFlags.Delta) or mi.has_flag(flags, mi.BSDFFlags.Delta1D)
    if not smooth:
        return "delta"
    return "sampled" if glossy or delta else "diffuse"


def hemispherical_reflectance(bsdf, back: bool = False, uv=(0.5, 0.5), lobes=None) -> np.ndarray:
    """ρ (3,) of ``bsdf`` at the texture point ``uv``, seen from its front (or, with ``back``, its back);
    ``lobes`` (mi.BSDFFlags) restricts the sampling to those lobes."""
    lanes = INCIDENCES * SAMPLES
    lane = dr.arange(mi.UInt32, lanes)
    incidence = lane // SAMPLES
    rng = mi.PCG32(lanes, 0x5EED, mi.UInt64(lane))
    # incidence: stratified in (μ², φ) over an 8 × 8 grid of cells, jittered
    side = int(math.isqrt(INCIDENCES))
    cell_u = mi.Float(incidence // side) + rng.next_float32()
    cell_v = mi.Float(incidence % side) + rng.next_float32()
    wi = mi.warp.square_to_cosine_hemisphere(mi.Point2f(cell_u / side, cell_v / side))
    # BSDFs work in the local shading frame (n = +z); the back side is seen from z < 0
    si = dr.zeros(mi.SurfaceInteraction3f, lanes)
    si.n = mi.Normal3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(wi.x, wi.y, -wi.z if back else wi.z)
    si.uv = mi.Point2f(*uv)
    ctx = mi.BSDFContext()
    if lobes is not None:
        ctx.type_mask = +lobes
    bs, weight = bsdf.sample(ctx, si, rng.next_float32(), mi.Point2f(rng.next_float32(), rng.next_float32()))
    reflected = (bs.pdf > 0) & (bs.wo.z * si.wi.z > 0)
    weight = dr.select(reflected & dr.all(dr.isfinite(weight)), weight, 0.0)
    values = np.array(weight, dtype=np.float64).reshape(3, -1).T
    return np.clip(values.mean(axis=0), 0.0, 1.0)


def stand_in(bsdf, back: bool = False) -> StandIn:
    """The diffuse stand-in of ``bsdf`` for one side (ρ measured unless the BSDF is diffuse)."""
    kind = classify(bsdf)
    if kind == "diffuse":
        return StandIn(kind)
    if kind == "delta":
        return StandIn(kind, (0.0, 0.0, 0.0))
    total = hemispherical_reflectance(bsdf, back)
    if mi.has_flag(bsdf.flags(), mi.BSDFFlags.Diffuse):
        diffuse = hemispherical_reflectance(bsdf, back, lobes=mi.BSDFFlags.Diffuse)
        if np.allclose(_own_diffuse(bsdf, back), diffuse, atol=AGREEMENT):
            rest = hemispherical_reflectance(bsdf, back, lobes=mi.BSDFFlags.Glossy | mi.BSDFFlags.Delta)
            if not rest.any():
                return StandIn("diffuse")          # glossy lobes that reflect nothing (phong with k_s = 0)
            return StandIn(kind, tuple(float(x) for x in rest), textured=True)
    return StandIn(kind, tuple(float(x) for x in total))


def _own_diffuse(bsdf, back: bool) -> np.ndarray:
    """``eval_diffuse_reflectance`` (3,) at the texture point where :func:`hemispherical_reflectance` samples."""
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.n, si.sh_frame = mi.Normal3f(0, 0, 1), mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi, si.uv = mi.Vector3f(0, 0, -1 if back else 1), mi.Point2f(0.5, 0.5)
    return np.array(bsdf.eval_diffuse_reflectance(si), dtype=np.float64).reshape(-1)[:3] * np.ones(3)
