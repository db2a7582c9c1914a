r"""Form factors as the analytic unoccluded point-to-triangle factor times a ray-cast visibility.

From a point x with unit normal n, the fraction of x's cosine-weighted hemisphere that a
polygon with corners p_0 … p_{k−1} covers is the contour integral (Nishita & Nakamae 1985;
Baum, Rushmeier & Winget 1989)

.. math:: F_{x→j} = \frac{1}{2π} \Big| \sum_{e} γ_e \, n · \frac{R_e × R_{e+1}}{|R_e × R_{e+1}|} \Big| ,

R_e = p_e − x the corners seen from x, γ_e the angle between R_e and R_{e+1}. It is exact
for the unoccluded polygon, once the polygon is clipped to x's upper half-space (the
closing segment of the clip lies in x's tangent plane, where n·(R × R') = 0, so only the
clipped original edges contribute).

The patch-to-patch factor is a quadrature over patch i at ``rays`` fixed points x_s
(a low-discrepancy set, the same for every j, so the unoccluded rows of a closed scene sum
to 1 exactly), each multiplied by the visibility V(x_s, y_s) of one shadow ray to a point y_s
of patch j (the same set, shifted at random per pair: Cranley–Patterson rotation),

.. math:: \hat F_{ij} = \frac{1}{m} \sum_{s=1}^{m} F_{x_s→j} \, V(x_s, y_s) .

Noise remains only where j is partly hidden from i (penumbrae): a pair that is fully seen
or fully hidden is exact up to the quadrature. All pairs are evaluated in drjit kernels of
:data:`MAX_LANES` pairs each; F is dense float32, N² × 4 bytes.

References
----------
T. Nishita, E. Nakamae, "Continuous tone representation of three-dimensional objects taking
account of shadows and interreflection", SIGGRAPH 1985.
D. R. Baum, H. E. Rushmeier, J. M. Winget, "Improving radiosity solutions through the use of
analytically determined form-factors", SIGGRAPH 1989.
J. R. Wallace, K. A. Elmquist, E. A. Haines, "A ray tracing algorithm for progressive
radiosity", SIGGRAPH 1989.
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

MAX_LANES = 1 << 21            # pairs per drjit launch (each lane holds `rays` shadow rays)
BYTES_PER_PAIR = 4             # a dense float32 F entry
# a corner this close to a plane (× the largest patch's side) lies in it: float32 rounding of coplanar patches
COPLANAR = 1e-4
RAYS = (1, 4, 16, 64)          # shadow rays per pair: 4^l, one per sub-triangle of l midpoint splits


def subtriangles(m: int) -> np.ndarray:
    """The m = 4^l triangles (m, 3, 3) of barycentric corners that l midpoint splits of a triangle
    make: equal areas, so their centroids are a quadrature exact for linear functions."""
    level = round(math.log(m, 4)) if m >= 1 else -1
    if m < 1 or 4 ** level != m:
        raise ValueError(f"subtriangles: m must be a power of 4, got {m}")
    tris = np.eye(3)[None]
    for _ in range(level):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tris = np.concatenate([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (bc, ca, ab))])
    return tris


def _edge_term(n, pa, pb):
    """γ n·(pa × pb)/|pa × pb| of one edge seen from the origin (0 for a degenerate edge)."""
    cross = dr.cross(pa, pb)
    length = dr.norm(cross)
    gamma = dr.atan2(length, dr.dot(pa, pb))
    return dr.select(length > 0, gamma * dr.dot(n, cross) / dr.maximum(length, 1e-30), 0.0)


def point_to_triangle(x, n, a, b, c):
    """F from the point x (normal n) to the triangle (a, b, c), unoccluded, clipped to n·(p−x) ≥ 0.

    Works on drjit arrays (one lane per pair) and returns a mi.Float ≥ 0; the side of the
    triangle that faces x is not checked here (the caller masks pairs that face away). A
    clipped triangle's contour runs along its edges above x's horizon and back along the
    horizon, from where it dips below to where it comes back up (that segment counts too)."""
    corners = (a - x, b - x, c - x)
    d = [dr.dot(n, r) for r in corners]
    total = mi.Float(0.0)
    exit_point, entry_point, clipped = dr.zeros(mi.Vector3f), dr.zeros(mi.Vector3f), mi.Bool(False)
    for e in range(3):
        ra, rb, da, db = corners[e], corners[(e + 1) % 3], d[e], d[(e + 1) % 3]
        t = da / dr.select(da != db, da - db, 1.0)
        cut = dr.fma(rb - ra, t, ra)
        leaves, enters = (da >= 0) & (db < 0), (da < 0) & (db >= 0)
        exit_point = dr.select(leaves, cut, exit_point)
        entry_point = dr.select(enters, cut, entry_point)
        clipped |= leaves
        pa = dr.select(da >= 0, ra, cut)
        pb = dr.select(db >= 0, rb, cut)
        total += dr.select((da >= 0) | (db >= 0), _edge_term(n, pa, pb), 0.0)
    total += dr.select(clipped, _edge_term(n, exit_point, entry_point), 0.0)
    return dr.abs(total) * (0.5 / math.pi)


class Geometry:
    """Triangles' corners and normals as drjit arrays, gathered per lane by id."""

    def __init__(self, corners: np.ndarray, normals: np.ndarray, size: float):
        self.count = len(corners)
        self.p0, self.p1, self.p2 = (mi.Point3f(*corners[:, k].T.astype(np.float32)) for k in range(3))
        self.n = mi.Vector3f(*np.asarray(normals).T.astype(np.float32))
        self.size = float(size)

    @classmethod
    def of_patches(cls, patches) -> "Geometry":
        corners = patches.vertices[patches.triangles[patches.triangle]].astype(np.float64)
        return cls(corners, patches.patch_normals, np.sqrt(patches.patch_areas.max()))

    @classmethod
    def of_points(cls, points: np.ndarray, normals: np.ndarray, size: float) -> "Geometry":
        """Points as degenerate triangles: every quadrature point is the point itself, so its
        ``rays`` shadow rays go to ``rays`` strata of each patch (a point-to-patch factor)."""
        return cls(np.repeat(np.asarray(points, dtype=np.float64)[:, None], 3, axis=1), normals, size)

    def gather(self, ids, active=True):
        g = lambda array, kind: dr.gather(kind, array, ids, active)   # noqa: E731
        return (g(self.p0, mi.Point3f), g(self.p1, mi.Point3f), g(self.p2, mi.Point3f), g(self.n, mi.Vector3f))


def _shadow_free(occluders, x, n, y, active):
    """True where the segment x → y crosses no triangle of ``occluders`` (offset off both ends)."""
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.p, si.n = x, mi.Normal3f(n)
    ray = si.spawn_ray_to(y)
    ray.maxt = ray.maxt * (1.0 - 1e-4)
    return ~occluders.ray_test(ray, active)


def _facing(receivers, sources, i, j, same):
    """Pairs that can exchange light: i ≠ j (when ``same``), some corner of j above i's plane and some
    corner of i in front of j's plane (the others are skipped before the costly kernel)."""
    a_i, b_i, c_i, n_i = receivers.gather(i)
    a_j, b_j, c_j, n_j = sources.gather(j)
    eps = COPLANAR * sources.size
    above = (dr.dot(n_i, a_j - a_i) > eps) | (dr.dot(n_i, b_j - a_i) > eps) | (dr.dot(n_i, c_j - a_i) > eps)
    front = (dr.dot(n_j, a_i - a_j) > eps) | (dr.dot(n_j, b_i - a_j) > eps) | (dr.dot(n_j, c_i - a_j) > eps)
    return above & front & ((i != j) if same else True)


def _above_horizon(x, n, y, corners):
    """y, or, where y lies below x's horizon (outside the clipped part of j that F counts), the point
    halfway from where the segment y → j's highest corner crosses the horizon to that corner (inside
    j, which is convex, and above the horizon: a shadow ray aimed below it would pass through the
    surface x lies on, or under a box standing on it)."""
    heights = [dr.dot(n, c - x) for c in corners]
    top, top_height = corners[0], heights[0]
    for c, h in zip(corners[1:], heights[1:]):
        higher = h > top_height
        top, top_height = dr.select(higher, c, top), dr.select(higher, h, top_height)
    height = dr.dot(n, y - x)
    crossing = dr.clip(-height / dr.maximum(top_height - height, 1e-30), 0.0, 1.0)
    return dr.select(height > 0, y, dr.lerp(y, top, 0.5 * (1.0 + crossing)))


def _pair_kernel(receivers, sources, occluders, i, j, rays, seed, pair_index):
    """F̂_ij for the lanes' pairs (mi.UInt32 i, j): the quadrature of point-to-triangle factors at
    the fixed points of i, each times one shadow ray to a stratified point of j."""
    a_i, b_i, c_i, n_i = receivers.gather(i)
    a_j, b_j, c_j, n_j = sources.gather(j)
    rng = mi.PCG32(dr.width(i), dr.opaque(mi.UInt64, (seed * 0x9E3779B97F4A7C15 + 0x2545F491) % 2**64),
                   pair_index)
    total = mi.Float(0.0)
    for w0, w1, w2 in subtriangles(rays):       # the corners (barycentric) of one sub-triangle
        bx = (w0 + w1 + w2) / 3.0
        x = a_i * float(bx[0]) + b_i * float(bx[1]) + c_i * float(bx[2])
        unoccluded = point_to_triangle(x, n_i, a_j, b_j, c_j)
        live = (dr.dot(n_j, x - a_j) > COPLANAR * sources.size) & (unoccluded > 0)
        # y: uniform in the sub-triangle s of j (stratified: one shadow ray per stratum)
        u, v = rng.next_float32(), rng.next_float32()
        fold = u + v > 1.0
        u, v = dr.select(fold, 1.0 - u, u), dr.select(fold, 1.0 - v, v)
        by = [float(w0[k]) + u * float(w1[k] - w0[k]) + v * float(w2[k] - w0[k]) for k in range(3)]
        y = a_j * by[0] + b_j * by[1] + c_j * by[2]
        y = _above_horizon(x, n_i, y, (a_j, b_j, c_j))
        seen = _shadow_free(occluders, x, n_i, y, live)
        total += dr.select(live & seen, unoccluded, 0.0)
    return total / float(rays)


def matrix(patches, occluders, rays: int = 4, seed: int = 0) -> np.ndarray:
    """Dense F̂ (N, N) float32: row i holds F̂_ij for every patch j.

    Parameters
    ----------
    patches : Patches
    occluders : mi.Scene
        The scene whose triangles cast shadows (the patch scene of :class:`form_factors.Tracer`).
    rays : int
        Quadrature points on i = shadow rays per pair, one of :data:`RAYS`.
    seed : int
        Seeds the points on j: same seed, same F̂, bit for bit.

    Returns
    -------
    (N, N) float32 ndarray
    """
    geometry = Geometry.of_patches(patches)
    out = np.empty((geometry.count, geometry.count), dtype=np.float32)
    for start, block in _blocks(geometry, geometry, occluders, rays, seed, same=True):
        out[start:start + len(block)] = block
    return out


def gather(receivers: Geometry, sources: Geometry, occluders, values: np.ndarray, rays: int = 4,
           seed: int = 0) -> np.ndarray:
    """Σ_j F̂_ij values_j (R, C) for every receiver i, without storing F̂ (one block of rows at a time)."""
    out = np.empty((receivers.count, values.shape[1]))
    for start, block in _blocks(receivers, sources, occluders, rays, seed, same=False):
        out[start:start + len(block)] = block.astype(np.float64) @ values
    return out


def _blocks(receivers, sources, occluders, rays, seed, same):
    """(first row, F̂ rows (rows, N) float32) in blocks of about :data:`MAX_LANES` pairs."""
    n = sources.count
    per_launch = max(1, MAX_LANES // max(n, 1))
    for start in range(0, receivers.count, per_launch):
        count = min(per_launch, receivers.count - start)
        lane = dr.arange(mi.UInt32, count * n)
        i = lane // dr.opaque(mi.UInt32, n)
        j = lane - i * dr.opaque(mi.UInt32, n)
        i += dr.opaque(mi.UInt32, start)
        live = dr.compress(_facing(receivers, sources, i, j, same))
        block = np.zeros(count * n, dtype=np.float32)
        if dr.width(live):
            i, j = dr.gather(mi.UInt32, i, live), dr.gather(mi.UInt32, j, live)
            # a pair's random stream depends on (i, j) alone, not on how the rows were chunked
            pair = mi.UInt64(i) * dr.opaque(mi.UInt64, n) + mi.UInt64(j)
            values = _pair_kernel(receivers, sources, occluders, i, j, rays, seed, pair)
            block[np.array(live, dtype=np.int64)] = np.array(values, dtype=np.float32)
        yield start, block.reshape(count, n)
