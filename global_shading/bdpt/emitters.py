r"""The light end of a bidirectional path: emitter pdfs in the area measure, vectorised.

BDPT's multiple importance sampling asks of every light vertex y₀ two densities that
Mitsuba's emitter interface does not return: the density of its *position*
p(y₀) (selection × position, area measure) and the density of the *direction* it
emits along, p(y₀ → y₁) (solid angle). :class:`EmitterTable` holds, per emitter of a
scene, what those need, indexed by the emitter's registry id so that an
``mi.EmitterPtr`` (from ``si.emitter(scene)`` or a gather) looks them up in one
``dr.gather``:

=============================  ====================  ==================================
emitter                        p(y₀)                 p(y₀ → ω) (the density ``sample_ray`` draws)
=============================  ====================  ==================================
``area`` on any shape          P_sel / A             cos θ / π (cosine hemisphere)
``point``, ``cosine_spot``     P_sel (delta)         I(ω) / ∫I (∝ intensity: 1/4π, cos^e)
``spot`` (Mitsuba's)           P_sel (delta)         1 / (2π (1 − cos θ_max)) in the cone
``envmap``, ``constant``       P_sel / (π r²)        the emitter's ``pdf_direction`` (of −ω)
=============================  ====================  ==================================

An infinite emitter (``envmap``, ``constant``) starts its rays on the disk of radius r (the
scene's bounding sphere, as Mitsuba's ``set_scene``) perpendicular to their direction: its p(y₀)
is that disk's area density, its direction density the one ``sample_direction`` draws with
(``constant``'s ``sample_ray`` starts on the sphere with a cosine lobe, the same density of rays).
A camera path ends on it by escaping, and next-event estimation reaches it by direction.

Only the ratios of these densities enter the MIS weights, and the same function is
used for a path whichever strategy built it, so the weights of a path's strategies
sum to one (the estimator stays unbiased even where a formula is not the exact
density a strategy sampled with, e.g. Mitsuba's cone sampling of spherical lights).

References
----------
E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*, PhD thesis,
Stanford, 1997, §10.2 and §8.2.
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi

from local_shading.errors import InputError
from local_shading.plugins import is_plugin

AREA, PROPORTIONAL, CONE, INFINITE = 0, 1, 2, 3
_KIND = {"AreaLight": AREA, "PointLight": PROPORTIONAL, "SpotLight": CONE,
         "EnvironmentMapEmitter": INFINITE, "ConstantBackgroundEmitter": INFINITE}
# Mitsuba widens the bounding sphere of its infinite emitters by its ray epsilon (set_scene)
RAY_EPSILON = 1500 * 2.0 ** -24


def emitter_ids(scene) -> list[int]:
    """Registry ids of the scene's emitters, in ``scene.emitters()`` order."""
    return [int(i) for i in dr.reinterpret_array(mi.UInt32, scene.emitters_dr())]


class EmitterTable:
    """Per-emitter constants for the area-measure pdfs of light vertices.

    Parameters
    ----------
    scene : mi.Scene
        Its emitters must be area, point, spot, ``cosine_spot``, ``envmap`` or ``constant``
        lights; any other raises :class:`InputError` naming it and why.

    Attributes
    ----------
    infinite : bool
        The scene has an infinite emitter (the kernels add its escape and disk terms only then).
    """

    def __init__(self, scene):
        from local_shading.lights import CosineSpot
        emitters = scene.emitters()
        ids = emitter_ids(scene)
        size = max(ids, default=0) + 1
        kind, inv_area, const, sel = [0] * size, [0.0] * size, [0.0] * size, [0.0] * size
        for index, (emitter, rid) in enumerate(zip(emitters, ids)):
            name = "CosineSpot" if is_plugin(emitter, CosineSpot) else emitter.class_name()
            if name == "CosineSpot":
                k = PROPORTIONAL
            elif name in _KIND:
                k = _KIND[name]
            else:
                label = f"'{emitter.id()}'" if emitter.id() else f"{index}"
                raise InputError(f"bdpt: emitter {label} of type {name} is not supported "
                                 f"({_WHY.get(name, 'area, point, spot, cosine_spot, envmap and constant lights are')})")
            kind[rid] = k
            sel[rid] = _scalar(scene.pdf_emitter(index))
            if k == AREA:
                inv_area[rid] = 1.0 / _scalar(emitter.get_shape().surface_area())
            elif k == INFINITE:
                radius = max(RAY_EPSILON, scene.bbox().bounding_sphere().radius * (1 + RAY_EPSILON))
                inv_area[rid] = 1.0 / (math.pi * radius * radius)
            else:
                const[rid] = _direction_constant(emitter, k)
        self.infinite = INFINITE in kind
        self.kind = mi.UInt32(kind)
        self.inv_area = mi.Float(inv_area)
        self.const = mi.Float(const)
        self.selection = mi.Float(sel)

    def _gather(self, table, emitter: "mi.EmitterPtr", active):
        return dr.gather(type(table), table, dr.reinterpret_array(mi.UInt32, emitter), active)

    def pdf_position(self, emitter, active=True) -> mi.Float:
        """p(y₀): emitter selection × position density (area measure; 1 for a delta position)."""
        kind = self._gather(self.kind, emitter, active)
        pos = dr.select((kind == AREA) | (kind == INFINITE), self._gather(self.inv_area, emitter, active), 1.0)
        return dr.select(active, self._gather(self.selection, emitter, active) * pos, 0.0)

    def is_infinite(self, emitter, active=True) -> mi.Bool:
        """The emitter is an environment (``envmap``, ``constant``); False everywhere without one."""
        if not self.infinite:
            return mi.Bool(False)
        return active & (self._gather(self.kind, emitter, active) == INFINITE)

    def disk_density(self, emitter, active=True) -> mi.Float:
        """1 / (π r²): an infinite emitter's density of ray origins on its disk (no selection)."""
        return self._gather(self.inv_area, emitter, active)

    def pdf_environment(self, emitter, d, active=True) -> mi.Float:
        """The solid-angle density with which an infinite emitter is found in direction ``d`` (towards it),
        selection included: next-event estimation's density, and that of its emitting along −d."""
        ds = dr.zeros(mi.DirectionSample3f, dr.width(d))
        ds.d, ds.emitter = d, emitter
        it = dr.zeros(mi.Interaction3f, dr.width(d))
        pdf = emitter.pdf_direction(it, ds, active) * self._gather(self.selection, emitter, active)
        return dr.select(active, pdf, 0.0)

    def pdf_direction(self, emitter, p, n, d, wavelengths, active=True, area_only=False) -> mi.Float:
        """p(y₀ → d), solid angle, for light leaving ``p`` (normal ``n``, unused for delta lights) along unit ``d``.

        ``area_only``: the emitter is known to be an area light (a surface a ray hit), which skips
        the intensity lookup of delta lights."""
        if area_only:
            return dr.select(active, dr.maximum(dr.dot(n, d), 0.0) * dr.inv_pi, 0.0)
        kind = self._gather(self.kind, emitter, active)
        const = self._gather(self.const, emitter, active)
        cosine = dr.maximum(dr.dot(n, d), 0.0) * dr.inv_pi
        delta = active & (kind != AREA) & (kind != INFINITE)
        intensity = dr.sum(intensity_toward(emitter, p, d, wavelengths, delta))
        proportional = intensity * dr.select(const > 0, dr.rcp(const), 0.0)
        cone = dr.select(intensity > 0, const, 0.0)
        pdf = dr.select(kind == AREA, cosine, dr.select(kind == PROPORTIONAL, proportional, cone))
        if self.infinite:
            infinite = active & (kind == INFINITE)
            selection = self._gather(self.selection, emitter, infinite)
            environment = self.pdf_environment(emitter, -d, infinite) / dr.select(infinite, selection, 1.0)
            pdf = dr.select(infinite, environment, pdf)
        return dr.select(active, pdf, 0.0)


# why an emitter type is refused, where there is more to say than "not supported"
_WHY = {
    "Projector": "bdpt's MIS weights need the density of the directions a light emits along, and Mitsuba's "
                 "projector gives no usable one (its eval_direction is not the intensity a point at distance 1 "
                 "receives); use path or ptracer",
}


def intensity_toward(emitter, p, d, wavelengths, active=True) -> mi.Spectrum:
    """Radiant intensity I(d) of a delta-position emitter at ``p`` along unit ``d`` (its value at distance 1)."""
    it = dr.zeros(mi.Interaction3f)
    it.p = p + d
    if wavelengths is not None:
        it.wavelengths = wavelengths
    ds = dr.zeros(mi.DirectionSample3f)
    ds.p = p
    ds.d = -d
    ds.dist = mi.Float(1.0)
    ds.delta = mi.Bool(True)
    ds.emitter = emitter
    return emitter.eval_direction(it, ds, active)


def _scalar(value) -> float:
    try:
        return float(value[0])
    except (TypeError, IndexError):
        return float(value)


def _direction_constant(emitter, kind) -> float:
    """∫I dω (``PROPORTIONAL``: ``sample_ray``'s constant weight) or the uniform cone density (``CONE``)."""
    ray, weight = emitter.sample_ray(0.0, 0.5, mi.Point2f(0.0, 0.0), mi.Point2f(0.0, 0.0))
    total = _scalar(dr.sum(weight))
    if kind == PROPORTIONAL:
        return total
    # Mitsuba's spot draws uniformly in its cone: its weight is I(ω) / pdf. Sample (0, 0) is the axis.
    axis = dr.normalize(ray.d)
    on_axis = _scalar(dr.sum(intensity_toward(mi.EmitterPtr(emitter), ray.o, axis, None)))
    return on_axis / total if total > 0 else 1.0 / (4.0 * math.pi)
