r"""Atmospheric attenuation for the ``local`` integrator: Beer–Lambert through the scene's media,
and the classic graphics fog term.

The scene describes its media as Mitsuba's ``volpath`` reads them: a ``homogeneous`` medium
(extinction σ_t, albedo, phase function) on the sensor (``"medium"``) and on shapes' ``interior``
/ ``exterior``, whose boundaries carry a ``null`` BSDF. ``local`` reads the *same* media:

- along the camera ray, through up to :data:`MAX_BOUNDARIES` null-BSDF boundaries (switching
  medium at each, as volpath does), to the first surface, the optical depth
  τ = Σ σ_t,k d_k; the surface's light is multiplied by the transmittance T = e^{−τ};
- along every shadow ray, the same through the boundaries to the light: the light arriving is
  L_light e^{−τ_shadow} (an opaque surface on the way still blocks it).

Light *scattered into* the ray by the medium (the glow of a beam, light shafts) is missing:
that is the gap to ``volpath``. OpenGL's fog term fakes it with one constant colour,

    C = f C_surface + (1 − f) C_fog,

with the option ``fog``: ``exp`` f = e^{−τ} (the transmittance itself), ``exp2``
f = e^{−τ²}, ``linear`` f = max(0, 1 − τ/τ_end) (``fog_end`` = τ_end). The camera attenuation is
f then (OpenGL's model), the shadow rays keep Beer–Lambert. ``fog_colour`` (C_fog, one number or
r,g,b) defaults to 0. A miss inside a medium has τ = ∞: f = 0, the pixel is C_fog.

Only homogeneous media are supported (a heterogeneous one is refused in one line). Whitted
recursion through mirrors and glass does not attenuate.

Reference: OpenGL 1.x ``glFog`` (GL_EXP, GL_EXP2, GL_LINEAR); M. Pharr, W. Jakob, G. Humphreys,
*Physically Based Rendering*, 4th ed., ch. 11 (transmittance, Beer's law).
"""

from __future__ import annotations

import dataclasses
import math

import drjit as dr
import mitsuba as mi

from .errors import InputError
from .params import parse_number
from .spectrum import Light

__all__ = ["camera", "crossings", "FAR", "Fog", "fog_factor", "FOG_MODES", "in_scene", "MAX_BOUNDARIES",
           "scene_has_media", "shadow"]

FOG_MODES = ("none", "exp", "exp2", "linear")
MAX_BOUNDARIES = 4           # null-BSDF crossings followed per ray (a slab or a sphere needs 2)
FAR = 1e30                   # the length of a ray that leaves the scene (τ = σ_t · FAR ≈ ∞)
JIT = dr.is_jit_v(mi.Float)


@dataclasses.dataclass
class Fog:
    """The ``local`` integrator's fog options."""
    mode: str = "none"
    colour: Light = None     # C_fog
    end: float = 2.0         # τ_end of linear fog

    @classmethod
    def from_props(cls, props, owner: str) -> "Fog":
        mode = str(props.get("fog", "none"))
        if mode not in FOG_MODES:
            raise InputError(f"{owner}: unknown fog '{mode}' (valid: {', '.join(FOG_MODES)})")
        colour = props.get("fog_colour", 0.0)
        if not isinstance(colour, (str, int, float)):
            colour = list(colour)
        end = float(props.get("fog_end", 2.0))
        if not (end > 0 and math.isfinite(end)):
            raise InputError(f"{owner}: fog_end must be a positive optical depth, got {end:g}")
        rgb = parse_number(colour, f"{owner}: fog_colour", "rgb")
        if min(rgb) < 0:                # a colour of light: a negative one would subtract radiance
            raise InputError(f"{owner}: fog_colour must be >= 0 in every channel, got {colour!r}")
        return cls(mode, Light(rgb), end)


def scene_has_media(scene) -> bool:
    """Whether any sensor or shape of ``scene`` has a medium (refuses heterogeneous ones)."""
    media = [s.get_medium() for s in scene.sensors()]
    for shape in scene.shapes():
        media += [shape.interior_medium(), shape.exterior_medium()]
    media = [m for m in media if m is not None]
    for m in media:
        if not m.is_homogeneous():
            raise InputError(f"local integrator: medium '{m.id()}' is not homogeneous; local attenuation "
                             f"supports homogeneous media only (render it with volpath)")
    return bool(media)


_SEEN: list = []          # (scene, has media, crossings) of the last scenes asked about
_SEEN_MAX = 8


def _facts(scene) -> tuple[bool, int]:
    """(has media, crossings) of ``scene``, remembered by identity: the entry holds the scene, so
    its id cannot be reused by another scene while remembered (ids of freed objects are)."""
    for seen, present, count in _SEEN:
        if seen is scene:
            return present, count
    nulls = sum(1 for shape in scene.shapes()
                if shape.bsdf() is not None and mi.has_flag(shape.bsdf().flags(), mi.BSDFFlags.Null))
    entry = (scene, scene_has_media(scene), min(2 * nulls, MAX_BOUNDARIES))
    _SEEN.insert(0, entry)
    del _SEEN[_SEEN_MAX:]
    return entry[1], entry[2]


def in_scene(scene) -> bool:
    """Whether ``scene`` has a medium (remembered; see :func:`scene_has_media`)."""
    return _facts(scene)[0]


def crossings(scene) -> int:
    """How many null-BSDF boundaries a ray may cross here: two per null shape (a slab, a sphere),
    at most MAX_BOUNDARIES; 0 when there are none, so a medium that fills the scene costs one
    ray per segment, as without it."""
    return _facts(scene)[1]


def _sigma_t(medium, si, active) -> mi.Spectrum:
    """σ_t of ``medium`` (a MediumPtr, None where there is none) at the wavelengths of ``si``."""
    if not JIT and medium is None:
        return mi.Spectrum(0.0)
    mei = dr.zeros(mi.MediumInteraction3f)
    mei.p = si.p
    mei.wavelengths = si.wavelengths
    has = active & (medium != None) if JIT else active   # noqa: E711 (a pointer array compare)
    _, _, sigma_t = medium.get_scattering_coefficients(mei, has)
    return dr.select(has, sigma_t, 0.0)


def _crosses(si, active):
    """The hit is a null-BSDF boundary a ray passes through (volpath's medium interfaces)."""
    if not JIT and not si.is_valid():
        return False
    bsdf = si.bsdf()
    if not JIT and bsdf is None:
        return False
    return active & si.is_valid() & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Null)


def camera(scene, ray, si, medium, fog: Fog, flags, active):
    """Follow the camera ray through null boundaries to its first surface.

    Returns (si at that surface, f: the factor on the surface's light, the fog term
    (1 − f) C_fog, the medium the surface lies in)."""
    ray = mi.Ray3f(ray)
    medium = mi.MediumPtr(medium) if JIT else medium
    tau = mi.Spectrum(0.0)
    start = mi.Point3f(ray.o)        # where the current segment starts (lengths from points: a
    for _ in range(crossings(scene)):  # spawned ray's offset origin would shorten each by ~1e-4)
        crossing = _crosses(si, active)
        if not JIT and not crossing:
            break
        tau[crossing] = tau + _sigma_t(medium, si, crossing) * dr.norm(si.p - start)
        start[crossing] = si.p
        if JIT:
            medium[crossing & si.is_medium_transition()] = si.target_medium(ray.d)
        elif si.is_medium_transition():
            medium = si.target_medium(ray.d)
        ray[crossing] = si.spawn_ray(ray.d)
        si[crossing] = scene.ray_intersect(ray, ray_flags=flags, coherent=True, active=crossing)
    length = dr.select(si.is_valid(), dr.norm(si.p - start), FAR)
    tau += _sigma_t(medium, si, active) * length
    f = fog_factor(fog, tau)
    haze = (1.0 - f) * fog.colour.eval(si, active) if fog.colour else mi.Spectrum(0.0)
    return si, f, dr.select(active, haze, 0.0), medium


def fog_factor(fog: Fog, tau):
    """OpenGL's fog factor f from the optical depth τ (per channel)."""
    if fog.mode == "exp2":
        return dr.exp(-dr.square(tau))
    if fog.mode == "linear":
        return dr.clip(1.0 - tau / fog.end, 0.0, 1.0)
    return dr.exp(-tau)           # none and exp: Beer–Lambert


def shadow(scene, si, target, medium, active, opaque_blocks: bool = True):
    """Transmittance from ``si`` to the point ``target`` through null boundaries and media:
    e^{−τ}, and 0 where an opaque surface lies between (if ``opaque_blocks``)."""
    medium = mi.MediumPtr(medium) if JIT else medium
    ray = si.spawn_ray_to(target)
    if crossings(scene) == 0:        # one medium all the way: one occlusion ray and e^{−σ_t d}
        transmittance = dr.exp(-_sigma_t(medium, si, active) * dr.norm(target - si.p))
        if opaque_blocks:
            transmittance = dr.select(scene.ray_test(ray, active), 0.0, transmittance)
        return dr.select(active, transmittance, 0.0)
    transmittance = mi.Spectrum(1.0)
    going = mi.Bool(active)
    start = mi.Point3f(si.p)
    for _ in range(crossings(scene) + 1):
        hit = scene.ray_intersect(ray, active=going)
        length = dr.norm(dr.select(hit.is_valid(), hit.p, target) - start)
        start[going & hit.is_valid()] = hit.p
        transmittance[going] = transmittance * dr.exp(-_sigma_t(medium, si, going) * length)
        crossing = _crosses(hit, going)
        if opaque_blocks:
            blocked = going & hit.is_valid() & (crossing ^ True)
            transmittance[blocked] = 0.0
        if not JIT:
            if not crossing:
                break
            if hit.is_medium_transition():
                medium = hit.target_medium(ray.d)
        else:
            medium[crossing & hit.is_medium_transition()] = hit.target_medium(ray.d)
        ray[crossing] = hit.spawn_ray_to(target)
        going &= crossing
    return dr.select(active, transmittance, 0.0)
