r"""Emitter ``cosine_spot``: the lecture's spotlight, I cos^e(φ) / d².

A point x at distance d from the light, at angle φ from the axis, receives
irradiance E = I cos^e(φ) cos θ / d² (θ at the receiver) when φ ≤ φ_max, and
nothing beyond the cutoff φ_max. Unlike Mitsuba's ``spot`` (flat inside
``beam_width``, then falling *linearly in angle* to 0 at ``cutoff_angle``), the
falloff is the cosine power of the lecture and of OpenGL's fixed-function
pipeline (``GL_SPOT_EXPONENT``).

*Behind the light* (φ > 90°, cos φ < 0), where cos^e φ would be negative or
undefined, the falloff is max(cos φ, 0)^e: no light leaves there when e > 0,
whatever the cutoff, and cos^0 φ = 1 everywhere, so with e = 0 light leaves
uniformly in every direction up to the cutoff — a point light, or a point light
with a cone cut out behind it when 90° < φ_max < 180°. A cutoff above 90° therefore
only changes the light for e = 0. (OpenGL allows cutoffs up to 90° and 180°, which
means "a point light"; both agree with this rule.)

It is a delta-position emitter and works in Mitsuba's ``direct`` and ``path``
(``sample_direction``), in ``ptracer`` (``sample_ray``: directions are drawn with
density ∝ the falloff inside the cone, so every light path carries the same power,
the total I ∫ max(cos φ, 0)^e dω over the cone) and in lightgap's ``local``.
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from .errors import InputError
from .params import parse_number

__all__ = ["CosineSpot", "register"]

JIT = dr.is_jit_v(mi.Float)


def _blank(kind):
    """A zero-initialized record; scalar variants construct it directly (``dr.zeros`` refuses)."""
    return dr.zeros(kind) if JIT else kind()


class CosineSpot(mi.Emitter):
    r"""The lecture's spotlight: intensity I cos^e(φ) at angle φ from its axis, up to a cutoff.

    .. pluginparameters::

     * - intensity
       - |spectrum|
       - I, the radiant intensity along the spot's axis, in W/sr. (Default: 1)
     * - exponent
       - |float|
       - e ≥ 0, how quickly the beam fades off-axis: 0 is a point light within the
         cutoff, a large e a narrow beam. (Default: 10)
     * - cutoff_angle
       - |float|
       - φ_max in degrees, in (0, 180]: no light leaves at angles φ > φ_max from the axis;
         beyond 90° light leaves only for e = 0 (see the module). (Default: 90)
     * - position, direction
       - |point|, |vector|
       - Where the light is and where its axis points (not zero). (Default: the origin, +z)
     * - to_world
       - |transform|
       - Instead of ``position`` and ``direction``: the light's frame, its axis the local +z.

    .. code-block:: python

        {"type": "cosine_spot", "position": [0, 2, 0], "direction": [0, -1, 0],
         "intensity": {"type": "rgb", "value": [10, 10, 10]}, "exponent": 20, "cutoff_angle": 60}
    """

    def __init__(self, props: mi.Properties):
        mi.Emitter.__init__(self, props)
        name = f"cosine_spot '{props.id() or 'cosine_spot'}'"
        position, axis = _position_and_axis(props, name)
        self.position = mi.Point3f(*position)                          # where the light is
        self.axis = mi.Vector3f(*axis)                                 # unit axis of the beam
        self.intensity = props.get_emissive_texture("intensity", 1.0)  # I, W/sr on the axis
        exponent = parse_number(props.get("exponent", 10.0), f"{name}: exponent")
        cutoff = parse_number(props.get("cutoff_angle", 90.0), f"{name}: cutoff_angle")
        if not exponent >= 0:
            raise InputError(f"{name}: exponent must be >= 0, got {exponent:g}")
        if not 0 < cutoff <= 180:
            raise InputError(f"{name}: cutoff_angle must lie in (0, 180] degrees, got {cutoff:g}")
        self.e = mi.Float(exponent)                                    # falloff exponent
        self.cos_cutoff = mi.Float(math.cos(math.radians(cutoff)))     # cos φ_max
        dr.make_opaque(self.e, self.cos_cutoff, self.position, self.axis)
        self.m_flags = +mi.EmitterFlags.DeltaPosition                 # Mitsuba's own member

    # -- the falloff ------------------------------------------------------------------

    def _falloff(self, cos_phi: mi.Float) -> mi.Float:
        """max(cos φ, 0)^e, with cos^0 φ = 1 at every φ (drjit's power(0, 0) is NaN)."""
        return dr.select(self.e == 0, 1.0, dr.power(dr.maximum(cos_phi, 0.0), self.e))

    def _intensity(self, si, direction: mi.Vector3f, active) -> mi.Spectrum:
        """I · falloff(φ) for light leaving along ``direction`` (unit, world space); 0 outside the cone."""
        cos_phi = dr.dot(direction, self.axis)
        inside = active & (cos_phi >= self.cos_cutoff)
        return dr.select(inside, self.intensity.eval(si, inside) * self._falloff(cos_phi), 0.0)

    def _cos_lower(self) -> mi.Float:
        """Lowest cos φ that carries light: the cutoff's, or 0 (90°) when e > 0."""
        return dr.select(self.e == 0, self.cos_cutoff, dr.maximum(self.cos_cutoff, 0.0))

    # -- Mitsuba's emitter interface -----------------------------------------------------

    def sample_direction(self, it, sample, active=True):
        """A direction to the light from ``it``: the delta position, weight I cos^e φ / d². See
        :meth:`mitsuba.Emitter.sample_direction`."""
        to_light = self.position - it.p
        dist2 = dr.squared_norm(to_light)
        dist = dr.sqrt(dist2)
        d = to_light / dist
        ds = _blank(mi.DirectionSample3f)
        ds.p = self.position
        ds.n = mi.Vector3f(0)
        ds.uv = mi.Point2f(0)
        ds.time = it.time
        ds.pdf = 1.0
        ds.delta = True
        ds.emitter = mi.EmitterPtr(self) if JIT else self
        ds.d = d
        ds.dist = dist
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wavelengths = it.wavelengths
        # E = I cos^e(φ) / d², φ the angle of the leaving direction -d to the axis
        weight = self._intensity(si, -d, active) / dist2
        return ds, mi.Spectrum(weight)

    def pdf_direction(self, it, ds, active=True):
        """0: a point light is a delta in position, never hit by chance. See
        :meth:`mitsuba.Emitter.pdf_direction`."""
        return mi.Float(0.0)

    def eval_direction(self, it, ds, active=True):
        """I cos^e φ / d² towards ``it`` along ``ds``. See :meth:`mitsuba.Emitter.eval_direction`."""
        si = dr.zeros(mi.SurfaceInteraction3f)
        return mi.Spectrum(self._intensity(si, -ds.d, active) / dr.squared_norm(ds.p - it.p))

    def eval(self, si, active=True):
        """0: a ray never hits a point light. See :meth:`mitsuba.Emitter.eval`."""
        return mi.Spectrum(0.0)

    def sample_position(self, time, sample, active=True):
        """The light's one position, a delta (pdf 1, weight 1). See
        :meth:`mitsuba.Endpoint.sample_position`."""
        ps = _blank(mi.PositionSample3f)
        ps.p = self.position
        ps.time = time
        ps.pdf = 1.0
        ps.delta = True
        return ps, mi.Float(1.0)

    def pdf_position(self, ps, active=True):
        """0: a delta position. See :meth:`mitsuba.Endpoint.pdf_position`."""
        return mi.Float(0.0)

    def sample_ray(self, time, wavelength_sample, sample2, sample3, active=True):
        """A ray leaving the light, cos φ drawn ∝ cos^e φ inside the cutoff (light tracing). See
        :meth:`mitsuba.Endpoint.sample_ray`."""
        # cos φ from the inverse CDF of the density ∝ cos^e φ on [c, 1], c = the lowest lit cos φ:
        #   cos φ = (c^(e+1) + u (1 − c^(e+1)))^(1/(e+1)),  pdf = (e+1) cos^e φ / (2π (1 − c^(e+1)))
        # (for e = 0, c may be negative and the power of a negative base is NaN: the linear form)
        e1 = self.e + 1.0
        c = self._cos_lower()
        low = dr.select(self.e == 0, c, dr.power(c, e1))                  # c^(e+1)
        u = low + sample3.x * (1.0 - low)
        cos_phi = dr.select(self.e == 0, u, dr.power(u, 1.0 / e1))
        sin_phi = dr.safe_sqrt(1.0 - cos_phi * cos_phi)
        s, co = dr.sincos(dr.two_pi * sample3.y)
        local = mi.Vector3f(sin_phi * co, sin_phi * s, cos_phi)
        direction = mi.Frame3f(self.axis).to_world(local)
        wavelengths, spectral_weight = self.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f),
                                                               wavelength_sample, active)
        # weight = I cos^e φ / pdf = I · 2π (1 − c^(e+1)) / (e+1), the same for every ray
        weight = spectral_weight * (dr.two_pi * (1.0 - low) / e1)
        ray = mi.Ray3f(self.position, direction, time, wavelengths)
        return ray, mi.Spectrum(dr.select(active, weight, 0.0))

    def sample_wavelengths(self, si, sample, active=True):
        """Wavelengths and their weight, I / pdf (in RGB variants: no wavelengths, weight I)."""
        wavelength_type = type(si.wavelengths)      # Color0f in RGB variants, 4 channels in spectral
        n = dr.size_v(wavelength_type)
        shifted = wavelength_type([dr.fmod(sample + k / n, 1.0) for k in range(n)]) if n else \
            dr.zeros(wavelength_type)
        return self.intensity.sample_spectrum(si, shifted, active)

    def bbox(self):
        """The degenerate box at the light's position. See :meth:`mitsuba.Emitter.bbox`."""
        p = mi.ScalarPoint3f(dr.slice(self.position)) if dr.width(self.position) else mi.ScalarPoint3f(0)
        return mi.ScalarBoundingBox3f(p, p)

    def traverse(self, callback):
        """Exposes ``intensity`` (differentiable) and ``exponent``. See :meth:`mitsuba.Object.traverse`."""
        callback.put("intensity", self.intensity, +mi.ParamFlags.Differentiable)
        callback.put("exponent", self.e, +mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys=None):
        """Keeps the exponent opaque, so a new value changes no kernel. See
        :meth:`mitsuba.Object.parameters_changed`."""
        dr.make_opaque(self.e)

    def to_string(self):
        """A one-line description. See :meth:`mitsuba.Object.to_string`."""
        return (f"CosineSpot[position={self.position}, axis={self.axis}, "
                f"exponent={self.e}, cos_cutoff={self.cos_cutoff}]")


def _position_and_axis(props: mi.Properties, name: str):
    """The light's position and unit axis (floats) from ``to_world`` or ``position``/``direction``."""
    if "to_world" in props:
        # read the matrix, whatever its precision (Properties hold double transforms, and '@' of a
        # double transform with a float vector treats the vector as a point)
        m = np.array(props.get("to_world").matrix, dtype=np.float64)
        position, axis = m[:3, 3], m[:3, 2]
        what = "to_world's z axis"
    else:
        position = np.array(props.get("position", mi.ScalarPoint3f(0, 0, 0)), dtype=np.float64).reshape(-1)
        axis = np.array(props.get("direction", mi.ScalarVector3f(0, 0, 1)), dtype=np.float64).reshape(-1)
        what = "direction"
    if not np.all(np.isfinite(position)):
        raise InputError(f"{name}: position must be finite, got {_vector(position)}")
    length = float(np.linalg.norm(axis))
    if not (length > 0 and math.isfinite(length)):
        raise InputError(f"{name}: {what} must be a non-zero finite vector, got {_vector(axis)}")
    return [float(c) for c in position], [float(c) for c in axis / length]


def _vector(v) -> str:
    return "(" + ", ".join(f"{float(c):g}" for c in v) + ")"


def register() -> None:
    mi.register_emitter("cosine_spot", lambda props: CosineSpot(props))
