r"""The connection strategies of BDPT: each returns a path's contribution C*_{s,t} and its MIS weight.

=========  ===================================================================
(s, t)     how the path is completed
=========  ===================================================================
s = 0      the camera subpath's last vertex lies on an emitter: C = β_z Le
s = 1      next-event estimation: a light point sampled from z_{t−1} (Mitsuba's
           ``sample_emitter_direction``), a shadow ray
t = 1      the light vertex y_{s−1} joined to the pinhole (``sensor.sample_direction``),
           splatted onto the film where it lands, as Mitsuba's ``ptracer`` does
s, t ≥ 2   y_{s−1} and z_{t−1} joined by a shadow ray: C = β_y f_y G f_z β_z
=========  ===================================================================

Mitsuba's ``eval`` returns f · |cos θ_o| for the queried direction, so the geometry
term left to apply is 1 / d². BSDFs on the light subpath are evaluated in
importance mode with Veach's shading-normal correction. A connection through a
vertex without a smooth (non-delta) component is skipped: its BSDF is zero there.

References
----------
E. Veach, 1997, §10.2 and §10.3; pbrt-v3 §16.3.3 (``ConnectBDPT``).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from .mis import power_weight
from .vertex import adjoint_correction, cos_at, surface

RADIANCE = mi.BSDFContext(mi.TransportMode.Radiance)
IMPORTANCE = mi.BSDFContext(mi.TransportMode.Importance)


def _connectible(v):
    return v.valid & mi.has_flag(v.bsdf.flags(), mi.BSDFFlags.Smooth)


def _reverse_pdf(v, si, wi_world, wo_world, ctx, active):
    """Solid-angle density of v's BSDF scattering from ``wi_world`` into ``wo_world`` (``ctx``: the mode
    of the subpath that would sample it, the other one's)."""
    swapped = mi.SurfaceInteraction3f(si)
    swapped.wi = si.to_local(wi_world)
    return v.bsdf.pdf(ctx, swapped, si.to_local(wo_world), active)


def _area(pdf_sa, cos, d2):
    return pdf_sa * cos / d2


def emitter_hit(camera, light, t):
    """s = 0: the camera subpath z₀ … z_{t−1} ends on an emitter."""
    z = camera[t - 1]
    active = z.valid & (z.pdf_light > 0)
    contribution = dr.select(active, z.beta * z.Le, 0.0)
    weight = power_weight(camera, light, 0, t, z.pdf_light, z.pdf_light_dir, None, None)
    return contribution, dr.select(active, weight, 0.0)


def next_event(scene, table, camera, light, t, rng):
    """s = 1, t ≥ 2: a light vertex sampled from z_{t−1} (next-event estimation)."""
    z, z_prev = camera[t - 1], camera[t - 2]
    active = _connectible(z)
    si = surface(z)
    ds, emitted = scene.sample_emitter_direction(si, mi.Point2f(rng.next_float32(), rng.next_float32()),
                                                 True, active)
    active &= ds.pdf > 0
    wo = si.to_local(ds.d)
    f, pdf_fwd_sa = z.bsdf.eval_pdf(RADIANCE, si, wo, active)
    contribution = dr.select(active, z.beta * f * emitted, 0.0)
    d2 = dr.square(ds.dist)
    light_normal = dr.select(ds.delta, mi.Normal3f(0.0), ds.n)
    cos_light = dr.select(ds.delta, 1.0, dr.abs(dr.dot(light_normal, ds.d)))
    pt_rev = _area(table.pdf_direction(ds.emitter, ds.p, light_normal, -ds.d, si.wavelengths, active),
                   dr.abs(dr.dot(z.n, ds.d)), d2)
    ptm_rev = mi.Float(0.0)
    if t >= 3:
        to_prev = z_prev.p - z.p
        ptm_rev = _area(_reverse_pdf(z, si, ds.d, z.wi, IMPORTANCE, active),
                        cos_at(z_prev, z.wi), dr.squared_norm(to_prev))
    qs_rev = _area(pdf_fwd_sa, cos_light, d2)
    weight = power_weight(camera, light, 1, t, pt_rev, ptm_rev, qs_rev, None,
                          qs_fwd=table.pdf_position(ds.emitter, active), qs_delta_light=ds.delta)
    return contribution, dr.select(active, weight, 0.0)


def to_camera(scene, sensor, camera, light, s, rng):
    """t = 1: the light vertex y_{s−1} joined to the camera; returns (C, w, film position, active)."""
    y = light[s - 1]
    si = surface(y)
    if s == 1:
        active = y.valid & ~y.delta_light        # a pinhole never sees a point light
    else:
        active = _connectible(y)
    ds, importance = sensor.sample_direction(si, mi.Point2f(rng.next_float32(), rng.next_float32()), active)
    active &= (ds.pdf > 0) & (importance[0] > 0)
    ray = si.spawn_ray_to(ds.p)
    active &= ~scene.ray_test(ray, active)
    wo = si.to_local(ds.d)
    cos_y = cos_at(y, ds.d)
    if s == 1:
        # the emitter itself seen by the camera: Le(y₀ → camera) |cos| / p(y₀)
        emitted = y.emitter.eval(_facing(si, wo), active)
        contribution = y.beta * emitted * cos_y * importance
        qsm_rev = None
    else:
        f = y.bsdf.eval(IMPORTANCE, si, wo, active)
        contribution = y.beta * f * adjoint_correction(si, wo, ds.d) * importance
        y_prev = light[s - 2]
        qsm_rev = _area(_reverse_pdf(y, si, ds.d, y.wi, RADIANCE, active),
                        cos_at(y_prev, y.wi), dr.squared_norm(y_prev.p - y.p))
    # the camera's density of generating y: p(ω) |cos| / d² = importance · |cos| (importance = p(ω) / d²)
    qs_rev = importance[0] * cos_y
    weight = power_weight(camera, light, s, 1, mi.Float(0.0), None, qs_rev, qsm_rev)
    contribution = dr.select(active, contribution, 0.0)
    return contribution, dr.select(active, weight, 0.0), ds.uv, active


def _facing(si, wo_local):
    out = mi.SurfaceInteraction3f(si)
    out.wi = wo_local
    return out


def join(scene, camera, light, s, t):
    """s ≥ 2, t ≥ 2: y_{s−1} and z_{t−1} joined by a shadow ray."""
    y, z = light[s - 1], camera[t - 1]
    active = _connectible(y) & _connectible(z)
    si_y, si_z = surface(y), surface(z)
    to_y = y.p - z.p
    d2 = dr.squared_norm(to_y)
    d = to_y * dr.rsqrt(d2)
    active &= d2 > 0
    wo_z, wo_y = si_z.to_local(d), si_y.to_local(-d)
    f_z, pdf_z = z.bsdf.eval_pdf(RADIANCE, si_z, wo_z, active)
    f_y, pdf_y = y.bsdf.eval_pdf(IMPORTANCE, si_y, wo_y, active)
    f_y = f_y * adjoint_correction(si_y, wo_y, -d)
    contribution = z.beta * f_z * f_y * y.beta / d2
    active &= dr.any(contribution != 0)
    active &= ~scene.ray_test(si_z.spawn_ray_to(y.p), active)
    z_prev, y_prev = camera[t - 2], light[s - 2]
    pt_rev = _area(pdf_y, cos_at(z, d), d2)
    qs_rev = _area(pdf_z, cos_at(y, d), d2)
    ptm_rev = mi.Float(0.0)
    if t >= 3:
        ptm_rev = _area(_reverse_pdf(z, si_z, d, z.wi, IMPORTANCE, active),
                        cos_at(z_prev, z.wi), dr.squared_norm(z_prev.p - z.p))
    qsm_rev = _area(_reverse_pdf(y, si_y, -d, y.wi, RADIANCE, active),
                    cos_at(y_prev, y.wi), dr.squared_norm(y_prev.p - y.p))
    weight = power_weight(camera, light, s, t, pt_rev, ptm_rev, qs_rev, qsm_rev)
    return dr.select(active, contribution, 0.0), dr.select(active, weight, 0.0)
