r"""BSDF ``phong``: the lecture's Phong and Blinn-Phong reflection models.

The lecture's vectors at a surface point, all unit length:

- N, the surface normal;
- L, towards the light (Mitsuba's ``wo`` in ``eval``: the direction light arrives from);
- E, towards the eye (Mitsuba's ``si.wi``: the direction light leaves to);
- R = 2N(N·L) − L, the mirror of L about N;
- H = normalize(L + E), the half vector (Blinn).

θ is the angle between L and N (cos θ = L·N) and α the angle of the specular lobe:
cos α = R·E (``lobe="phong"``) or N·H (``lobe="blinn"``), both clamped at 0. A light's
one radiance (or intensity) stands for both of the lecture's I_d and I_s: a physical
light has one colour, not a diffuse and a specular one.

Mitsuba's ``eval`` returns f · cos θ; in the two modes::

    normalized, phong:  f = k_d / π + k_s (n + 2) / (2π) cos^n α
    normalized, blinn:  f = k_d / π + k_s C_blinn(n)     cos^n α
    classic (either):   f · cos θ = k_d max(L·N, 0) + k_s max(R·E, 0)^n    (or max(N·H, 0)^n)

*Normalized.* (n + 2)/(2π) makes the Phong lobe's directional albedo exactly
k_s at normal incidence and less elsewhere (the lobe is clipped by the horizon
and weighted by cos θ), so the model conserves energy whenever k_d + k_s ≤ 1.
For Blinn-Phong the popular (n + 8)/(8π) is an approximation whose albedo exceeds
k_s by up to 7 %; here C_blinn(n) is the exact constant that makes the albedo at
normal incidence equal to k_s (:func:`blinn_normalization`, closed form), and
the albedo is lower at every other angle (tested). Both normalized lobes are
reciprocal: f(L, E) = f(E, L).

*Classic.* With a point light of intensity I at distance d it gives exactly
k_d I cos θ / d² + k_s I cos^n α / d², the lecture's picture. It is neither
energy conserving (its diffuse albedo is π k_d) nor reciprocal; the compare
engine warns when a global method renders it.

*Energy check.* In normalized mode, k_d and k_s must lie in [0, 1] and
max(k_d) + max(k_s) ≤ 1 (maxima over channels and texels): otherwise loading
*refuses* with an error naming the parameter, rather than silently scaling —
a comparison against the path tracer is only fair for a physical material.

*Sides.* Like Mitsuba's ``diffuse`` and ``roughplastic``, the BSDF is one-sided:
it is black unless both E and L lie above the surface (E·N > 0 and L·N > 0).
Wrap it in Mitsuba's ``twosided`` for a two-sided material.

*Sampling.* The lobe is chosen with probability ∝ luminance (k_d vs k_s); the
diffuse lobe is cosine-weighted; the Phong lobe draws L with density
(n + 1)/(2π) cos^n α around the mirror of E (R·E is also the cosine between L and
the mirror of E); the Blinn lobe draws H with that density around N and reflects E
about it. ``pdf`` is the mixture of both densities.

Reference: B. T. Phong, "Illumination for computer generated pictures", CACM
18(6), 1975; J. F. Blinn, "Models of light reflection for computer synthesized
pictures", SIGGRAPH 1977; E. P. Lafortune and Y. D. Willems, "Using the modified
Phong reflectance model for physically based rendering", KU Leuven CW197, 1994.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import drjit as dr
import mitsuba as mi

from .errors import InputError
from .params import parse_bool, parse_number
from .variant import JIT

__all__ = ["blinn_normalization", "ENERGY_TOLERANCE", "LOBES", "Lobes", "Phong", "register"]

LOBES = ("phong", "blinn")
# max(k_d) + max(k_s) may exceed 1 by this much (float rounding of "0.7 + 0.3") and still pass
ENERGY_TOLERANCE = 1e-6
# procedural textures have no max(): evaluated on a grid of this many uv per side
# (scalar variants look up one texel at a time: a coarser grid)
MAX_GRID_JIT, MAX_GRID_SCALAR = 128, 16
# guards against a division by zero where the quantity can only be zero on a set of measure zero
TINY_LUMINANCE, TINY_COSINE, TINY_PDF = 1e-12, 1e-8, 1e-20


def blinn_normalization(exponent: float) -> float:
    r"""C_blinn(n): the constant that makes ∫ C cos^n θ_h cos θ dω = 1 at normal incidence.

    At normal incidence (E = N) the half vector's angle θ_h is θ / 2; with
    u = cos(θ/2) the integral is 2π · 4 [2u^{n+4}/(n+4) − u^{n+2}/(n+2)] from
    u = 1/√2 to 1.

    Parameters
    ----------
    exponent : float
        n > 0, the Blinn-Phong exponent.

    Returns
    -------
    float
        C_blinn(n) in 1/sr; → n/(8π) for large n.
    """
    n = float(exponent)

    def antiderivative(u: float) -> float:
        return 2.0 * u ** (n + 4) / (n + 4) - u ** (n + 2) / (n + 2)

    integral = 2.0 * math.pi * 4.0 * (antiderivative(1.0) - antiderivative(math.sqrt(0.5)))
    return 1.0 / integral


def _max_value(texture) -> float:
    """Largest value of a texture over channels and texels (Mitsuba's ``Texture.max``).

    Procedural textures (``checkerboard``, ...) have no ``max``; they are evaluated on a
    grid of uv instead."""
    try:
        return float(texture.max())
    except RuntimeError:
        pass
    if not JIT:
        n = MAX_GRID_SCALAR
        si = dr.zeros(mi.SurfaceInteraction3f)
        values = []
        for i in range(n * n):
            si.uv = mi.Point2f((i % n + 0.5) / n, (i // n + 0.5) / n)
            values.append(max(texture.eval(si)))
        return float(max(values))
    n = MAX_GRID_JIT
    si = dr.zeros(mi.SurfaceInteraction3f, n * n)
    index = dr.arange(mi.UInt32, n * n)
    si.uv = mi.Point2f((mi.Float(index % n) + 0.5) / n, (mi.Float(index // n) + 0.5) / n)
    return float(dr.max(dr.max(texture.eval(si), axis=0), axis=None)[0])


class Lobes(NamedTuple):
    """Which lobes take part in one call: asked for by the BSDF context and not black."""
    diffuse: bool
    specular: bool


class Phong(mi.BSDF):
    r"""The lecture's Phong / Blinn-Phong BSDF, classic or energy-normalized (see the module).

    .. pluginparameters::

     * - diffuse_reflectance
       - |spectrum| or |texture|
       - k_d, the fraction of light scattered diffusely, per colour channel. (Default: 0.5)
     * - specular_reflectance
       - |spectrum| or |texture|
       - k_s, the strength of the specular highlight. (Default: 0.2)
     * - exponent
       - |float|
       - n > 0, the shininess: a larger n gives a smaller, sharper highlight. (Default: 30)
     * - ambient_reflectance
       - |spectrum| or |texture|
       - k_a, read only by the ``local`` integrator's ambient term
         (``eval_attribute_3("ambient_reflectance", si)``); no light transport uses it.
         (Default: the diffuse reflectance)
     * - lobe
       - |string|
       - ``phong``: cos α = max(R·E, 0) with R = 2N(N·L) − L, the mirror of L;
         ``blinn``: cos α = max(N·H, 0) with H = normalize(L + E). (Default: ``phong``)
     * - normalized
       - |bool|
       - true: energy-conserving, f = k_d/π + k_s C(n) cos^n α; false: the lecture's
         formula as written (classic). (Default: true)

    .. code-block:: python

        {"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": [0.6, 0.1, 0.1]},
         "specular_reflectance": 0.3, "exponent": 50, "lobe": "blinn"}
    """

    def __init__(self, props: mi.Properties):
        mi.BSDF.__init__(self, props)
        self.name = props.id() or "phong"
        self.k_d = props.get_texture("diffuse_reflectance", 0.5)     # diffuse reflectance
        self.k_s = props.get_texture("specular_reflectance", 0.2)    # specular reflectance
        # ambient reflectance; None: k_d stands in for it
        self.k_a = props.get_texture("ambient_reflectance", 0.5) if "ambient_reflectance" in props else None
        self.lobe = str(props.get("lobe", "phong"))
        if self.lobe not in LOBES:
            raise InputError(f"phong BSDF '{self.name}': unknown lobe '{self.lobe}' "
                             f"(valid: {', '.join(LOBES)})")
        self.normalized = parse_bool(props.get("normalized", True), f"phong BSDF '{self.name}': normalized")
        # shininess exponent
        self.n = mi.Float(parse_number(props.get("exponent", 30.0), f"phong BSDF '{self.name}': exponent"))
        self._check()
        self._update_constants()

        # Mitsuba's own members: the components and flags its integrators read
        reflection = mi.BSDFFlags.FrontSide
        self.m_components = [mi.BSDFFlags.DiffuseReflection | reflection,
                             mi.BSDFFlags.GlossyReflection | reflection]
        self.m_flags = self.m_components[0] | self.m_components[1]

    # -- validation ------------------------------------------------------------

    def _check(self) -> None:
        n = float(dr.slice(self.n)) if dr.width(self.n) else float("nan")
        if not (n > 0 and math.isfinite(n)):
            raise InputError(f"phong BSDF '{self.name}': exponent must be a positive number, got {n:g}")
        k_d, k_s = _max_value(self.k_d), _max_value(self.k_s)
        self.has_diffuse, self.has_specular = k_d > 0, k_s > 0
        if not self.normalized:
            return
        for label, value in (("diffuse_reflectance", k_d), ("specular_reflectance", k_s)):
            if not 0.0 <= value <= 1.0:
                raise InputError(f"phong BSDF '{self.name}': {label} must lie in [0, 1] in "
                                 f"normalized mode, got a maximum of {value:g}")
        if k_d + k_s > 1.0 + ENERGY_TOLERANCE:
            raise InputError(f"phong BSDF '{self.name}': diffuse_reflectance + specular_reflectance "
                             f"= {k_d + k_s:g} > 1 is not energy conserving (lower one, or set "
                             f"normalized=false)")

    # -- the model ---------------------------------------------------------------

    def _cos_alpha(self, E: mi.Vector3f, L: mi.Vector3f) -> mi.Float:
        """cos α of the specular lobe, max(R·E, 0) (Phong) or max(N·H, 0) (Blinn); local frame."""
        N = mi.Vector3f(0.0, 0.0, 1.0)          # the shading normal: the local frame's z axis
        if self.lobe == "phong":
            R = 2.0 * N * dr.dot(N, L) - L      # L mirrored about N
            return dr.maximum(dr.dot(R, E), 0.0)
        H = dr.normalize(L + E)                 # the half vector
        return dr.maximum(dr.dot(N, H), 0.0)

    def _specular_normalization(self) -> mi.Float:
        """C(n) of the normalized lobe: (n + 2)/(2π) (Phong), C_blinn(n) (Blinn); 1 if classic."""
        if not self.normalized:
            return mi.Float(1.0)
        if self.lobe == "phong":
            return (self.n + 2.0) * dr.inv_two_pi
        return self.blinn_c

    def _lobe_pdf(self, E: mi.Vector3f, L: mi.Vector3f) -> mi.Float:
        """Density of the specular sampling strategy, per unit solid angle of L."""
        n = self.n
        if self.lobe == "phong":
            return (n + 1.0) * dr.inv_two_pi * dr.power(self._cos_alpha(E, L), n)
        H = dr.normalize(L + E)
        pdf_h = (n + 1.0) * dr.inv_two_pi * dr.power(dr.maximum(mi.Frame3f.cos_theta(H), 0.0), n)
        return pdf_h / (4.0 * dr.maximum(dr.dot(L, H), TINY_COSINE))   # dω_h / dω_L = 1 / (4 L·H)

    def _lobes(self, ctx) -> Lobes:
        """The lobes that take part: asked for by the context and not black (a zero k_s or k_d
        drops its lobe from the kernel; a sweep that makes it non-zero recompiles once)."""
        return Lobes(diffuse=ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 0) and self.has_diffuse,
                     specular=ctx.is_enabled(mi.BSDFFlags.GlossyReflection, 1) and self.has_specular)

    def _specular_probability(self, lobes: Lobes, si, active) -> mi.Float:
        """Probability of sampling the specular lobe: ∝ luminance of k_s against k_d."""
        if not lobes.specular:
            return mi.Float(0.0)
        if not lobes.diffuse:
            return mi.Float(1.0)
        k_d, k_s = self.k_d.eval(si, active), self.k_s.eval(si, active)
        if mi.is_spectral:      # the luminance of a spectrum needs its wavelengths
            y_d, y_s = mi.luminance(k_d, si.wavelengths, active), mi.luminance(k_s, si.wavelengths, active)
        else:
            y_d, y_s = mi.luminance(k_d), mi.luminance(k_s)
        total = y_d + y_s
        return dr.select(total > 0, y_s / dr.maximum(total, TINY_LUMINANCE), 0.0)

    def eval(self, ctx, si, wo, active=True):
        """f_r cos θ_o of the Phong (or Blinn) lobes and the diffuse term. See :meth:`mitsuba.BSDF.eval`."""
        E = si.wi                                    # towards the eye (local frame)
        L = wo                                       # towards the light
        cos_θ = mi.Frame3f.cos_theta(L)              # L·N
        # one-sided: E·N > 0 and L·N > 0; elsewhere black (max(L·N, 0) = 0 below the horizon)
        active = active & (mi.Frame3f.cos_theta(E) > 0) & (cos_θ > 0)
        lobes = self._lobes(ctx)
        k_d = self.k_d.eval(si, active)              # diffuse reflectance
        k_s = self.k_s.eval(si, active)              # specular reflectance
        cos_α = self._cos_alpha(E, L)                # max(R·E, 0), or max(N·H, 0) for Blinn
        specular = self._specular_normalization() * dr.power(cos_α, self.n)   # C(n) cos^n α
        if self.normalized:
            # f · cos θ  with  f = k_d/π + k_s C(n) cos^n α
            value = (k_d * dr.inv_pi if lobes.diffuse else 0.0) * cos_θ \
                + (k_s * specular * cos_θ if lobes.specular else 0.0)
        else:
            # the lecture as written:  k_d max(L·N, 0) + k_s max(R·E, 0)^n
            value = (k_d * cos_θ if lobes.diffuse else 0.0) + (k_s * specular if lobes.specular else 0.0)
        return dr.select(active, mi.Spectrum(value), 0.0)

    def pdf(self, ctx, si, wo, active=True):
        """The density of :meth:`sample`'s directions. See :meth:`mitsuba.BSDF.pdf`."""
        E, L = si.wi, wo
        cos_θ = mi.Frame3f.cos_theta(L)
        active = active & (mi.Frame3f.cos_theta(E) > 0) & (cos_θ > 0)
        lobes = self._lobes(ctx)
        p_specular = self._specular_probability(lobes, si, active)
        pdf = mi.Float(0.0)
        if lobes.diffuse:
            pdf += (1.0 - p_specular) * cos_θ * dr.inv_pi
        if lobes.specular:
            pdf += p_specular * self._lobe_pdf(E, L)
        return dr.select(active, pdf, 0.0)

    def eval_pdf(self, ctx, si, wo, active=True):
        """``eval`` and ``pdf`` in one call. See :meth:`mitsuba.BSDF.eval_pdf`."""
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def sample(self, ctx, si, sample1, sample2, active=True):
        """A direction from the diffuse or the specular lobe, chosen ∝ the luminance of k_d and k_s. See
        :meth:`mitsuba.BSDF.sample`."""
        E = si.wi
        active = active & (mi.Frame3f.cos_theta(E) > 0)
        lobes = self._lobes(ctx)
        p_specular = self._specular_probability(lobes, si, active)
        if lobes.specular and lobes.diffuse:
            choose_specular = sample1 < p_specular
        else:
            choose_specular = mi.Bool(lobes.specular)

        # diffuse: cosine-weighted hemisphere
        L_diffuse = mi.warp.square_to_cosine_hemisphere(sample2)

        # specular: cos α = u^(1/(n+1)), φ = 2π v  gives density (n+1)/(2π) cos^n α around an axis
        n = self.n
        cos_a = dr.power(sample2.x, 1.0 / (n + 1.0))
        sin_a = dr.safe_sqrt(1.0 - cos_a * cos_a)
        sin_phi, cos_phi = dr.sincos(dr.two_pi * sample2.y)
        around_axis = mi.Vector3f(sin_a * cos_phi, sin_a * sin_phi, cos_a)
        if self.lobe == "phong":
            # L around the mirror of E: the angle between them is α, as R·E = L·mirror(E)
            L_specular = mi.Frame3f(mi.reflect(E)).to_world(around_axis)
        else:
            H = around_axis           # drawn around N = (0, 0, 1): the half vector
            L_specular = mi.reflect(E, H)

        bs = dr.zeros(mi.BSDFSample3f)
        if lobes.specular and lobes.diffuse:
            bs.wo = dr.select(choose_specular, L_specular, L_diffuse)
        else:
            bs.wo = L_specular if lobes.specular else L_diffuse
        bs.eta = 1.0
        bs.sampled_component = dr.select(choose_specular, mi.UInt32(1), mi.UInt32(0))
        bs.sampled_type = dr.select(choose_specular, mi.UInt32(+mi.BSDFFlags.GlossyReflection),
                                    mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
        value, pdf = self.eval_pdf(ctx, si, bs.wo, active)
        bs.pdf = pdf
        active = active & (pdf > 0) & (mi.Frame3f.cos_theta(bs.wo) > 0)
        weight = dr.select(active, value / dr.maximum(pdf, TINY_PDF), 0.0)
        return bs, mi.Spectrum(weight)

    # -- what the local integrator asks ------------------------------------------

    def eval_diffuse_reflectance(self, si, active=True):
        """k_d at ``si``. See :meth:`mitsuba.BSDF.eval_diffuse_reflectance`."""
        return self.k_d.eval(si, active)

    def eval_attribute_3(self, name, si, active=True):
        """An RGB attribute (``ambient_reflectance``, ``diffuse_reflectance``, ``specular_reflectance``) at
        ``si``. See :meth:`mitsuba.BSDF.eval_attribute_3`."""
        if name == "ambient_reflectance":
            return (self.k_a or self.k_d).eval(si, active)
        if name == "diffuse_reflectance":
            return self.k_d.eval(si, active)
        if name == "specular_reflectance":
            return self.k_s.eval(si, active)
        return mi.Color3f(0.0)

    def eval_attribute(self, name, si, active=True):
        """The same attributes as a Spectrum (what spectral variants ask for)."""
        if name in ("ambient_reflectance", "diffuse_reflectance", "specular_reflectance"):
            return mi.UnpolarizedSpectrum(self.eval_attribute_3(name, si, active))
        return mi.UnpolarizedSpectrum(0.0)

    def has_attribute(self, name, active=True):
        """Whether :meth:`eval_attribute_3` knows ``name``. See :meth:`mitsuba.BSDF.has_attribute`."""
        return name in ("ambient_reflectance", "diffuse_reflectance", "specular_reflectance")

    # -- scene parameters ----------------------------------------------------------

    def traverse(self, callback):
        """Exposes the reflectances and the exponent. See :meth:`mitsuba.Object.traverse`."""
        flags = +mi.ParamFlags.Differentiable
        callback.put("diffuse_reflectance", self.k_d, flags)
        callback.put("specular_reflectance", self.k_s, flags)
        if self.k_a is not None:
            callback.put("ambient_reflectance", self.k_a, flags)
        callback.put("exponent", self.n, +mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys=None):
        """Recomputes the constants derived from the parameters. See
        :meth:`mitsuba.Object.parameters_changed`."""
        self._check()
        self._update_constants()

    def _update_constants(self):
        # C_blinn(n) is computed on the host from the current n and kept opaque,
        # so that changing n in a sweep never recompiles the kernel.
        n = float(dr.slice(self.n)) if dr.width(self.n) else 30.0
        self.blinn_c = mi.Float(blinn_normalization(n))
        dr.make_opaque(self.n, self.blinn_c)

    def to_string(self):
        """A one-line description. See :meth:`mitsuba.Object.to_string`."""
        mode = "normalized" if self.normalized else "classic"
        return (f"Phong[lobe={self.lobe}, {mode}, exponent={self.n}, "
                f"diffuse_reflectance={self.k_d}, specular_reflectance={self.k_s}]")


def register() -> None:
    mi.register_bsdf("phong", lambda props: Phong(props))
