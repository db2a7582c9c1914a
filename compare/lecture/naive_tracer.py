"""The lecture's naive light tracer, counted: how many light paths ever reach the eye on their own.

A light path starts on an emitter (Mitsuba's ``Scene.sample_emitter_ray``) and bounces by BSDF
sampling; the lecture's forward tracer counts it only if one of its segments passes through the
camera's lens. Through a pinhole (radius 0) none can; :func:`lens_hits` counts the paths that pass
within ``radius`` of the camera's centre, a lens of that radius. Mitsuba's ``ptracer`` instead
joins *every* vertex of every light path to the camera with a shadow ray (next event estimation
toward the eye), so none of its work is wasted on waiting for a hit: the number of those
vertices is returned beside the hits.

References
----------
Veach, E. (1997). Robust Monte Carlo Methods for Light Transport Simulation, ch. 10 (the t = 0
and t = 1 strategies: a light path hitting the lens, and one joined to it).
"""

from __future__ import annotations

import dataclasses

import drjit as dr
import mitsuba as mi

__all__ = ["lens_hits", "LensHits"]


@dataclasses.dataclass(frozen=True)
class LensHits:
    paths: int        # light paths traced
    hits: int         # of them, those with a segment through the lens
    vertices: int     # surface vertices of all paths: what ptracer joins to the camera
    radius: float     # the lens radius (scene units)


def lens_hits(mi_scene, radius: float, paths: int = 1 << 18, max_depth: int = 5, seed: int = 0) -> LensHits:
    """Trace ``paths`` light paths of up to ``max_depth`` segments in ``mi_scene``; count those that pass
    within ``radius`` of its first sensor's centre.

    Examples
    --------
    >>> from compare.engine.render import load_scene, SceneSpec
    >>> box = load_scene(SceneSpec.of("cornell-box", resolution=8))
    >>> lens_hits(box, 0.0, 4096).hits, lens_hits(box, 100.0, 4096).hits     # a pinhole; a lens holding the room
    (0, 4096)
    """
    eye = mi_scene.sensors()[0].world_transform() @ mi.Point3f(0.0)
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, paths)
    ray, _, _ = mi_scene.sample_emitter_ray(0.0, sampler.next_1d(), sampler.next_2d(), sampler.next_2d(), True)
    alive = mi.Bool(True)       # the path goes on
    through = mi.Bool(False)    # a segment of it passed through the lens
    vertices = mi.UInt32(0)     # surface vertices the path made (ptracer joins each to the eye)
    importance = mi.BSDFContext(mi.TransportMode.Importance)
    for _ in range(max_depth):
        si = mi_scene.ray_intersect(ray, alive)
        t_end = dr.select(si.is_valid(), si.t, dr.inf)
        t_near = dr.clip(dr.dot(eye - ray.o, ray.d), 0.0, t_end)    # closest point of the segment to the eye
        through |= alive & (dr.squared_norm(ray(t_near) - eye) <= radius * radius)
        alive &= si.is_valid() & ~through
        vertices += dr.select(alive, mi.UInt32(1), mi.UInt32(0))
        bs, weight = si.bsdf().sample(importance, si, sampler.next_1d(), sampler.next_2d(), alive)
        alive &= dr.any(weight != 0.0)
        ray = si.spawn_ray(si.to_world(bs.wo))
    return LensHits(paths, int(dr.count(through)[0]), int(dr.sum(vertices)[0]), float(radius))
