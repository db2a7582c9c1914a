r"""Vertex radiosities by a gather at each vertex: what Gouraud display interpolates (``vertices=gather``).

Averaging the patches around a vertex (``vertices=average``) puts at a boundary vertex — a crease
between the floor and a wall, the edge of a shadow — the value half a patch inward, and the display
smears it across the triangle. Instead, once the patches' radiosities B_j are solved, each
vertex v of each surface gathers them directly (Wallace, Elmquist & Haines 1989 evaluate the
radiosity at the vertices of the receiving mesh the same way):

.. math:: B_v = E_v + ρ_v \Big( H_{0,v} + \sum_j F_{v→j} V_{vj} \, B_j \Big) ,

B_j the solver's iterate before its last (Jacobi: one bounce fewer than the patches hold, so the gather
gives the vertex exactly the patches' bounces: the ladder ``iterations=K`` is kept; E_v alone after
no iteration),

F_{v→j} the analytic point-to-triangle factor (:mod:`.analytic`), V_vj the visibility of ``rays``
shadow rays to strata of j, H_{0,v} the delta lights' first shot at v, ρ_v and E_v the
area-weighted means over the patches around v on that surface (the environment's irradiance too).
A vertex is taken a thousandth of the way towards the centroid of its triangles, so that a vertex
on a crease does not lie on the edge of the other surface's triangles (where the contour integral
is singular). Vertices are never shared between surfaces, so nothing mixes across a crease.
"""

from __future__ import annotations

import numpy as np

from . import analytic, lights

INSET = 0.05       # the share of the way from a vertex towards its triangles' centroid where it gathers


def _around(p, side: int):
    """(per-vertex area, area-weighted means of triangle centroid and normal), one side of the mesh."""
    patch = p.side_patch[:, side]
    has = patch >= 0
    weight = np.where(has, p.areas, 0.0)
    idx = p.triangles.reshape(-1)
    V = len(p.vertices)
    area = np.bincount(idx, np.repeat(weight, 3), V)
    centroid = p.vertices[p.triangles].astype(np.float64).mean(axis=1)
    sign = 1.0 if side == 0 else -1.0
    mean = lambda x: np.stack([np.bincount(idx, np.repeat(weight * x[:, c], 3), V)   # noqa: E731
                               for c in range(3)], 1) / np.maximum(area, 1e-300)[:, None]
    normal = mean(p.normals * sign)
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-30)[:, None]
    return area, mean(centroid), normal


def vertex_radiance(solution, scene, rays: int = 4, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """L = B_v / π at every vertex (V, 3), for the front and the back sides (0 where a side has no patch)."""
    p = solution.patches
    sources = analytic.Geometry.of_patches(p)
    occluders = solution.tracer.scene
    rho_v = p.vertex_values(p.reflectance)
    emission_v = p.vertex_values(p.emission)
    environment_v = p.vertex_values(solution.environment) if solution.environment is not None else (0.0, 0.0)
    out = []
    for side in (0, 1):
        area, centre, normal = _around(p, side)
        used = np.flatnonzero(area > 0)
        radiance = np.zeros((len(p.vertices), 3))
        if len(used):
            x = p.vertices[used].astype(np.float64)
            x = x + INSET * (centre[used] - x)
            receivers = analytic.Geometry.of_points(x, normal[used], sources.size)
            previous = solution.result.previous
            H = np.zeros((len(used), 3))
            if previous is not None:
                H = analytic.gather(receivers, sources, occluders, previous, rays, seed + 7 * (side + 1))
                H += lights.first_shot_at(scene, x, normal[used], occluders)
                env = environment_v[side]
                H += env[used] if isinstance(env, np.ndarray) else 0.0
            radiance[used] = (emission_v[side][used] + rho_v[side][used] * H) / np.pi
        out.append(radiance)
    return out[0], out[1]
