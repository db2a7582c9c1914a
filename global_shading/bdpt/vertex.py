r"""Subpath vertices of bidirectional path tracing and the two random walks that make them.

A subpath is a Python list of :class:`Vertex` (one entry per depth), each a drjit
struct of arrays holding that vertex for every sample of the pass. Nothing is
evaluated here: the walks, the connections and the MIS weights of a pass are traced
into one kernel (see :mod:`.bdpt`), so the vertices live in registers, never in memory.

Symbols (Veach 1997, ch. 10; pbrt-v3 §16.3): the camera subpath z₀ … z_{t−1}
(z₀ on the camera), the light subpath y₀ … y_{s−1} (y₀ on an emitter).
Every vertex carries

- β, the subpath's throughput up to it (its own scattering not yet applied);
- ``pdf_fwd``, the density of the vertex when its subpath generated it, and
  ``pdf_rev``, the density the *other* direction would have generated it with —
  both per unit *area* (solid-angle pdf · |cos θ| / d²), both 0 after a delta bounce;
- ``delta``: the BSDF lobe sampled here was a delta (mirror, glass).

References
----------
E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*, 1997, §10.2.
M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 3rd ed., §16.3.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi


class Vertex:
    """One depth of a subpath for every sample (a drjit struct; see the module docstring)."""
    DRJIT_STRUCT = {
        "p": mi.Point3f,          # position
        "n": mi.Normal3f,         # geometric normal (0 at a point light or the camera)
        "sh_n": mi.Normal3f,      # shading normal
        "sh_s": mi.Vector3f,      # shading tangent (the frame of anisotropic BSDFs)
        "uv": mi.Point2f,         # surface coordinates (textures)
        "wi": mi.Vector3f,        # world direction towards the previous vertex of this subpath
        "bsdf": mi.BSDFPtr,
        "emitter": mi.EmitterPtr,  # the emitter at a light vertex y₀, or the one a camera vertex lies on
        "beta": mi.Spectrum,      # β: throughput up to this vertex
        "Le": mi.Spectrum,        # camera vertices: radiance emitted back towards the previous vertex
        "pdf_fwd": mi.Float,
        "pdf_rev": mi.Float,
        "pdf_light": mi.Float,    # camera vertices on an emitter: p(y₀) of this point (strategy s = 0)
        "pdf_light_dir": mi.Float,  # … and the emitter's density towards the previous vertex (area there)
        "delta": mi.Bool,
        "delta_light": mi.Bool,   # light vertex y₀ on a delta-position emitter
        "valid": mi.Bool,         # the subpath reached this depth
    }


def surface(v: Vertex) -> mi.SurfaceInteraction3f:
    """A SurfaceInteraction3f for BSDF queries at a stored vertex, in its whole shading frame (anisotropic BSDFs)."""
    si = dr.zeros(mi.SurfaceInteraction3f, dr.width(v.p))
    si.p = v.p
    si.n = v.n
    si.sh_frame = mi.Frame3f(v.sh_s, dr.cross(v.sh_n, v.sh_s), v.sh_n)
    si.uv = v.uv
    si.t = mi.Float(1.0)
    si.wi = si.sh_frame.to_local(v.wi)
    return si


def cos_at(v: Vertex, d) -> mi.Float:
    """|cos| between the geometric normal and ``d``; 1 where there is no normal (point lights, camera)."""
    has_normal = dr.squared_norm(v.n) > 0
    return dr.select(has_normal, dr.abs(dr.dot(v.n, d)), 1.0)


def adjoint_correction(si, wo_local, wo_world) -> mi.Float:
    """Veach's shading-normal factor for importance transport (thesis p. 155), as Mitsuba's ptracer.

    0 where shading and geometric normals disagree about a side (light leaks)."""
    wi_world = si.to_world(si.wi)
    wi_ng, wo_ng = dr.dot(si.n, wi_world), dr.dot(si.n, wo_world)
    valid = (wi_ng * mi.Frame3f.cos_theta(si.wi) > 0) & (wo_ng * mi.Frame3f.cos_theta(wo_local) > 0)
    value = dr.abs(mi.Frame3f.cos_theta(si.wi) * wo_ng) / dr.abs(mi.Frame3f.cos_theta(wo_local) * wi_ng)
    return dr.select(valid & dr.isfinite(value), value, 0.0)


def _from_hit(si, ray, beta, valid) -> Vertex:
    v = dr.zeros(Vertex, dr.width(valid))
    v.p, v.n, v.sh_n, v.sh_s, v.uv = si.p, si.n, si.sh_frame.n, si.sh_frame.s, si.uv
    v.wi = -ray.d
    v.bsdf = si.bsdf(ray)
    v.beta = beta
    v.valid = valid
    return v


def _russian_roulette(rng, beta, eta, depth, rr_depth, active):
    """Mitsuba's path rule: from depth rr_depth on, continue with q = min(max β · η², 0.95)."""
    if depth < rr_depth:
        return beta, active
    q = dr.minimum(dr.max(beta) * dr.square(eta), 0.95)
    survive = rng.next_float32() < q
    return dr.select(active, beta * dr.rcp(q), beta), active & survive


def _scatter(rng, bsdf, ctx, si, active):
    """Sample the BSDF; return (sample, weight, pdf_fwd_sa, pdf_rev_sa, delta) with delta pdfs set to 0."""
    bs, weight = bsdf.sample(ctx, si, rng.next_float32(), mi.Point2f(rng.next_float32(), rng.next_float32()),
                             active)
    delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
    reverse = mi.SurfaceInteraction3f(si)
    reverse.wi = bs.wo
    adjoint = mi.BSDFContext(mi.TransportMode.Importance if ctx.mode == mi.TransportMode.Radiance
                             else mi.TransportMode.Radiance)
    pdf_rev = bsdf.pdf(adjoint, reverse, si.wi, active & ~delta)
    pdf_fwd = dr.select(delta, 0.0, bs.pdf)
    pdf_rev = dr.select(delta, 0.0, pdf_rev)
    return bs, weight, pdf_fwd, pdf_rev, delta


def camera_walk(scene, sensor, table, rng, ray, max_depth: int, rr_depth: int) -> list[Vertex]:
    """The camera subpath z₀ … z_{max_depth} from primary rays ``ray`` (weights 1: Mitsuba's pinhole)."""
    n = dr.width(ray.o)
    z0 = dr.zeros(Vertex, n)
    z0.p = ray.o
    z0.beta = mi.Spectrum(1.0)
    z0.valid = mi.Bool(True)
    path = [z0]
    beta = mi.Spectrum(1.0)   # β: throughput of the camera subpath
    eta = mi.Float(1.0)       # η: relative index of refraction so far (for Russian roulette)
    active = mi.Bool(True)
    pdf_sa = mi.Float(0.0)    # solid-angle pdf of the last sampled direction
    ctx = mi.BSDFContext(mi.TransportMode.Radiance)
    for depth in range(1, max_depth + 1):
        si = scene.ray_intersect(ray, active)
        valid = active & si.is_valid()
        v = _from_hit(si, ray, beta, valid)
        prev = path[-1]
        d2 = dr.squared_norm(si.p - prev.p)
        cos_here = dr.abs(dr.dot(si.n, ray.d))
        if depth == 1:
            # the pinhole's density of this direction, p(ω) = 1 / (A cos³θ): sample_direction's weight × d²
            _, importance = sensor.sample_direction(si, mi.Point2f(0.5), valid)
            v.pdf_fwd = dr.select(valid, importance[0] * cos_here, 0.0)
        else:
            v.pdf_fwd = dr.select(valid, pdf_sa * cos_here / d2, 0.0)
        emitter = si.emitter(scene, valid)
        on_light = valid & (dr.reinterpret_array(mi.UInt32, emitter) != 0)
        v.emitter = emitter
        v.Le = dr.select(on_light, emitter.eval(si, on_light), 0.0)
        v.pdf_light = table.pdf_position(emitter, on_light)
        # a surface a ray hits can only be an area light
        v.pdf_light_dir = table.pdf_direction(emitter, si.p, si.n, -ray.d, si.wavelengths, on_light,
                                              area_only=True) * cos_at(prev, ray.d) / d2
        path.append(v)
        if depth == max_depth:
            break
        bs, weight, pdf_fwd, pdf_rev, delta = _scatter(rng, v.bsdf, ctx, si, valid)
        v.delta = valid & delta
        prev.pdf_rev = dr.select(valid, pdf_rev * cos_at(prev, ray.d) / d2, 0.0)
        pdf_sa = pdf_fwd
        beta = beta * weight
        eta = eta * bs.eta
        active = valid & dr.any(beta != 0)
        beta, active = _russian_roulette(rng, beta, eta, depth, rr_depth, active)
        ray = si.spawn_ray(si.to_world(bs.wo))
    return path


def light_walk(scene, table, rng, n: int, max_depth: int, rr_depth: int) -> list[Vertex]:
    """The light subpath y₀ … y_{max_depth−1}: an emitter picked and a ray sampled as Mitsuba's ptracer does."""
    index, selection_weight, _ = scene.sample_emitter(rng.next_float32())
    emitter = dr.gather(mi.EmitterPtr, scene.emitters_dr(), index)
    u_pos = mi.Point2f(rng.next_float32(), rng.next_float32())
    u_dir = mi.Point2f(rng.next_float32(), rng.next_float32())
    u_wav = rng.next_float32()
    ps, _ = emitter.sample_position(0.0, u_pos)
    ray, weight = emitter.sample_ray(0.0, u_wav, u_pos, u_dir)
    delta_light = mi.has_flag(emitter.flags(), mi.EmitterFlags.DeltaPosition)
    y0 = dr.zeros(Vertex, n)
    y0.p = ps.p
    y0.n = dr.select(delta_light, mi.Normal3f(0.0), ps.n)
    y0.sh_n = y0.n
    y0.sh_s = mi.Frame3f(y0.n).s
    y0.uv = ps.uv
    y0.emitter = emitter
    y0.pdf_fwd = table.pdf_position(emitter)
    y0.beta = mi.Spectrum(dr.select(y0.pdf_fwd > 0, dr.rcp(y0.pdf_fwd), 0.0))
    y0.delta_light = delta_light
    y0.valid = dr.any(weight != 0)
    path = [y0]
    beta = weight * selection_weight   # β = Le cos / (P_sel p(y₀) p(ω))
    eta = mi.Float(1.0)
    active = mi.Bool(y0.valid)
    pdf_sa = table.pdf_direction(emitter, y0.p, y0.n, ray.d, ray.wavelengths, active)
    ctx = mi.BSDFContext(mi.TransportMode.Importance)
    for depth in range(1, max_depth):
        si = scene.ray_intersect(ray, active)
        valid = active & si.is_valid()
        v = _from_hit(si, ray, beta, valid)
        prev = path[-1]
        d2 = dr.squared_norm(si.p - prev.p)
        v.pdf_fwd = dr.select(valid, pdf_sa * dr.abs(dr.dot(si.n, ray.d)) / d2, 0.0)
        path.append(v)
        if depth == max_depth - 1:
            break
        bs, weight, pdf_fwd, pdf_rev, delta = _scatter(rng, v.bsdf, ctx, si, valid)
        wo = si.to_world(bs.wo)
        correction = adjoint_correction(si, bs.wo, wo)
        v.delta = valid & delta
        prev.pdf_rev = dr.select(valid, pdf_rev * cos_at(prev, ray.d) / d2, 0.0)
        pdf_sa = pdf_fwd
        beta = beta * weight * correction
        eta = eta * bs.eta
        active = valid & dr.any(beta != 0)
        beta, active = _russian_roulette(rng, beta, eta, depth, rr_depth, active)
        ray = si.spawn_ray(wo)
    return path
