r"""Patches: every diffuse surface of a Mitsuba scene cut into small triangles.

A *patch* is one side of one small triangle, with its reflectance ρ and its
emitted radiosity :math:`B_e = π L_e`. Each triangle of a mesh is split
uniformly into :math:`n^2` triangles, :math:`n` chosen per shape so that no
edge is longer than ``patch_size``; shared edges are split at the same points,
so there are no T-junctions. The sphere, disk and cylinder are tessellated
through Mitsuba's own ``sample_position`` (so their normals and flipped sides
are Mitsuba's); rectangles and cubes are already meshes in Mitsuba 3.9.

Patches never straddle two shapes, and a *surface* (what Gouraud display
averages over) is one connected piece of one shape's mesh: vertices shared in
the input mesh stay shared, split vertices (a cube's corners) stay split.
One-sided like Mitsuba: a patch has a front (its triangle's winding); a
``twosided`` material adds a second patch for the back.

References
----------
M. F. Cohen, J. R. Wallace, *Radiosity and Realistic Image Synthesis*,
Academic Press, 1993, ch. 8 (meshing).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from local_shading.errors import InputError

from . import albedo

ANALYTIC = ("Sphere", "Disk", "Cylinder")
# bytes each patch costs besides its form-factor row: geometry, ρ, E, B, solver vectors
BYTES_PER_PATCH = 400
# the points (barycentric) where a patch's texture is averaged: the centroid and three around it
TEXTURE_POINTS = np.array([[1 / 3, 1 / 3, 1 / 3], [2 / 3, 1 / 6, 1 / 6],
                           [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


@dataclasses.dataclass
class Patches:
    """The patch geometry of a scene (numpy arrays; ``T`` triangles, ``N`` patches, ``V`` vertices).

    Attributes
    ----------
    vertices : (V, 3) float32
        Welded vertex positions (welded only within one surface).
    triangles : (T, 3) int32
        Vertex indices; the winding gives the front side.
    normals, areas : (T, 3), (T,)
        Unit geometric normals (front side) and areas of the triangles.
    side_patch : (T, 2) int32
        Patch id of each triangle's front and back (-1: that side absorbs, it has no patch).
    triangle : (N,) int32
        Triangle of each patch; ``sign`` (N,) is +1 for a front and -1 for a back patch.
    reflectance, emission : (N, 3) float64
        ρ (diffuse albedo, averaged over the patch) and B_e = π L_e.
    shape : (T,) int32
        Index into ``shape_names`` of the shape each triangle came from.
    """
    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    side_patch: np.ndarray
    triangle: np.ndarray
    sign: np.ndarray
    reflectance: np.ndarray
    emission: np.ndarray
    shape: np.ndarray
    shape_names: list
    converted: list
    patch_size: float
    materials: list = dataclasses.field(default_factory=list)   # per shape and side: how ρ was found

    @property
    def count(self) -> int:
        return len(self.triangle)

    @property
    def patch_areas(self) -> np.ndarray:
        return self.areas[self.triangle]

    @property
    def patch_normals(self) -> np.ndarray:
        return self.normals[self.triangle] * self.sign[:, None]

    @property
    def centroids(self) -> np.ndarray:
        return self.vertices[self.triangles[self.triangle]].mean(axis=1)

    def vertex_values(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-vertex values for Gouraud display: the area-weighted mean of ``values`` (N, C) over the
        patches around each vertex on the same surface, for the front and the back sides."""
        out = []
        for side in (0, 1):
            patch = self.side_patch[:, side]
            has = patch >= 0
            weight = np.where(has, self.areas, 0.0)
            per_tri = np.where(has[:, None], values[np.maximum(patch, 0)], 0.0) * weight[:, None]
            idx = self.triangles.reshape(-1)
            total = np.zeros((len(self.vertices), values.shape[1]))
            for c in range(values.shape[1]):
                total[:, c] = np.bincount(idx, np.repeat(per_tri[:, c], 3), len(self.vertices))
            area = np.bincount(idx, np.repeat(weight, 3), len(self.vertices))
            out.append(np.where(area[:, None] > 0, total / np.maximum(area, 1e-30)[:, None], 0.0))
        return out[0], out[1]


# -- planning: how many patches, before anything is allocated -----------------------------------

@dataclasses.dataclass
class _Piece:
    """One shape's base triangles (world space), before uniform subdivision."""
    index: int
    name: str
    shape: object
    positions: np.ndarray      # (V, 3)
    faces: np.ndarray          # (F, 3)
    texcoords: np.ndarray      # (V, 2)
    sides: int                 # 1 or 2 (twosided)
    tessellated: bool = False  # an analytic shape, already cut at the patch size


def _shape_kind(shape) -> str:
    if shape.is_mesh():
        return "Mesh"
    text = str(shape)
    for kind in ANALYTIC:
        if text.startswith(kind):
            return kind
    return text.split("[", 1)[0]


def _twosided(bsdf) -> bool:
    flags = bsdf.flags()
    return mi.has_flag(flags, mi.BSDFFlags.BackSide) and mi.has_flag(flags, mi.BSDFFlags.FrontSide)


def _world_size(shape) -> tuple[float, float]:
    """(radius, length) of an analytic shape in world units, from its to_world."""
    m = np.array(mi.traverse(shape)["to_world"].matrix, dtype=np.float64).reshape(4, 4)
    radius = max(np.linalg.norm(m[:3, 0]), np.linalg.norm(m[:3, 1]))
    return float(radius), float(np.linalg.norm(m[:3, 2]))


def _rows(array, count: int, dims: int = 3) -> np.ndarray:
    """A Mitsuba vector array as (count, dims) float64 (a constant returns one value for all)."""
    values = np.array(array, dtype=np.float64).reshape(dims, -1).T
    return np.array(np.broadcast_to(values, (count, dims))) if len(values) == 1 else values


def _analytic_grid(kind: str, shape, h: float) -> tuple[int, int]:
    """Grid size (along x, along y) of the shape's ``sample_position`` domain for edges of about h."""
    radius, length = _world_size(shape)
    around = max(6, math.ceil(2 * math.pi * radius / h))
    if kind == "Sphere":          # x: longitude, y: height
        return around, max(3, math.ceil(math.pi * radius / h))
    if kind == "Disk":            # the concentric map: a square grid of side n covers the disk
        return (max(2, math.ceil(2 * radius / h)),) * 2
    return max(1, math.ceil(length / h)), around    # Cylinder: x along the axis, y around it


def _analytic_piece(index, name, shape, kind, h) -> _Piece:
    """Tessellate an analytic shape on a grid of its ``sample_position`` domain (so p, n, uv are Mitsuba's)."""
    nu, nv = _analytic_grid(kind, shape, h)
    u = np.linspace(0.0, 1.0, nu + 1)
    v = np.linspace(0.0, 1.0, nv + 1)
    if kind == "Sphere":          # latitude rings of equal angle, not of equal height
        v = (1.0 - np.cos(np.pi * v)) / 2.0
    uu, vv = np.meshgrid(u, v, indexing="ij")
    sample = mi.Point2f(uu.ravel().astype(np.float32), vv.ravel().astype(np.float32))
    ps = shape.sample_position(0.0, sample)
    count_ = len(uu.ravel())
    p, n, uv = (_rows(x, count_, d) for x, d in ((ps.p, 3), (ps.n, 3), (ps.uv, 2)))
    grid = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, c, d = grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    # weld seams and poles (a smooth surface: equal positions are one vertex)
    key = np.round(p / max(h, 1e-12) * 1e4).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    faces = inverse[faces]
    p, n_w, uv = p[first], n[first], uv[first]
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    # wind every triangle so that its geometric normal agrees with Mitsuba's normal there
    geo = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    flip = np.einsum("ij,ij->i", geo, n_w[faces].sum(axis=1)) < 0
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return _Piece(index, name, shape, p, faces.astype(np.int64), uv, 2 if _twosided(shape.bsdf()) else 1, True)


def _in_canonical_order(shapes) -> list:
    """``shapes`` sorted by name and content: Mitsuba's loader returns a scene's shapes in an order that
    changes from process to process (it merges meshes of one material in a hash map), and the patch
    ids — hence the seeds of the form-factor rays — follow the order, so the same scene must always
    give the same order."""
    def key(shape):
        if shape.is_mesh():
            content = hashlib.sha1(np.array(shape.vertex_positions_buffer()).tobytes()
                                   + np.array(shape.faces_buffer()).tobytes()).hexdigest()
        else:
            content = str(shape)     # the analytic shapes print their placement
        return shape.id(), _shape_kind(shape), content
    return sorted(shapes, key=key)


def _components(faces: np.ndarray, vertex_count: int) -> list[np.ndarray]:
    """The faces of each connected piece of a mesh (through shared vertex ids), in order of first face.
    Mitsuba merges the meshes of one material into one shape; cutting each piece at its own n keeps a
    box's small faces from being cut as often as the floor's large ones."""
    if len(faces) == 0:
        return [faces]
    rows = np.repeat(np.arange(len(faces)), 3)
    graph = sp.csr_matrix((np.ones(len(rows)), (rows, faces.reshape(-1))), shape=(len(faces), vertex_count))
    _, label = csgraph.connected_components(graph @ graph.T, directed=False)
    _, first = np.unique(label, return_index=True)
    return [faces[label == label[f]] for f in np.sort(first)]


def _mesh_pieces(index, name, shape, sides) -> list[_Piece]:
    p = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
    f = np.array(shape.faces_buffer(), dtype=np.int64).reshape(-1, 3)
    uv = (np.array(shape.vertex_texcoords_buffer(), dtype=np.float64).reshape(-1, 2)
          if shape.has_vertex_texcoords() else np.zeros((len(p), 2)))
    if shape.has_flipped_normals():      # Mitsuba flips the normal, not the winding: we flip the winding
        f = f[:, [0, 2, 1]]
    parts = _components(f, len(p))
    return [_Piece(index, name if len(parts) == 1 else f"{name}[{k}]", shape, p, part, uv, sides)
            for k, part in enumerate(parts)]


def _pieces(scene, h: float) -> list[_Piece]:
    pieces = []
    for index, shape in enumerate(_in_canonical_order(scene.shapes())):
        name = shape.id() or f"shape {index}"
        bsdf = shape.bsdf()
        if bsdf is not None and "Null" in str(bsdf).split("[", 1)[0]:
            continue                  # a medium's boundary: no surface for light to land on
        kind = _shape_kind(shape)
        if kind == "Mesh":
            pieces += _mesh_pieces(index, name, shape, 2 if _twosided(bsdf) else 1)
        elif kind in ANALYTIC:
            pieces.append(_analytic_piece(index, name, shape, kind, h))
        else:
            raise InputError(f"radiosity: cannot cut shape '{name}' ({kind}) into patches "
                             f"(meshes, rectangles, cubes, spheres, disks and cylinders can be)")
    return pieces


def _subdivisions(piece: _Piece, h: float) -> int:
    if len(piece.faces) == 0 or piece.tessellated:
        return 1
    p, f = piece.positions, piece.faces
    longest = max(np.linalg.norm(p[f[:, i]] - p[f[:, (i + 1) % 3]], axis=1).max() for i in range(3))
    return max(1, math.ceil(longest / h * (1 - 1e-9)))


def _total_area(scene) -> float:
    total = 0.0
    for shape in scene.shapes():
        total += float(dr.sum(shape.surface_area())[0] if dr.is_array_v(shape.surface_area())
                       else shape.surface_area())
    return total


def plan(scene, patch_size: float | None = None, patches: int | None = None) -> tuple[float, int]:
    """The edge length h and the number of patches the scene would be cut into, without building them.

    With ``patches`` (a target count), h is found by bisection so that the count is about that."""
    cache: dict = {}
    if patch_size is not None:
        return patch_size, count(scene, patch_size, cache)
    target = int(patches)
    area = _total_area(scene)
    guess = math.sqrt(4.0 * area / (math.sqrt(3.0) * max(target, 1)))
    lo, hi = guess / 8, guess * 8
    for _ in range(30):             # the count falls as h grows: bisect in log h
        mid = math.sqrt(lo * hi)
        if count(scene, mid, cache) > target:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1.001:
            break
    h = min((lo, hi), key=lambda x: abs(count(scene, x, cache) - target))
    return h, count(scene, h, cache)


def count(scene, h: float, _cache: dict | None = None) -> int:
    """Patches the scene has at edge length ``h`` (cheap: analytic shapes are tessellated coarsely to count)."""
    total = 0
    for index, shape in enumerate(scene.shapes()):
        kind = _shape_kind(shape)
        bsdf = shape.bsdf()
        if bsdf is not None and "Null" in str(bsdf).split("[", 1)[0]:
            continue
        sides = 2 if _twosided(bsdf) else 1
        if kind == "Mesh":
            key = id(shape)
            if _cache is None or key not in _cache:
                pieces = _mesh_pieces(index, "", shape, sides)
                if _cache is not None:
                    _cache[key] = pieces
            else:
                pieces = _cache[key]
            total += sum(len(piece.faces) * _subdivisions(piece, h) ** 2 * sides for piece in pieces)
        elif kind in ANALYTIC:
            nu, nv = _analytic_grid(kind, shape, h)
            total += 2 * nu * nv * sides
    return total


# -- building ---------------------------------------------------------------------------------------

def _lattice(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lattice points (i, j), i + j <= n, of a triangle split n times per edge, and its n² triangles."""
    ij = np.array([(i, j) for j in range(n + 1) for i in range(n + 1 - j)], dtype=np.int64)
    index = {tuple(x): k for k, x in enumerate(ij)}
    tris = [(index[i, j], index[i + 1, j], index[i, j + 1]) for j in range(n) for i in range(n - j)]
    tris += [(index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]) for j in range(n - 1) for i in range(n - 1 - j)]
    return ij, np.array(tris, dtype=np.int64)


def _subdivide(piece: _Piece, n: int):
    """Uniform n-fold subdivision, welded through the mesh's own vertex ids (no T-junctions)."""
    f = piece.faces
    ij, tris = _lattice(n)
    i, j = ij[:, 0], ij[:, 1]
    k0 = n - i - j
    F, L = len(f), len(ij)
    # a canonical name for every lattice point: a mesh vertex, a point on a mesh edge, or an interior point
    kind = np.where((i == 0) | (j == 0) | (k0 == 0), 1, 2)
    kind[(i == n) | (j == n) | (k0 == n)] = 0
    a = np.zeros((F, L), np.int64)
    b = np.zeros((F, L), np.int64)
    t = np.zeros((F, L), np.int64)
    v0, v1, v2 = (f[:, c:c + 1] for c in range(3))
    # corners
    a[:] = np.where(i == n, v1, np.where(j == n, v2, v0))
    # edges: (from, to, steps from 'from')
    e01 = (j == 0) & (i > 0) & (i < n)
    e12 = (k0 == 0) & (j > 0) & (j < n)
    e02 = (i == 0) & (j > 0) & (j < n)
    for mask, s, e, steps in ((e01, v0, v1, i), (e12, v1, v2, j), (e02, v0, v2, j)):
        lo, hi = np.minimum(s, e), np.maximum(s, e)
        st = np.where(s <= e, steps[None, :], n - steps[None, :])
        a = np.where(mask[None, :], lo, a)
        b = np.where(mask[None, :], hi, b)
        t = np.where(mask[None, :], st, t)
    interior = kind == 2
    tri_id = np.repeat(np.arange(F)[:, None], L, 1)
    a = np.where(interior[None, :], tri_id, a)
    b = np.where(interior[None, :], i[None, :], b)
    t = np.where(interior[None, :], j[None, :], t)
    keys = np.stack([np.broadcast_to(kind, (F, L)), a, b, t], -1).reshape(-1, 4)
    uniq, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(F, L)
    # positions from the canonical names, so a point on a shared edge is the same floats on both sides
    P, UV = piece.positions, piece.texcoords
    pos = np.empty((len(uniq), 3))
    uv = np.empty((len(uniq), 2))
    k = uniq[:, 0]
    corner, edge, inner = k == 0, k == 1, k == 2
    pos[corner], uv[corner] = P[uniq[corner, 1]], UV[uniq[corner, 1]]
    w = (uniq[edge, 3] / n)[:, None]
    pos[edge] = (1 - w) * P[uniq[edge, 1]] + w * P[uniq[edge, 2]]
    uv[edge] = (1 - w) * UV[uniq[edge, 1]] + w * UV[uniq[edge, 2]]
    fi, ii, jj = uniq[inner, 1], uniq[inner, 2] / n, uniq[inner, 3] / n
    w0, w1, w2 = (1 - ii - jj)[:, None], ii[:, None], jj[:, None]
    pos[inner] = w0 * P[f[fi, 0]] + w1 * P[f[fi, 1]] + w2 * P[f[fi, 2]]
    uv[inner] = w0 * UV[f[fi, 0]] + w1 * UV[f[fi, 1]] + w2 * UV[f[fi, 2]]
    faces = inverse[:, tris].reshape(-1, 3)
    return pos, uv, faces


def _surface_interaction(points, normals, uvs, back: bool):
    """Interactions at ``points`` seen from straight above the front (or, with ``back``, below it)."""
    si = dr.zeros(mi.SurfaceInteraction3f, len(points))
    si.p = mi.Point3f(*(points.T.astype(np.float32)))
    si.n = mi.Normal3f(*(normals.T.astype(np.float32)))
    si.sh_frame = mi.Frame3f(si.n)
    si.uv = mi.Point2f(*(uvs.T.astype(np.float32)))
    si.wi = mi.Vector3f(0, 0, -1 if back else 1)
    return si


def _materials(piece, pos, uv, faces, normals, back: bool, stand_ins: dict):
    """(ρ, B_e, stand-in) averaged over TEXTURE_POINTS of each triangle, for one side; ``stand_ins``
    caches each BSDF's :class:`~.albedo.StandIn` (measured once per material and side)."""
    m = len(TEXTURE_POINTS)
    corners = pos[faces]                                  # (T, 3, 3)
    points = np.einsum("pk,tkc->tpc", TEXTURE_POINTS, corners).reshape(-1, 3)
    uvs = np.einsum("pk,tkc->tpc", TEXTURE_POINTS, uv[faces]).reshape(-1, 2)
    nrm = np.repeat(normals, m, axis=0)
    si = _surface_interaction(points, nrm, uvs, back)
    bsdf = piece.shape.bsdf()
    stand_in = stand_ins.get((id(bsdf), back))
    if stand_in is None:
        stand_in = stand_ins[id(bsdf), back] = albedo.stand_in(bsdf, back)
    if stand_in.kind == "diffuse" or stand_in.textured:
        rho = _rows(bsdf.eval_diffuse_reflectance(si, True), len(points)).reshape(-1, m, 3).mean(1)
        rho = rho + (np.array(stand_in.albedo) if stand_in.textured else 0.0)
    else:
        rho = np.tile(np.array(stand_in.albedo), (len(faces), 1))
    emission = np.zeros_like(rho)
    emitter = piece.shape.emitter()
    if emitter is not None and not back:
        radiance = _rows(emitter.eval(si, True), len(points)).reshape(-1, m, 3).mean(1)
        emission = math.pi * radiance                     # B_e = π L_e for a Lambertian emitter
    return np.clip(np.nan_to_num(rho), 0.0, 1.0), np.nan_to_num(emission), stand_in


def build(scene, patch_size: float | None = None, patches: int | None = None, max_patches: int | None = None
          ) -> Patches:
    """Cut every surface of ``scene`` into patches of edge ≤ ``patch_size`` (or about ``patches`` in all).

    Parameters
    ----------
    scene : mi.Scene
    patch_size : float, optional
        Longest edge of a patch, in scene units.
    patches : int, optional
        A target patch count instead (h found by bisection).
    max_patches : int, optional
        Refuse (InputError) above this many patches, before building anything.

    Returns
    -------
    Patches
    """
    h, n_patches = plan(scene, patch_size, patches)
    if max_patches is not None and n_patches > max_patches:
        raise InputError(f"radiosity: {n_patches} patches is more than the {max_patches} allowed")
    vertices, triangles, normals, areas, shape_of, sides = [], [], [], [], [], []
    rho_f, rho_b, em_f, em_b = [], [], [], []
    names, converted, materials, stand_ins = [], [], [], {}
    offset = 0
    for piece in _pieces(scene, h):
        n = _subdivisions(piece, h)
        pos, uv, faces = _subdivide(piece, n)
        geo = np.cross(pos[faces[:, 1]] - pos[faces[:, 0]], pos[faces[:, 2]] - pos[faces[:, 0]])
        length = np.linalg.norm(geo, axis=1)
        keep = length > 1e-14
        faces, geo, length = faces[keep], geo[keep], length[keep]
        nrm = geo / length[:, None]
        r, e, front = _materials(piece, pos, uv, faces, nrm, False, stand_ins)
        used = [("front", front)]
        if piece.sides == 2:
            rb, eb, back = _materials(piece, pos, uv, faces, nrm, True, stand_ins)
            used.append(("back", back))
        else:
            rb, eb = np.zeros_like(r), np.zeros_like(e)
        _record(piece, used, materials, converted)
        vertices.append(pos)
        triangles.append(faces + offset)
        offset += len(pos)
        normals.append(nrm)
        areas.append(length / 2)
        shape_of.append(np.full(len(faces), len(names), np.int32))
        sides.append(np.full(len(faces), piece.sides, np.int8))
        rho_f.append(r), rho_b.append(rb), em_f.append(e), em_b.append(eb)
        names.append(piece.name)
    if not vertices:
        raise InputError("radiosity: the scene has no surfaces to cut into patches")
    if converted:
        warnings.warn("radiosity stands in a diffuse material for each non-diffuse one: "
                      + "; ".join(_described(m) for m in materials if m["kind"] != "diffuse"), stacklevel=2)
    return assemble(np.concatenate(vertices), np.concatenate(triangles), np.concatenate(normals),
                    np.concatenate(shape_of), np.concatenate(sides), np.concatenate(rho_f), np.concatenate(rho_b),
                    np.concatenate(em_f), np.concatenate(em_b), names, converted, h, materials)


def _record(piece, used, materials: list, converted: list) -> None:
    """Add how each side of ``piece`` got its ρ to ``materials`` (once per shape: its pieces share it)."""
    shape_name = piece.shape.id() or f"shape {piece.index}"
    for side, stand_in in used:
        record = {"shape": shape_name, "side": side, "bsdf": _bsdf_name(piece.shape.bsdf()),
                  "kind": stand_in.kind, "albedo": stand_in.albedo, "textured": stand_in.textured}
        if record not in materials:
            materials.append(record)
    if any(stand_in.kind != "diffuse" for _, stand_in in used) and shape_name not in converted:
        converted.append(shape_name)


def _bsdf_name(bsdf) -> str:
    return str(bsdf).split("[", 1)[0]


def _described(material: dict) -> str:
    what = ("black (delta lobes only)" if material["kind"] == "delta" else
            ("its diffuse reflectance + sampled albedo " if material["textured"] else "sampled albedo ")
            + ", ".join(f"{x:.3g}" for x in material["albedo"]))
    return f"{material['shape']} ({material['bsdf']}, {material['side']}): {what}"


def assemble(vertices, triangles, normals, shape, sides, rho_front, rho_back, em_front, em_back, names,
             converted, patch_size, materials=()) -> Patches:
    """Patches from per-triangle arrays: a front patch per triangle, then a back patch per two-sided one."""
    vertices = np.asarray(vertices, dtype=np.float32)
    triangles = np.asarray(triangles, dtype=np.int32)
    corners = vertices[triangles].astype(np.float64)
    areas = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1) / 2
    T = len(sides)
    side_patch = np.full((T, 2), -1, np.int32)
    side_patch[:, 0] = np.arange(T)
    two = np.flatnonzero(sides == 2)
    side_patch[two, 1] = T + np.arange(len(two))
    triangle = np.concatenate([np.arange(T), two]).astype(np.int32)
    sign = np.concatenate([np.ones(T), -np.ones(len(two))])
    return Patches(
        vertices=vertices, triangles=triangles, normals=np.asarray(normals, dtype=np.float64), areas=areas,
        side_patch=side_patch, triangle=triangle, sign=sign,
        reflectance=np.concatenate([rho_front, rho_back[two]]), emission=np.concatenate([em_front, em_back[two]]),
        shape=np.asarray(shape, dtype=np.int32), shape_names=list(names), converted=list(converted),
        patch_size=patch_size, materials=list(materials))


def per_triangle(p: Patches) -> tuple:
    """(sides, ρ front, ρ back, B_e front, B_e back) per triangle: what :func:`assemble` takes back."""
    sides = np.where(p.side_patch[:, 1] >= 0, 2, 1).astype(np.int8)
    out = []
    for values in (p.reflectance, p.emission):
        front = values[p.side_patch[:, 0]]
        back = np.where((sides == 2)[:, None], values[np.maximum(p.side_patch[:, 1], 0)], 0.0)
        out += [front, back]
    return (sides, *out)


def mesh(patches: Patches, name: str = "patches") -> "mi.Mesh":
    """One Mitsuba mesh of all patch triangles: a ray's ``prim_index`` is the triangle id."""
    out = mi.Mesh(name, len(patches.vertices), len(patches.triangles), has_vertex_normals=False,
                  has_vertex_texcoords=False)
    params = mi.traverse(out)
    params["vertex_positions"] = mi.Float(patches.vertices.reshape(-1))
    params["faces"] = mi.UInt32(patches.triangles.reshape(-1).astype(np.uint32))
    params.update()
    return out
