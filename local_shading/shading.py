r"""Flat, Gouraud and Phong shading: *where* the lighting model is evaluated.

The lighting model (ambient + Σ lights of diffuse + specular) is the same in all
three; they differ in which points and normals it sees on a triangle mesh:

``phong``
    At every pixel's hit point, with the normal interpolated from the vertex
    normals (Mitsuba's shading frame ``si.sh_frame``). Smooth highlights.
``flat``
    Once per triangle, at its centroid, with the face's geometric normal: every
    pixel of a triangle gets the same colour, so facets show.
``gouraud``
    At the triangle's three vertices, with their vertex normals, and the three
    results interpolated barycentrically across the triangle (H. Gouraud,
    "Continuous shading of curved surfaces", IEEE Trans. Computers, 1971).
    Highlights that fall inside a triangle are missed or smeared: the classic
    artefact on a coarse sphere.

Each function here returns the *points where to light*: a list of
(SurfaceInteraction, weight) pairs whose weighted sum of lighting is the
pixel's colour. Shapes that are not triangle meshes (Mitsuba's analytic
``sphere``, ``rectangle``, ...) have no faces or vertices; they fall back to
``phong``, and the integrator warns once, naming them.

The view direction E at a vertex or centroid is the direction from that point
to the ray's origin (the camera, or the mirror a Whitted ray came from).
Textures are looked up at the pixel's own uv.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from .variant import JIT, as_mesh, logical_not

__all__ = ["barycentric", "flat_points", "gouraud_points", "non_mesh_shapes", "phong_points", "POINTS",
           "SHADING_MODES"]

SHADING_MODES = ("phong", "flat", "gouraud")


def _keep_unless(moved, si, is_mesh):
    """``moved`` where ``is_mesh``, else ``si`` itself (lane by lane)."""
    if not JIT:
        return moved if is_mesh else si
    moved[logical_not(is_mesh)] = si
    return moved


def _moved(si: mi.SurfaceInteraction3f, p, normal, eye, face_normal) -> mi.SurfaceInteraction3f:
    """A copy of ``si`` moved to ``p`` with shading normal ``normal``, seen from ``eye``."""
    moved = mi.SurfaceInteraction3f(si)
    moved.p = p
    moved.n = face_normal
    moved.sh_frame = mi.Frame3f(normal)
    moved.wi = moved.to_local(dr.normalize(eye - p))
    return moved


def _triangle(scene, si, active):
    """Vertex positions and normals of the hit triangle (world space) and the mesh mask."""
    is_mesh = active & si.shape.is_mesh()
    if not JIT:                        # one sample: the shape itself
        if not is_mesh:                # an analytic shape (or a miss): no triangle; its sample keeps si
            return is_mesh, [si.p] * 3, [si.n] * 3
        mesh = as_mesh(si.shape)
        face = mesh.face_indices(si.prim_index, is_mesh)
        points = [mesh.vertex_position(face[k], is_mesh) for k in range(3)]
        has_normals = is_mesh & mesh.has_vertex_normals()
        normals = [dr.select(has_normals, mesh.vertex_normal(face[k], has_normals), si.n) for k in range(3)]
        return is_mesh, points, normals
    # Gathered from each of the scene's meshes, lane by lane, not through a call on MeshPtr: such
    # a call is traced for every mesh alive in the process, and one without normals (or faces)
    # anywhere, even outside this scene, makes the trace gather from an empty array and fail.
    points = [mi.Point3f(0.0) for _ in range(3)]
    normals = [mi.Normal3f(si.n) for _ in range(3)]
    for mesh in _meshes(scene):
        on = is_mesh & (si.shape == mi.ShapePtr(mesh))
        faces, positions = mesh.faces_buffer(), mesh.vertex_positions_buffer()
        for k in range(3):
            vertex = dr.gather(mi.UInt32, faces, si.prim_index * 3 + k, on)
            points[k] = dr.select(on, dr.gather(mi.Point3f, positions, vertex, on), points[k])
            if mesh.has_vertex_normals():
                normal = dr.gather(mi.Normal3f, mesh.vertex_normals_buffer(), vertex, on)
                normals[k] = dr.select(on, normal, normals[k])
    return is_mesh, points, normals


def _meshes(scene) -> list:
    """The scene's triangle meshes that have faces."""
    return [shape for shape in scene.shapes() if shape.is_mesh() and shape.face_count() > 0]


def _oriented(normal, face_normal):
    """``normal`` flipped, if need be, to the same side as the face normal."""
    return dr.normalize(dr.mulsign(normal, dr.dot(normal, face_normal)))


def barycentric(p, a, b, c):
    """Barycentric coordinates (w_a, w_b, w_c) of ``p`` in triangle abc (p on its plane)."""
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = dr.dot(v0, v0), dr.dot(v0, v1), dr.dot(v1, v1)
    d20, d21 = dr.dot(v2, v0), dr.dot(v2, v1)
    inv = dr.rcp(d00 * d11 - d01 * d01)
    w_b = (d11 * d20 - d01 * d21) * inv
    w_c = (d00 * d21 - d01 * d20) * inv
    return 1.0 - w_b - w_c, w_b, w_c


def phong_points(scene, si, ray, active):
    return [(si, mi.Float(1.0))]


def flat_points(scene, si, ray, active):
    is_mesh, points, _ = _triangle(scene, si, active)
    centroid = (points[0] + points[1] + points[2]) / 3.0
    face_normal = dr.normalize(dr.cross(points[1] - points[0], points[2] - points[0]))
    face_normal = _oriented(face_normal, si.n)
    flat = _keep_unless(_moved(si, centroid, face_normal, ray.o, si.n), si, is_mesh)
    return [(flat, mi.Float(1.0))]


def gouraud_points(scene, si, ray, active):
    is_mesh, points, normals = _triangle(scene, si, active)
    weights = barycentric(si.p, *points)
    out = []
    for k in range(3):
        vertex = _keep_unless(_moved(si, points[k], _oriented(normals[k], si.n), ray.o, si.n), si, is_mesh)
        # a non-mesh lane keeps all its weight on its own hit point (phong)
        weight = dr.select(is_mesh, weights[k], 1.0 if k == 0 else 0.0)
        out.append((vertex, weight))
    return out


POINTS = {"phong": phong_points, "flat": flat_points, "gouraud": gouraud_points}


def non_mesh_shapes(scene) -> list[str]:
    """Ids of the scene's shapes that are not triangle meshes (they fall back to phong shading)."""
    return [shape.id() or type(shape).__name__ for shape in scene.shapes() if not shape.is_mesh()]
