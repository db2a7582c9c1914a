r"""Adaptive subdivision: split the elements where the radiosity varies most, keeping the mesh conforming.

After a solve, a triangle is marked where Gouraud interpolation across it is least sure: the spread
of its three vertex radiosities (gathered at the vertices, :mod:`.vertex_gather`, or averaged)

.. math:: \frac{\max_v L_v − \min_v L_v}{\tfrac13 \sum_v L_v + 0.1 \bar L} > τ

(per channel, the largest; :math:`\bar L` the area-weighted mean of the scene, so that dark regions
are not refined for differences nobody sees). Without vertex values, both triangles of an edge whose
two patch radiosities differ by that much are marked instead. (Cohen, Greenberg, Immel & Brock 1986
call the finer triangles *elements*; shadow boundaries, corners and a box's foot are where they
appear.) At most ``budget`` new triangles are made: the largest differences first.

The mesh stays *conforming* (red–green refinement, Bank, Sherman & Weiser 1983): a marked
triangle is split into four at its edge midpoints (red); a triangle with two or three split
edges is made red too, until no more change; one with a single split edge is bisected from
that edge's midpoint to the opposite corner (green). Every split edge is then split on both
of its sides, so no T-vertex exists and Gouraud interpolation is continuous across every edge.
Children inherit their parent's normal, surface, ρ and B_e.

References
----------
M. F. Cohen, D. P. Greenberg, D. S. Immel, P. J. Brock, "An efficient radiosity approach for
realistic image synthesis", IEEE CG&A 6(3), 1986.
R. E. Bank, A. H. Sherman, A. Weiser, "Refinement algorithms and data structures for regular
local mesh refinement", Scientific Computing, 1983.
"""

from __future__ import annotations

import numpy as np

from . import patches as patches_mod

DARK_SHARE = 0.1       # the share of the mean radiosity added below the local mean (the 0.1 above)


def edges(p) -> tuple[np.ndarray, np.ndarray]:
    """Unique edges (E, 2) of the mesh's triangles and, per triangle, its three edge ids (T, 3)
    (edge k joins corners k and k+1). Vertices are welded per surface only, so an edge is
    shared only within one surface."""
    tri = p.triangles.astype(np.int64)
    pairs = np.stack([tri, np.roll(tri, -1, axis=1)], -1).reshape(-1, 2)
    pairs.sort(axis=1)
    unique, inverse = np.unique(pairs, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1, 3)


def differences(p, radiosity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b, d): the pairs of triangles sharing an edge and their relative difference d (above)."""
    _, tri_edges = edges(p)
    flat = tri_edges.reshape(-1)
    order = np.argsort(flat, kind="stable")
    sorted_edges = flat[order]
    shared = np.flatnonzero(sorted_edges[1:] == sorted_edges[:-1])
    a, b = order[shared] // 3, order[shared + 1] // 3
    areas = p.patch_areas
    mean = (radiosity * areas[:, None]).sum(0) / areas.sum()
    d = np.zeros(len(a))
    for side in (0, 1):
        pa, pb = p.side_patch[a, side], p.side_patch[b, side]
        both = (pa >= 0) & (pb >= 0)
        Ba, Bb = radiosity[np.maximum(pa, 0)], radiosity[np.maximum(pb, 0)]
        rel = np.abs(Ba - Bb) / (0.5 * (Ba + Bb) + DARK_SHARE * mean + 1e-30)
        d = np.maximum(d, np.where(both, rel.max(axis=1), 0.0))
    return a, b, d


def vertex_spread(p, radiosity, vertex_values) -> np.ndarray:
    """Per triangle: the spread of its three vertex values over their mean (plus DARK_SHARE of the
    scene's mean), the largest over sides and channels — where Gouraud interpolation is least sure."""
    areas = p.patch_areas
    mean = (radiosity * areas[:, None]).sum(0) / areas.sum() / np.pi
    d = np.zeros(len(p.triangles))
    for side, values in enumerate(vertex_values):
        corners = values[p.triangles]                       # (T, 3, C)
        spread = corners.max(axis=1) - corners.min(axis=1)
        rel = spread / (corners.mean(axis=1) + DARK_SHARE * mean + 1e-30)
        d = np.maximum(d, np.where(p.side_patch[:, side] >= 0, rel.max(axis=1), 0.0))
    return d


def marked(p, radiosity, threshold: float, budget: int, vertex_values=None) -> np.ndarray:
    """Triangles to split red: both sides of every edge whose difference exceeds ``threshold``,
    the largest first, at most ``budget`` // 3 of them (a red split adds three triangles). With
    ``vertex_values`` (front, back per vertex), a triangle is marked by its :func:`vertex_spread`."""
    if vertex_values is not None:
        score = vertex_spread(p, radiosity, vertex_values)
        over = np.flatnonzero(score > threshold)
        return np.sort(over[np.argsort(-score[over], kind="stable")][:max(budget // 3, 0)])
    a, b, d = differences(p, radiosity)
    over = np.flatnonzero(d > threshold)
    over = over[np.argsort(-d[over], kind="stable")]
    triangles = np.unique(np.concatenate([a[over], b[over]]))
    if len(triangles) * 3 > budget:
        score = np.zeros(len(p.triangles))
        np.maximum.at(score, a[over], d[over])
        np.maximum.at(score, b[over], d[over])
        triangles = np.sort(np.argsort(-score, kind="stable")[:max(budget // 3, 0)])
        triangles = triangles[score[triangles] > threshold]
    return triangles


def close(tri_edges: np.ndarray, edge_count: int, red: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Red–green closure: (red mask per triangle, split mask per edge) after every triangle with two
    or three split edges has been made red."""
    is_red = np.zeros(len(tri_edges), bool)
    is_red[red] = True
    while True:
        split = np.zeros(edge_count, bool)
        split[tri_edges[is_red].reshape(-1)] = True
        promote = ~is_red & (split[tri_edges].sum(axis=1) >= 2)
        if not promote.any():
            return is_red, split
        is_red |= promote


def refine(p, radiosity: np.ndarray, threshold: float, budget: int, vertex_values=None):
    """The refined, conforming Patches (or ``p`` itself when no edge exceeds ``threshold``)."""
    red = marked(p, radiosity, threshold, budget, vertex_values)
    if len(red) == 0:
        return p
    unique, tri_edges = edges(p)
    is_red, split = close(tri_edges, len(unique), red)
    verts = p.vertices.astype(np.float64)
    mid_id = np.full(len(unique), -1, np.int64)
    mid_id[split] = len(verts) + np.arange(split.sum())
    midpoints = 0.5 * (verts[unique[split, 0]] + verts[unique[split, 1]])
    children, parent = _split(p.triangles.astype(np.int64), tri_edges, mid_id, is_red, split)
    sides, rho_f, rho_b, em_f, em_b = patches_mod.per_triangle(p)
    return patches_mod.assemble(
        np.concatenate([verts, midpoints]), children, p.normals[parent], p.shape[parent], sides[parent],
        rho_f[parent], rho_b[parent], em_f[parent], em_b[parent], p.shape_names, p.converted, p.patch_size,
        p.materials)


def _split(tri, tri_edges, mid_id, is_red, split):
    """Child triangles (winding kept) and each child's parent."""
    m = mid_id[tri_edges]                     # midpoint of edge k (corner k → k+1), or -1
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
    out, parent = [], []
    r = np.flatnonzero(is_red)
    for t in ((v0[r], m01[r], m20[r]), (m01[r], v1[r], m12[r]), (m20[r], m12[r], v2[r]), (m01[r], m12[r], m20[r])):
        out.append(np.stack(t, 1))
        parent.append(r)
    n_split = split[tri_edges].sum(axis=1)
    keep = np.flatnonzero(~is_red & (n_split == 0))
    out.append(tri[keep])
    parent.append(keep)
    for k in range(3):                         # green: the one split edge is edge k
        g = np.flatnonzero(~is_red & (n_split == 1) & split[tri_edges[:, k]])
        a, b, c = tri[g, k], tri[g, (k + 1) % 3], tri[g, (k + 2) % 3]
        mid = m[g, k]
        out += [np.stack([a, mid, c], 1), np.stack([mid, b, c], 1)]
        parent += [g, g]
    return np.concatenate(out), np.concatenate(parent)
