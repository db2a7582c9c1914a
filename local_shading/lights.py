r"""Emitter ``cosine_spot``: the lecture's spotlight, I cos^e(φ) / d².

Plugin parameters
-----------------
``intensity`` (RGB, W/sr, default 1)
    I, the radiant intensity along the spot's axis.
``exponent`` (float ≥ 0, default 10)
    e, how quickly the beam fades off-axis: 0 is a point light (within the cutoff),
    large e a narrow beam.
``cutoff_angle`` (degrees in (0, 180], default 90)
    φ_max: no light leaves at angles φ > φ_max from the axis.
``position`` and ``direction`` (3 floats each), or ``to_world``
    Where the light is and where its axis points (default: at the origin, along +z).

A point x at distance d from the light, at angle φ from the axis, receives
irradiance E = I cos^e(φ) cos θ / d² (θ at the receiver). Unlike Mitsuba's
``spot`` (flat inside ``beam_width``, then falling *linearly in angle* to 0 at
``cutoff_angle``), the falloff is the cosine power of the lecture and of
OpenGL's fixed-function pipeline (``GL_SPOT_EXPONENT``).

It is a delta-position emitter and works in Mitsuba's ``direct`` and ``path``
(``sample_direction``), in ``ptracer`` (``sample_ray``: directions are drawn with
density ∝ cos^e φ inside the cone, so every light path carries the same power)
and in lightgap's ``local``.

.. code-block:: python

    {"type": "cosine_spot", "position": [0, 2, 0], "direction": [0, -1, 0],
     "intensity": {"type": "rgb", "value": [10, 10, 10]}, "exponent": 20, "cutoff_angle": 60}
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from .errors import InputError

JIT = dr.is_jit_v(mi.Float)


def _blank(kind):
    """A zero-initialized record; scalar variants construct it directly (``dr.zeros`` refuses)."""
    return dr.zeros(kind) if JIT else kind()


class CosineSpot(mi.Emitter):
    def __init__(self, props: mi.Properties):
        mi.Emitter.__init__(self, props)
        name = props.id() or "cosine_spot"
        if "to_world" in props:
            to_world = props.get("to_world")
        else:
            position = props.get("position", mi.ScalarPoint3f(0, 0, 0))
            direction = props.get("direction", mi.ScalarVector3f(0, 0, 1))
            if dr.norm(mi.ScalarVector3f(direction)) == 0:
                raise InputError(f"cosine_spot '{name}': direction must not be zero")
            target = mi.ScalarPoint3f(position) + mi.ScalarVector3f(direction)
            up = mi.ScalarVector3f(0, 1, 0) if abs(dr.normalize(mi.ScalarVector3f(direction)).y) < 0.99 \
                else mi.ScalarVector3f(1, 0, 0)
            to_world = mi.ScalarTransform4f().look_at(origin=position, target=target, up=up)
        # read the matrix, whatever its precision (Properties hold double transforms, and '@' of a
        # double transform with a float vector treats the vector as a point)
        m = np.array(to_world.matrix, dtype=np.float64)
        axis = m[:3, 2] / np.linalg.norm(m[:3, 2])
        self.m_position = mi.Point3f(*(float(c) for c in m[:3, 3]))
        self.m_axis = mi.Vector3f(*(float(c) for c in axis))
        self.m_intensity = props.get_emissive_texture("intensity", 1.0)
        exponent = float(props.get("exponent", 10.0))
        cutoff = float(props.get("cutoff_angle", 90.0))
        if not exponent >= 0:
            raise InputError(f"cosine_spot '{name}': exponent must be >= 0, got {exponent:g}")
        if not 0 < cutoff <= 180:
            raise InputError(f"cosine_spot '{name}': cutoff_angle must lie in (0, 180] degrees, got {cutoff:g}")
        self.m_exponent = mi.Float(exponent)
        self.m_cos_cutoff = mi.Float(math.cos(math.radians(cutoff)))
        dr.make_opaque(self.m_exponent, self.m_cos_cutoff, self.m_position, self.m_axis)
        self.m_flags = +mi.EmitterFlags.DeltaPosition

    # -- the falloff ------------------------------------------------------------------

    def _intensity(self, si, direction: mi.Vector3f, active) -> mi.Spectrum:
        """I cos^e(φ) for light leaving along ``direction`` (unit, world space); 0 outside the cone."""
        cos_phi = dr.dot(direction, self.m_axis)
        inside = active & (cos_phi >= self.m_cos_cutoff) & (cos_phi > 0)
        falloff = dr.power(dr.maximum(cos_phi, 0.0), self.m_exponent)
        return dr.select(inside, self.m_intensity.eval(si, inside) * falloff, 0.0)

    def _cos_lower(self) -> mi.Float:
        """Lowest cos φ that carries light: the cutoff, or 0 where cos^e turns negative."""
        return dr.maximum(self.m_cos_cutoff, 0.0)

    # -- Mitsuba's emitter interface -----------------------------------------------------

    def sample_direction(self, it, sample, active=True):
        to_light = self.m_position - it.p
        dist2 = dr.squared_norm(to_light)
        dist = dr.sqrt(dist2)
        d = to_light / dist
        ds = _blank(mi.DirectionSample3f)
        ds.p = self.m_position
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
        return mi.Float(0.0)

    def eval_direction(self, it, ds, active=True):
        si = dr.zeros(mi.SurfaceInteraction3f)
        return mi.Spectrum(self._intensity(si, -ds.d, active) / dr.squared_norm(ds.p - it.p))

    def eval(self, si, active=True):
        return mi.Spectrum(0.0)

    def sample_position(self, time, sample, active=True):
        ps = _blank(mi.PositionSample3f)
        ps.p = self.m_position
        ps.time = time
        ps.pdf = 1.0
        ps.delta = True
        return ps, mi.Float(1.0)

    def pdf_position(self, ps, active=True):
        return mi.Float(0.0)

    def sample_ray(self, time, wavelength_sample, sample2, sample3, active=True):
        # cos φ from the inverse CDF of the density ∝ cos^e φ on [c, 1], c = cos φ_max:
        #   cos φ = (c^(e+1) + u (1 − c^(e+1)))^(1/(e+1)),  pdf = (e+1) cos^e φ / (2π (1 − c^(e+1)))
        e1 = self.m_exponent + 1.0
        low = dr.power(self._cos_lower(), e1)
        cos_phi = dr.power(low + sample3.x * (1.0 - low), 1.0 / e1)
        sin_phi = dr.safe_sqrt(1.0 - cos_phi * cos_phi)
        s, c = dr.sincos(dr.two_pi * sample3.y)
        local = mi.Vector3f(sin_phi * c, sin_phi * s, cos_phi)
        direction = mi.Frame3f(self.m_axis).to_world(local)
        wavelengths, spectral_weight = self.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f),
                                                               wavelength_sample, active)
        # weight = I cos^e φ / pdf = I · 2π (1 − c^(e+1)) / (e+1), the same for every ray
        weight = spectral_weight * (dr.two_pi * (1.0 - low) / e1)
        ray = mi.Ray3f(self.m_position, direction, time, wavelengths)
        return ray, mi.Spectrum(dr.select(active, weight, 0.0))

    def sample_wavelengths(self, si, sample, active=True):
        """Wavelengths and their weight, I / pdf (in RGB variants: no wavelengths, weight I)."""
        wavelength_type = type(si.wavelengths)      # Color0f in RGB variants, 4 channels in spectral
        n = dr.size_v(wavelength_type)
        shifted = wavelength_type([dr.fmod(sample + k / n, 1.0) for k in range(n)]) if n else \
            dr.zeros(wavelength_type)
        return self.m_intensity.sample_spectrum(si, shifted, active)

    def bbox(self):
        p = mi.ScalarPoint3f(dr.slice(self.m_position)) if dr.width(self.m_position) else mi.ScalarPoint3f(0)
        return mi.ScalarBoundingBox3f(p, p)

    def traverse(self, callback):
        callback.put("intensity", self.m_intensity, +mi.ParamFlags.Differentiable)
        callback.put("exponent", self.m_exponent, +mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys=None):
        dr.make_opaque(self.m_exponent)

    def to_string(self):
        return (f"CosineSpot[position={self.m_position}, axis={self.m_axis}, "
                f"exponent={self.m_exponent}, cos_cutoff={self.m_cos_cutoff}]")


def register() -> None:
    mi.register_emitter("cosine_spot", lambda props: CosineSpot(props))
