r"""BSDF ``phong``: the lecture's Phong and Blinn-Phong reflection models.

Plugin parameters
-----------------
``diffuse_reflectance`` (RGB or texture, default 0.5)
    k_d, the fraction of light scattered diffusely, per colour channel.
``specular_reflectance`` (RGB or texture, default 0.2)
    k_s, the strength of the specular highlight.
``exponent`` (float > 0, default 30)
    n, the shininess: larger n gives a smaller, sharper highlight.
``ambient_reflectance`` (RGB or texture, default: the diffuse reflectance)
    k_a, read only by the ``local`` integrator's ambient term
    (``eval_attribute_3("ambient_reflectance", si)``); no light transport uses it.
``lobe`` (``"phong"`` or ``"blinn"``, default ``"phong"``)
    ``phong``: cos α = max(R·E, 0) with R = 2N(N·L) − L, the mirror of the light direction;
    ``blinn``: cos α = max(N·H, 0) with the half vector H = normalize(L + E).
``normalized`` (bool, default true)
    true: energy-conserving; false: the lecture's formula as written.

The two modes, with θ_i the light's angle to the normal (Mitsuba's ``eval``
returns f · cos θ_i)::

    normalized, phong:  f = k_d / π + k_s (n + 2) / (2π) cos^n α
    normalized, blinn:  f = k_d / π + k_s C_blinn(n)     cos^n α
    classic (either):   f · cos θ_i = k_d cos θ_i + k_s cos^n α

*Normalized.* (n + 2)/(2π) makes the Phong lobe's directional albedo exactly
k_s at normal incidence and less elsewhere (the lobe is clipped by the horizon
and weighted by cos θ), so the model conserves energy whenever k_d + k_s ≤ 1.
For Blinn-Phong the popular (n + 8)/(8π) is an approximation whose albedo exceeds
k_s by up to 7 %; here C_blinn(n) is the exact constant that makes the albedo at
normal incidence equal to k_s (:func:`blinn_normalization`, closed form), and
the albedo is lower at every other angle (tested). Both normalized lobes are
reciprocal: f(wi, wo) = f(wo, wi).

*Classic.* With a point light of intensity I at distance d it gives exactly
k_d I cos θ / d² + k_s I cos^n α / d², the lecture's picture. It is neither
energy conserving (its diffuse albedo is π k_d) nor reciprocal; the compare
engine warns when a global method renders it.

*Energy check.* In normalized mode, k_d and k_s must lie in [0, 1] and
max(k_d) + max(k_s) ≤ 1 (maxima over channels and texels): otherwise loading
*refuses* with an error naming the parameter, rather than silently scaling —
a comparison against the path tracer is only fair for a physical material.

*Sides.* Like Mitsuba's ``diffuse`` and ``roughplastic``, the BSDF is one-sided:
it is black unless both directions lie above the surface (cos θ > 0 in the local
frame). Wrap it in Mitsuba's ``twosided`` for a two-sided material.

*Sampling.* The lobe is chosen with probability ∝ luminance (k_d vs k_s); the
diffuse lobe is cosine-weighted, the Phong lobe is sampled with density
(n + 1)/(2π) cos^n α around R, the Blinn lobe samples H with that density around
N and reflects wi about it. ``pdf`` is the mixture of both densities.

Reference: B. T. Phong, "Illumination for computer generated pictures", CACM
18(6), 1975; J. F. Blinn, "Models of light reflection for computer synthesized
pictures", SIGGRAPH 1977; E. P. Lafortune and Y. D. Willems, "Using the modified
Phong reflectance model for physically based rendering", KU Leuven CW197, 1994.

.. code-block:: python

    {"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": [0.6, 0.1, 0.1]},
     "specular_reflectance": 0.3, "exponent": 50, "lobe": "blinn"}
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi

from .errors import InputError

LOBES = ("phong", "blinn")
JIT = dr.is_jit_v(mi.Float)


def blinn_normalization(exponent: float) -> float:
    r"""C_blinn(n): the constant that makes ∫ C cos^n θ_h cos θ_o dω_o = 1 at normal incidence.

    At normal incidence θ_h = θ_o / 2; with u = cos(θ_o/2) the integral is
    2π · 4 [2u^{n+4}/(n+4) − u^{n+2}/(n+2)] from u = 1/√2 to 1.

    Parameters: ``exponent`` n > 0. Returns C_blinn(n) in 1/sr; → n/(8π) for large n.
    """
    n = float(exponent)

    def antiderivative(u: float) -> float:
        return 2.0 * u ** (n + 4) / (n + 4) - u ** (n + 2) / (n + 2)

    integral = 2.0 * math.pi * 4.0 * (antiderivative(1.0) - antiderivative(math.sqrt(0.5)))
    return 1.0 / integral


def _max_value(texture) -> float:
    """Largest value of a texture over channels and texels (Mitsuba's ``Texture.max``).

    Procedural textures (``checkerboard``, ...) have no ``max``; they are evaluated on a
    grid of uv instead (128x128; 16x16 in scalar variants, one lookup at a time)."""
    try:
        return float(texture.max())
    except RuntimeError:
        pass
    n = 128 if JIT else 16
    if not JIT:
        si = dr.zeros(mi.SurfaceInteraction3f)
        values = []
        for i in range(n * n):
            si.uv = mi.Point2f((i % n + 0.5) / n, (i // n + 0.5) / n)
            values.append(max(texture.eval(si)))
        return float(max(values))
    si = dr.zeros(mi.SurfaceInteraction3f, n * n)
    index = dr.arange(mi.UInt32, n * n)
    si.uv = mi.Point2f((mi.Float(index % n) + 0.5) / n, (mi.Float(index // n) + 0.5) / n)
    return float(dr.max(dr.max(texture.eval(si), axis=0), axis=None)[0])


class Phong(mi.BSDF):
    def __init__(self, props: mi.Properties):
        mi.BSDF.__init__(self, props)
        self.name = props.id() or "phong"
        self.m_diffuse = props.get_texture("diffuse_reflectance", 0.5)
        self.m_specular = props.get_texture("specular_reflectance", 0.2)
        if "ambient_reflectance" in props:
            self.m_ambient = props.get_texture("ambient_reflectance", 0.5)
        else:
            self.m_ambient = None
        self.lobe = props.get("lobe", "phong")
        if self.lobe not in LOBES:
            raise InputError(f"phong BSDF '{self.name}': unknown lobe '{self.lobe}' "
                             f"(valid: {', '.join(LOBES)})")
        self.normalized = bool(props.get("normalized", True))
        self.m_exponent = mi.Float(props.get("exponent", 30.0))
        self._check()
        self._update_constants()

        reflection = mi.BSDFFlags.FrontSide
        self.m_components = [mi.BSDFFlags.DiffuseReflection | reflection,
                             mi.BSDFFlags.GlossyReflection | reflection]
        self.m_flags = self.m_components[0] | self.m_components[1]

    # -- validation ------------------------------------------------------------

    def _check(self) -> None:
        n = dr.slice(self.m_exponent) if dr.width(self.m_exponent) else float("nan")
        if not (float(n) > 0 and math.isfinite(float(n))):
            raise InputError(f"phong BSDF '{self.name}': exponent must be a positive number, got {n}")
        kd, ks = _max_value(self.m_diffuse), _max_value(self.m_specular)
        self.m_has_diffuse, self.m_has_specular = kd > 0, ks > 0
        if not self.normalized:
            return
        for label, value in (("diffuse_reflectance", kd), ("specular_reflectance", ks)):
            if not 0.0 <= value <= 1.0:
                raise InputError(f"phong BSDF '{self.name}': {label} must lie in [0, 1] in "
                                 f"normalized mode, got a maximum of {value:g}")
        if kd + ks > 1.0 + 1e-6:
            raise InputError(f"phong BSDF '{self.name}': diffuse_reflectance + specular_reflectance "
                             f"= {kd + ks:g} > 1 is not energy conserving; lower one of them or "
                             f"set normalized=false for the lecture's classic formula")

    # -- the model ---------------------------------------------------------------

    def _cos_alpha(self, wi: mi.Vector3f, wo: mi.Vector3f) -> mi.Float:
        """cos α of the specular lobe: R·E (Phong) or N·H (Blinn), clamped at 0."""
        if self.lobe == "phong":
            cos_alpha = dr.dot(mi.reflect(wi), wo)
        else:
            cos_alpha = mi.Frame3f.cos_theta(dr.normalize(wi + wo))
        return dr.maximum(cos_alpha, 0.0)

    def _specular_normalization(self) -> mi.Float:
        n = self.m_exponent
        if not self.normalized:
            return mi.Float(1.0)
        if self.lobe == "phong":
            return (n + 2.0) * dr.inv_two_pi
        return self.m_blinn_c

    def _lobe_pdf(self, wi: mi.Vector3f, wo: mi.Vector3f) -> mi.Float:
        """Density of the specular sampling strategy, per unit solid angle of wo."""
        n = self.m_exponent
        if self.lobe == "phong":
            return (n + 1.0) * dr.inv_two_pi * dr.power(self._cos_alpha(wi, wo), n)
        h = dr.normalize(wi + wo)
        pdf_h = (n + 1.0) * dr.inv_two_pi * dr.power(dr.maximum(mi.Frame3f.cos_theta(h), 0.0), n)
        return pdf_h / (4.0 * dr.maximum(dr.dot(wo, h), 1e-8))

    def _weights(self, si, active):
        kd = self.m_diffuse.eval(si, active)
        ks = self.m_specular.eval(si, active)
        if mi.is_spectral:      # luminance of a spectrum needs its wavelengths
            lum_d, lum_s = mi.luminance(kd, si.wavelengths, active), mi.luminance(ks, si.wavelengths, active)
        else:
            lum_d, lum_s = mi.luminance(kd), mi.luminance(ks)
        total = lum_d + lum_s
        p_specular = dr.select(total > 0, lum_s / dr.maximum(total, 1e-12), 0.0)
        return kd, ks, p_specular

    def _enabled(self, ctx):
        """Which lobes take part: asked for by the context and not black (a zero k_s or k_d
        drops its lobe from the kernel; a sweep that makes it non-zero recompiles once)."""
        return (ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 0) and self.m_has_diffuse,
                ctx.is_enabled(mi.BSDFFlags.GlossyReflection, 1) and self.m_has_specular)

    def _specular_probability(self, ctx, si, active):
        """(diffuse on, specular on, probability of sampling the specular lobe)."""
        has_diffuse, has_specular = self._enabled(ctx)
        if not has_specular:
            return has_diffuse, False, 0.0
        if not has_diffuse:
            return False, True, 1.0
        return True, True, self._weights(si, active)[2]

    def eval(self, ctx, si, wo, active=True):
        cos_i, cos_o = mi.Frame3f.cos_theta(si.wi), mi.Frame3f.cos_theta(wo)
        active = active & (cos_i > 0) & (cos_o > 0)
        has_diffuse, has_specular = self._enabled(ctx)
        kd = self.m_diffuse.eval(si, active)
        ks = self.m_specular.eval(si, active)
        lobe = self._specular_normalization() * dr.power(self._cos_alpha(si.wi, wo), self.m_exponent)
        if self.normalized:
            # f · cos θ_o  with  f = k_d/π + k_s · norm · cos^n α
            value = (kd * dr.inv_pi if has_diffuse else 0.0) * cos_o \
                + (ks * lobe * cos_o if has_specular else 0.0)
        else:
            # the lecture's  k_d cos θ_o + k_s cos^n α
            value = (kd * cos_o if has_diffuse else 0.0) + (ks * lobe if has_specular else 0.0)
        return dr.select(active, mi.Spectrum(value), 0.0)

    def pdf(self, ctx, si, wo, active=True):
        cos_i, cos_o = mi.Frame3f.cos_theta(si.wi), mi.Frame3f.cos_theta(wo)
        active = active & (cos_i > 0) & (cos_o > 0)
        has_diffuse, has_specular, p_specular = self._specular_probability(ctx, si, active)
        pdf = mi.Float(0.0)
        if has_diffuse:
            pdf += (1.0 - p_specular) * cos_o * dr.inv_pi
        if has_specular:
            pdf += p_specular * self._lobe_pdf(si.wi, wo)
        return dr.select(active, pdf, 0.0)

    def eval_pdf(self, ctx, si, wo, active=True):
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def sample(self, ctx, si, sample1, sample2, active=True):
        cos_i = mi.Frame3f.cos_theta(si.wi)
        active = active & (cos_i > 0)
        has_diffuse, has_specular, p_specular = self._specular_probability(ctx, si, active)
        if has_specular and has_diffuse:
            choose_specular = sample1 < p_specular
        else:
            choose_specular = mi.Bool(has_specular)

        # diffuse: cosine-weighted hemisphere
        wo_diffuse = mi.warp.square_to_cosine_hemisphere(sample2)

        # specular: cos α = u^(1/(n+1)), φ = 2π v  gives density (n+1)/(2π) cos^n α
        n = self.m_exponent
        cos_a = dr.power(sample2.x, 1.0 / (n + 1.0))
        sin_a = dr.safe_sqrt(1.0 - cos_a * cos_a)
        sin_phi, cos_phi = dr.sincos(dr.two_pi * sample2.y)
        around_axis = mi.Vector3f(sin_a * cos_phi, sin_a * sin_phi, cos_a)
        if self.lobe == "phong":
            wo_specular = mi.Frame3f(mi.reflect(si.wi)).to_world(around_axis)
        else:
            h = around_axis  # the axis is N = (0, 0, 1): the sample is the half vector
            wo_specular = mi.reflect(si.wi, h)

        bs = dr.zeros(mi.BSDFSample3f)
        if has_specular and has_diffuse:
            bs.wo = dr.select(choose_specular, wo_specular, wo_diffuse)
        else:
            bs.wo = wo_specular if has_specular else wo_diffuse
        bs.eta = 1.0
        bs.sampled_component = dr.select(choose_specular, mi.UInt32(1), mi.UInt32(0))
        bs.sampled_type = dr.select(choose_specular, mi.UInt32(+mi.BSDFFlags.GlossyReflection),
                                    mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
        value, pdf = self.eval_pdf(ctx, si, bs.wo, active)
        bs.pdf = pdf
        active = active & (pdf > 0) & (mi.Frame3f.cos_theta(bs.wo) > 0)
        weight = dr.select(active, value / dr.maximum(pdf, 1e-20), 0.0)
        return bs, mi.Spectrum(weight)

    # -- what the local integrator asks ------------------------------------------

    def eval_diffuse_reflectance(self, si, active=True):
        return self.m_diffuse.eval(si, active)

    def eval_attribute_3(self, name, si, active=True):
        if name == "ambient_reflectance":
            return (self.m_ambient or self.m_diffuse).eval(si, active)
        if name == "diffuse_reflectance":
            return self.m_diffuse.eval(si, active)
        if name == "specular_reflectance":
            return self.m_specular.eval(si, active)
        return mi.Color3f(0.0)

    def has_attribute(self, name, active=True):
        return name in ("ambient_reflectance", "diffuse_reflectance", "specular_reflectance")

    # -- scene parameters ----------------------------------------------------------

    def traverse(self, callback):
        flags = +mi.ParamFlags.Differentiable
        callback.put("diffuse_reflectance", self.m_diffuse, flags)
        callback.put("specular_reflectance", self.m_specular, flags)
        if self.m_ambient is not None:
            callback.put("ambient_reflectance", self.m_ambient, flags)
        callback.put("exponent", self.m_exponent, +mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys=None):
        self._check()
        self._update_constants()

    def _update_constants(self):
        # C_blinn(n) is computed on the host from the current n and kept opaque,
        # so that changing n in a sweep never recompiles the kernel.
        n = float(dr.slice(self.m_exponent)) if dr.width(self.m_exponent) else 30.0
        self.m_blinn_c = mi.Float(blinn_normalization(n))
        dr.make_opaque(self.m_exponent, self.m_blinn_c)

    def to_string(self):
        mode = "normalized" if self.normalized else "classic"
        return (f"Phong[lobe={self.lobe}, {mode}, exponent={self.m_exponent}, "
                f"diffuse_reflectance={self.m_diffuse}, specular_reflectance={self.m_specular}]")


def register() -> None:
    mi.register_bsdf("phong", lambda props: Phong(props))
