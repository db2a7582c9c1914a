r"""Bidirectional path tracing in symbolic loops: max_depth = −1 (unbounded), or any depth with ``loop=true``.

The unrolled kernel of :mod:`.integrator` grows as max_depth²; these two kernels do not grow with
the depth at all (it is an opaque value). A pass is a run of consecutive samples (numbered
pixel · spp + j, each with its own random stream), traced by two symbolic loops (``dr.while_loop``):

1. the light walk: the emitter point y₀ joined to the camera, (1, 1); then y₁ y₂ … (Russian
   roulette from ``rr_depth``), each vertex stored in an array, at most ``LIGHT_VERTICES`` per
   sample, and joined to the camera (t = 1), its splat stored beside it;
2. the camera walk z₁ z₂ … (Russian roulette, no other bound) adds at each vertex the emitter it
   lies on (s = 0), next-event estimation (s = 1) and, in an inner loop over the sample's stored
   light vertices, every join (s, t ≥ 2).

The MIS weights are the power heuristic of :mod:`.mis`, in O(1) per connection from two quantities
carried along each subpath (van Antwerpen 2011; Georgiev, "Implementing vertex connection and
merging", 2012, without the merging): d_VCM, the strategy that would connect at this vertex relative
to the path so far, and d_VC, all that would connect further back; a delta bounce sets d_VCM = 0
(nothing connects there) and keeps d_VC, its densities cancelling. The densities are those of the
unrolled kernel (:mod:`.emitters`, Mitsuba's BSDF ``pdf`` both ways, area measure from geometric
normals), so both kernels weigh a path alike.

An environment (``envmap``, ``constant``) starts its light subpaths with its own ``sample_ray``, on the disk
across the scene's bounding sphere: there d_VCM = 1 / p_disk and the first segment adds no distance; camera
rays that escape find it (s = 0, weight 1 seen directly, else against next-event estimation and the disk's
subpaths), as in SmallVCM's background light.

A light subpath longer than ``LIGHT_VERTICES`` is cut there: strategies with more light vertices are
missing, light whose share is below ρ^64 for albedo ρ (6·10⁻⁷ at ρ = 0.8). At a finite max_depth k a sample
stores at most k − 1 light vertices (:func:`light_slots`): its arrays are that long, not ``LIGHT_VERTICES``,
so a pass holds more samples (the slot count is an opaque value: no kernel per depth).

References
----------
D. van Antwerpen, "Recursive MIS computation for streaming BDPT on the GPU", TU Delft, 2011.
I. Georgiev, "Implementing vertex connection and merging", technical report, Saarland University, 2012.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from .connect import IMPORTANCE, RADIANCE
from .mis import BETA
from .vertex import adjoint_correction, cos_at

LIGHT_VERTICES = 64
UNBOUNDED = 1 << 30     # max_depth = −1: the walks end by Russian roulette alone


def light_slots(max_depth: int) -> int:
    """Light vertices a sample can store: y₁ … y_{k−1} at max_depth k (y_j joined to the camera is j + 1
    segments), at most ``LIGHT_VERTICES`` (and all of them for −1); at least 1, an array's smallest."""
    return LIGHT_VERTICES if max_depth == -1 else max(1, min(LIGHT_VERTICES, max_depth - 1))


def bytes_per_sample(max_depth: int) -> int:
    """Memory of one sample in a pass: its light vertices and splats (24 + 6 words a slot), camera sums, rng."""
    return 4 * (light_slots(max_depth) * (24 + 6) + 8) + 16


def mis(x):
    """The power heuristic's x^β."""
    return x ** BETA


class LightVertex:
    """A stored light vertex y_j (j ≥ 1), for every sample and j: flat arrays of n · slots (:func:`light_slots`)."""
    DRJIT_STRUCT = {"p": mi.Point3f, "n": mi.Normal3f, "sh_n": mi.Normal3f, "sh_s": mi.Vector3f, "uv": mi.Point2f,
                    "wi": mi.Vector3f,
                    "bsdf": mi.UInt32, "beta": mi.Spectrum, "dvcm": mi.Float, "dvc": mi.Float, "valid": mi.Bool}


class Splat:
    """A light vertex joined to the camera (t = 1): where it lands, what it adds, whether it does."""
    DRJIT_STRUCT = {"uv": mi.Point2f, "value": mi.Spectrum, "valid": mi.Bool}


def _surface(p, n, sh_n, sh_s, uv, wi):
    """A SurfaceInteraction3f for BSDF queries at a stored vertex: its whole shading frame (anisotropic BSDFs)."""
    si = dr.zeros(mi.SurfaceInteraction3f, dr.width(p))
    si.p, si.n, si.uv, si.t = p, n, uv, mi.Float(1.0)
    si.sh_frame = mi.Frame3f(sh_s, dr.cross(sh_n, sh_s), sh_n)
    si.wi = si.sh_frame.to_local(wi)
    return si


def _pdf_towards(bsdf, ctx, si, wi_world, wo_world, active):
    """Solid-angle density of ``bsdf`` scattering light arriving from ``wi_world`` into ``wo_world``."""
    swapped = mi.SurfaceInteraction3f(si)
    swapped.wi = si.to_local(wi_world)
    return bsdf.pdf(ctx, swapped, si.to_local(wo_world), active)


def _connectible(bsdf, active):
    return active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)


def _bounce(rng, bsdf, ctx, si, dvcm, dvc, active):
    """Sample the BSDF at ``si`` and update (d_VCM, d_VC); returns (bs, weight, wo, dvcm, dvc)."""
    bs, weight = bsdf.sample(ctx, si, rng.next_float32(), mi.Point2f(rng.next_float32(), rng.next_float32()),
                             active)
    wo = si.to_world(bs.wo)
    delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
    other = mi.BSDFContext(mi.TransportMode.Importance if ctx.mode == mi.TransportMode.Radiance
                           else mi.TransportMode.Radiance)
    pdf_rev = _pdf_towards(bsdf, other, si, wo, si.to_world(si.wi), active & ~delta)
    cos_out = dr.abs(dr.dot(si.n, wo))
    smooth_dvc = mis(cos_out / bs.pdf) * (dvc * mis(pdf_rev) + dvcm)
    dvc = dr.select(delta, dvc * mis(cos_out), smooth_dvc)
    dvcm = dr.select(delta, 0.0, mis(dr.rcp(bs.pdf)))
    return bs, weight, wo, dvcm, dvc


def _roulette(rng, beta, eta, depth, rr_depth, active, scale=1.0):
    """Mitsuba path's rule: from depth rr_depth on, continue with q = min(max β · η² · scale, 0.95);
    ``scale`` = 1 / max β₀ on the light side, whose β starts at L_e / p, not 1."""
    q = dr.minimum(dr.max(beta) * dr.square(eta) * scale, 0.95)
    roulette = active & (depth >= rr_depth)
    survive = ~roulette | (rng.next_float32() < q)
    return dr.select(roulette, beta * dr.rcp(q), beta), active & survive


def light_walk(scene, sensor, table, rng, n, slots, max_depth, rr_depth, inv_spp):
    """Trace every sample's light subpath; returns its (LightVertex, Splat) arrays of n · ``slots`` (the walk stops
    there), each sample's number of light vertices reached (those without a smooth BSDF are stored invalid)
    and the random number generator as the walk left it."""
    index, selection_weight, _ = scene.sample_emitter(rng.next_float32())
    emitter = dr.gather(mi.EmitterPtr, scene.emitters_dr(), index)
    u_pos = mi.Point2f(rng.next_float32(), rng.next_float32())
    u_dir = mi.Point2f(rng.next_float32(), rng.next_float32())
    ray, weight = emitter.sample_ray(0.0, rng.next_float32(), u_pos, u_dir)
    ps, _ = emitter.sample_position(0.0, u_pos)
    delta_light = mi.has_flag(emitter.flags(), mi.EmitterFlags.DeltaPosition)
    # an environment's y₀ lies on the disk across the scene, facing the ray: no cosine, no distance
    infinite = table.is_infinite(emitter)
    normal = dr.select(delta_light | infinite, mi.Normal3f(0.0), ps.n)
    pdf_dir = table.pdf_direction(emitter, ps.p, normal, ray.d, ray.wavelengths)
    cos_light = dr.select(delta_light | infinite, 1.0, dr.abs(dr.dot(normal, ray.d)))
    emission = table.pdf_position(emitter) * pdf_dir          # p(y₀) p(y₀ → y₁), selection included
    # p_direct(y₀) / p_emission: p_direct is p(y₀) (area), or for an environment P_sel p(ω) (solid angle)
    dvcm = mis(dr.select(infinite, dr.rcp(table.disk_density(emitter, infinite)), dr.rcp(pdf_dir)))
    dvc = dr.select(delta_light, 0.0, mis(cos_light / emission))
    beta = weight * selection_weight
    scale = dr.select(dr.max(beta) > 0, dr.rcp(dr.max(beta)), 0.0)   # Russian roulette on β / max β₀
    seen = _emitter_to_camera(scene, sensor, table, emitter, ps, selection_weight, delta_light | infinite, rng,
                              inv_spp)
    # not zeroed: every walk writes its slots 0 … light_count − 1, and nothing reads the others
    vertices = dr.empty(LightVertex, n * slots)
    splats = dr.empty(Splat, n * slots)
    stride = dr.opaque(mi.UInt32, slots)
    lane = dr.arange(mi.UInt32, n) * stride
    depth = mi.UInt32(0)
    prev = mi.Point3f(ps.p)
    eta = mi.Float(1.0)
    active = dr.any(weight != 0) & (pdf_dir > 0) & (max_depth >= 2)

    def body(rng, ray, prev, beta, eta, dvcm, dvc, depth, active):
        si = scene.ray_intersect(ray, active)
        valid = active & si.is_valid()
        cos_in = dr.abs(dr.dot(si.n, ray.d))
        from_disk = infinite & (depth == 0)      # the disk's density is per area across the ray already
        dvcm = dvcm * dr.select(from_disk, 1.0, mis(dr.squared_norm(si.p - prev))) / mis(cos_in)
        dvc = dvc / mis(cos_in)
        bsdf = si.bsdf(ray)
        store = _connectible(bsdf, valid)
        v = LightVertex()
        v.p, v.n, v.sh_n, v.sh_s, v.uv, v.wi = si.p, si.n, si.sh_frame.n, si.sh_frame.s, si.uv, -ray.d
        v.bsdf, v.beta, v.dvcm, v.dvc, v.valid = dr.reinterpret_array(mi.UInt32, bsdf), beta, dvcm, dvc, store
        dr.scatter(vertices, v, lane + depth, active)
        dr.scatter(splats, _to_camera(scene, sensor, si, bsdf, v, store, rng, inv_spp), lane + depth, active)
        bs, weight, wo, dvcm, dvc = _bounce(rng, bsdf, IMPORTANCE, si, dvcm, dvc, valid)
        beta = beta * weight * adjoint_correction(si, bs.wo, wo)
        eta = eta * bs.eta
        depth = depth + 1
        beta, active = _roulette(rng, beta, eta, depth, rr_depth, valid & dr.any(beta != 0), scale)
        # the next vertex y_{depth+1} and the camera make depth + 2 segments
        return rng, si.spawn_ray(wo), si.p, beta, eta, dvcm, dvc, depth, active & (depth < stride) \
            & (depth + 2 <= max_depth)

    state = dr.while_loop(state=(rng, ray, prev, beta, eta, dvcm, dvc, depth, active),
                          cond=lambda *state: state[-1], body=body)
    return vertices, splats, state[7], state[0], seen


def _emitter_to_camera(scene, sensor, table, emitter, ps, selection_weight, unseen, rng, inv_spp) -> Splat:
    """(1, 1): the emitter point y₀ seen by the pinhole, weighted against the camera hitting it, (0, 2).
    ``unseen``: where y₀ cannot be seen (a point light, an environment's disk)."""
    si = dr.zeros(mi.SurfaceInteraction3f, dr.width(ps.p))
    si.p, si.n, si.sh_frame, si.uv = ps.p, ps.n, mi.Frame3f(ps.n), ps.uv
    active = ~unseen
    ds, importance = sensor.sample_direction(si, mi.Point2f(rng.next_float32(), rng.next_float32()), active)
    active = active & (ds.pdf > 0) & (importance[0] > 0) & (ps.pdf > 0)
    active = active & ~scene.ray_test(si.spawn_ray_to(ds.p), active)
    si.wi = si.sh_frame.to_local(ds.d)                          # the emitter evaluated towards the camera
    cos_light = dr.abs(dr.dot(ps.n, ds.d))
    emitted = emitter.eval(si, active) * cos_light * importance * selection_weight / ps.pdf
    camera_pdf = importance[0] * cos_light                      # the camera's area density of y₀
    weight = dr.rcp(1.0 + mis(camera_pdf / table.pdf_position(emitter, active)))
    splat = Splat()
    splat.uv, splat.valid = ds.uv, active
    splat.value = dr.select(active & dr.isfinite(weight), emitted * weight * inv_spp, 0.0)
    return splat


def _to_camera(scene, sensor, si, bsdf, v, active, rng, inv_spp) -> Splat:
    """t = 1: the light vertex at ``si`` joined to the pinhole, weighted against every other strategy."""
    ds, importance = sensor.sample_direction(si, mi.Point2f(rng.next_float32(), rng.next_float32()), active)
    active = active & (ds.pdf > 0) & (importance[0] > 0)    # not &=: the caller's mask stays
    active = active & ~scene.ray_test(si.spawn_ray_to(ds.p), active)
    wo = si.to_local(ds.d)
    f = bsdf.eval(IMPORTANCE, si, wo, active) * adjoint_correction(si, wo, ds.d)
    pdf_rev = _pdf_towards(bsdf, RADIANCE, si, ds.d, v.wi, active)
    camera_pdf = importance[0] * dr.abs(dr.dot(si.n, ds.d))    # the camera's area density of this vertex
    weight = dr.rcp(1.0 + mis(camera_pdf) * (v.dvcm + v.dvc * mis(pdf_rev)))
    splat = Splat()
    splat.uv, splat.valid = ds.uv, active
    splat.value = dr.select(active & dr.isfinite(weight), v.beta * f * importance * weight * inv_spp, 0.0)
    return splat


def camera_walk(scene, sensor, table, rng, ray, vertices, light_count, slots, max_depth, rr_depth) -> mi.Spectrum:
    """Trace every sample's camera subpath and connect each vertex by every strategy (its light vertices in
    ``slots`` a sample); returns Σ w C."""
    n = dr.width(light_count)
    lane = dr.arange(mi.UInt32, n) * dr.opaque(mi.UInt32, slots)
    L, beta = mi.Spectrum(0.0), mi.Spectrum(1.0)
    eta, dvcm, dvc = mi.Float(1.0), mi.Float(0.0), mi.Float(0.0)
    depth, prev, active = mi.UInt32(0), mi.Point3f(ray.o), mi.Bool(True)

    def body(rng, ray, prev, L, beta, eta, dvcm, dvc, depth, active):
        si = scene.ray_intersect(ray, active)
        valid = active & si.is_valid()
        cos_in = dr.abs(dr.dot(si.n, ray.d))
        first = depth == 0
        if table.infinite:
            L = L + _escape(scene, table, si, ray, beta, dvcm, dvc, first, active & ~valid)
        _, importance = sensor.sample_direction(si, mi.Point2f(0.5), valid & first)
        dvcm = dr.select(first, mis(dr.rcp(importance[0] * cos_in)),
                         dvcm * mis(dr.squared_norm(si.p - prev)) / mis(cos_in))
        dvc = dr.select(first, 0.0, dvc / mis(cos_in))
        depth = depth + 1
        L = L + _emitter_hit(scene, table, si, ray, beta, dvcm, dvc, depth, valid)
        bsdf = si.bsdf(ray)
        connect = _connectible(bsdf, valid & (depth < max_depth))
        L = L + _next_event(scene, table, rng, si, bsdf, beta, dvcm, dvc, connect)
        # light vertex y_{j+1} joined to z_depth: depth + j + 2 segments
        joinable = dr.minimum(light_count, dr.maximum(max_depth, depth + 1) - depth - 1)
        L = L + _joins(scene, si, bsdf, beta, dvcm, dvc, vertices, lane, joinable, connect)
        bs, weight, wo, dvcm, dvc = _bounce(rng, bsdf, RADIANCE, si, dvcm, dvc, valid)
        beta = beta * weight
        eta = eta * bs.eta
        beta, active = _roulette(rng, beta, eta, depth, rr_depth, valid & dr.any(beta != 0))
        return rng, si.spawn_ray(wo), si.p, L, beta, eta, dvcm, dvc, depth, active & (depth < max_depth)

    state = dr.while_loop(state=(rng, ray, prev, L, beta, eta, dvcm, dvc, depth, active),
                          cond=lambda *state: state[-1], body=body)
    return state[3]


def _emitter_hit(scene, table, si, ray, beta, dvcm, dvc, depth, valid):
    """s = 0: the camera vertex lies on an emitter (seen directly, its other strategy is (1, 1))."""
    emitter = si.emitter(scene, valid)
    on_light = valid & (dr.reinterpret_array(mi.UInt32, emitter) != 0)
    p_pos = table.pdf_position(emitter, on_light)
    p_dir = table.pdf_direction(emitter, si.p, si.n, -ray.d, si.wavelengths, on_light, area_only=True)
    others = mis(p_pos) * dvcm + mis(p_pos * p_dir) * dvc
    weight = dr.rcp(1.0 + others)
    return dr.select(on_light & dr.isfinite(weight), beta * emitter.eval(si, on_light) * weight, 0.0)


def _escape(scene, table, si, ray, beta, dvcm, dvc, first, active):
    """s = 0 on an environment: the camera ray escapes. Seen from the camera nothing else finds it (weight 1);
    after a bounce weighted against next-event estimation (d_VCM) and the light subpaths from its disk (d_VC),
    with the (d_VCM, d_VC) the bounce left, no distance or cosine at the far end."""
    emitter = si.emitter(scene, active)
    active = table.is_infinite(emitter, active)
    p_direct = table.pdf_environment(emitter, ray.d, active)
    p_emission = p_direct * table.disk_density(emitter, active)
    weight = dr.select(first, 1.0, dr.rcp(1.0 + mis(p_direct) * dvcm + mis(p_emission) * dvc))
    return dr.select(active & dr.isfinite(weight), beta * emitter.eval(si, active) * weight, 0.0)


def _next_event(scene, table, rng, si, bsdf, beta, dvcm, dvc, active):
    """s = 1: a light point sampled by Mitsuba's ``sample_emitter_direction`` (shadow ray included)."""
    ds, emitted = scene.sample_emitter_direction(si, mi.Point2f(rng.next_float32(), rng.next_float32()),
                                                 True, active)
    active = active & (ds.pdf > 0)     # a new mask: &= would change the caller's
    f, pdf_fwd = bsdf.eval_pdf(RADIANCE, si, si.to_local(ds.d), active)
    pdf_rev = _pdf_towards(bsdf, IMPORTANCE, si, ds.d, si.to_world(si.wi), active)
    d2 = dr.square(ds.dist)
    light_normal = dr.select(ds.delta, mi.Normal3f(0.0), ds.n)
    cos_light = dr.select(ds.delta, 1.0, dr.abs(dr.dot(light_normal, ds.d)))
    p_pos = table.pdf_position(ds.emitter, active)
    cos_here = dr.abs(dr.dot(si.n, ds.d))
    infinite = table.is_infinite(ds.emitter, active)
    p_emit = table.pdf_direction(ds.emitter, ds.p, light_normal, -ds.d, si.wavelengths, active & ~infinite) \
        * cos_here / d2                                         # the light's area density of this vertex
    w_light = dr.select(ds.delta, 0.0, mis(pdf_fwd * cos_light / d2 / p_pos))
    if table.infinite:
        # an environment: its light subpaths reach this vertex from the disk, P_sel p(ω) / (π r²) · cos,
        # relative to next-event estimation's P_sel p(ω); the BSDF's density is per solid angle too
        p_emit = dr.select(infinite, table.disk_density(ds.emitter, infinite) * cos_here, p_emit)
        w_light = dr.select(infinite, mis(pdf_fwd / table.pdf_environment(ds.emitter, ds.d, infinite)), w_light)
    w_camera = mis(p_emit) * (dvcm + dvc * mis(pdf_rev))
    weight = dr.rcp(1.0 + w_light + w_camera)
    return dr.select(active & dr.isfinite(weight), beta * f * emitted * weight, 0.0)


def _joins(scene, si, bsdf, beta, dvcm, dvc, vertices, lane, light_count, active):
    """s ≥ 2: the camera vertex ``si`` joined to each stored light vertex of its sample (a symbolic loop)."""
    wi_world = si.to_world(si.wi)

    def body(j, total):
        y = dr.gather(LightVertex, vertices, lane + j, active)
        use = active & y.valid
        to_y = y.p - si.p
        d2 = dr.squared_norm(to_y)
        d = to_y * dr.rsqrt(d2)
        f_z, pz_fwd = bsdf.eval_pdf(RADIANCE, si, si.to_local(d), use)
        pz_rev = _pdf_towards(bsdf, IMPORTANCE, si, d, wi_world, use)
        bsdf_y = dr.reinterpret_array(mi.BSDFPtr, y.bsdf)
        si_y = _surface(y.p, y.n, y.sh_n, y.sh_s, y.uv, y.wi)
        wo_y = si_y.to_local(-d)
        f_y, py_fwd = bsdf_y.eval_pdf(IMPORTANCE, si_y, wo_y, use)
        py_rev = _pdf_towards(bsdf_y, RADIANCE, si_y, -d, y.wi, use)
        contribution = beta * f_z * f_y * adjoint_correction(si_y, wo_y, -d) * y.beta / d2
        use &= (d2 > 0) & dr.any(contribution != 0)
        use &= ~scene.ray_test(si.spawn_ray_to(y.p), use)
        w_light = mis(pz_fwd * dr.abs(dr.dot(y.n, d)) / d2) * (y.dvcm + y.dvc * mis(py_rev))
        w_camera = mis(py_fwd * dr.abs(dr.dot(si.n, d)) / d2) * (dvcm + dvc * mis(pz_rev))
        weight = dr.rcp(1.0 + w_light + w_camera)
        total = total + dr.select(use & dr.isfinite(weight), contribution * weight, 0.0)
        return j + 1, total

    j, total = dr.while_loop(state=(mi.UInt32(0), mi.Spectrum(0.0)),
                             cond=lambda j, total: active & (j < light_count), body=body)
    return total


BYTES_PER_SAMPLE = bytes_per_sample(-1)   # unbounded: LIGHT_VERTICES slots


def render(scene, sensor, table, film, spp: int, seed: int, max_depth: int, rr_depth: int, pass_bytes: int) -> None:
    """Render ``spp`` samples of every pixel into ``film`` (:class:`.film.Film`) in passes of whole samples,
    each pass as many consecutive samples (numbered pixel · spp + j) as ``pass_bytes`` holds."""
    width, height = (int(v) for v in sensor.film().crop_size())
    total = width * height * spp
    lanes = max(1, min(total, pass_bytes // bytes_per_sample(max_depth)))
    for start in range(0, total, lanes):
        _render_pass(scene, sensor, table, film, width, height, spp, seed, start, min(lanes, total - start),
                     max_depth, rr_depth)


def _render_pass(scene, sensor, table, film, width, height, spp, seed, start, n, max_depth, rr_depth):
    # opaque: a new spp, seed or pass start compiles no new kernel
    sample = dr.arange(mi.UInt32, n) + dr.opaque(mi.UInt32, start)
    pixel = sample // dr.opaque(mi.UInt32, spp)
    v0, v1 = mi.sample_tea_32(dr.opaque(mi.UInt32, seed), sample)
    rng = mi.PCG32()
    rng.seed(mi.UInt64(v0) + mi.UInt64(sample), mi.UInt64(v1) + mi.UInt64(sample))
    width_u = dr.opaque(mi.UInt32, width)
    pos = mi.Vector2u(pixel % width_u, pixel // width_u)
    pos_f = mi.Vector2f(pos) + mi.Vector2f(rng.next_float32(), rng.next_float32())
    scale = dr.rcp(mi.Vector2f(dr.opaque(mi.Float, width), dr.opaque(mi.Float, height)))
    ray, _ = sensor.sample_ray(0.0, rng.next_float32(), pos_f * scale, mi.Point2f(0.5))
    inv_spp = dr.opaque(mi.Float, 1.0 / spp)
    slots = light_slots(max_depth)
    max_depth = dr.opaque(mi.UInt32, UNBOUNDED if max_depth == -1 else max_depth)
    # while_loop hands back its final state: the camera walk goes on with the light walk's generator
    vertices, splats, light_count, rng, seen = light_walk(scene, sensor, table, rng, n, slots, max_depth, rr_depth,
                                                         inv_spp)
    dr.eval(vertices, splats, light_count, rng, seen)
    L = camera_walk(scene, sensor, table, rng, ray, vertices, light_count, slots, max_depth, rr_depth)
    dr.eval(L)
    film.put_splat(film.landing(seen.uv), [seen.value[i] for i in range(3)])   # 0 where it lands nowhere
    _put_splats(film, splats, light_count, slots)
    film.put_camera(pixel, pos_f, [L[0], L[1], L[2], mi.Float(1.0)])


def _put_splats(film, splats, light_count, slots) -> None:
    """Hand the film only the splats that land (slots a walk wrote and whose join to the camera held)."""
    slot = dr.arange(mi.UInt32, dr.width(splats.valid))
    stride = dr.opaque(mi.UInt32, slots)
    written = (slot % stride) < dr.gather(mi.UInt32, light_count, slot // stride)
    keep = dr.compress(dr.select(written, splats.valid, False))
    uv = dr.gather(mi.Point2f, splats.uv, keep)
    value = dr.gather(mi.Spectrum, splats.value, keep)
    film.put_splat(film.landing(uv), [value[i] for i in range(3)])
