"""A loaded Mitsuba scene as plain arrays for the rasterizer: triangles, materials, lights, camera.

Meshes are taken as they are (vertex normals if the mesh has them, else face normals);
analytic spheres and disks are tessellated (a sphere as a 96 × 48 UV sphere, exact positions and
normals at the vertices). Materials: lightgap's ``phong`` (k_d, k_s, n, lobe, normalized or
classic) and Mitsuba's ``diffuse``; anything else (mirrors, glass, rough plastic) is drawn
black, since a rasterizer has no recursion, and listed in ``notes``. Lights: point and
directional lights light the scene; an area emitter is drawn with its radiance but lights
nothing (the lecture's rasterizer has no area lights), also noted. No shadows: there are none
in a rasterizer without shadow maps, as in the lecture's tutorials.
"""

from __future__ import annotations

import math

import numpy as np

import mitsuba as mi

from local_shading.errors import InputError
from local_shading.plugins import is_plugin

__all__ = ["extract", "SPHERE_SEGMENTS"]

SPHERE_SEGMENTS = (96, 48)


def _matrix(transform) -> np.ndarray:
    return np.array(transform.matrix, dtype=np.float64).reshape(4, 4)


def _apply(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ m[:3, :3].T + m[:3, 3]


def _normals(m: np.ndarray, normals: np.ndarray) -> np.ndarray:
    n = normals @ np.linalg.inv(m[:3, :3])          # inverse transpose, applied to row vectors
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _uv_sphere(columns: int, rows: int):
    theta = np.linspace(0, math.pi, rows + 1)
    phi = np.linspace(0, 2 * math.pi, columns + 1)
    t, f = np.meshgrid(theta, phi, indexing="ij")
    points = np.stack([np.sin(t) * np.cos(f), np.cos(t), np.sin(t) * np.sin(f)], axis=-1).reshape(-1, 3)
    faces = []
    for i in range(rows):
        for j in range(columns):
            a, b = i * (columns + 1) + j, (i + 1) * (columns + 1) + j
            faces += [(a, b, a + 1), (a + 1, b, b + 1)]
    return points, points.copy(), np.array(faces)


def _disk(segments: int = 64):
    angle = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    points = np.concatenate([[[0, 0, 0]], np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1)])
    faces = np.array([(0, 1 + i, 1 + (i + 1) % segments) for i in range(segments)])
    return points, np.tile([0.0, 0.0, 1.0], (len(points), 1)), faces


def _triangles(shape):
    """(positions, normals, faces) of one shape in world space, or None for an unsupported shape."""
    if shape.is_mesh():
        p = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
        f = np.array(shape.faces_buffer(), dtype=np.int64).reshape(-1, 3)
        if shape.has_vertex_normals():
            return p, np.array(shape.vertex_normals_buffer(), dtype=np.float64).reshape(-1, 3), f, False
        # face normals: every triangle its own three vertices
        p = p[f].reshape(-1, 3)
        e1, e2 = p[1::3] - p[0::3], p[2::3] - p[0::3]
        n = np.cross(e1, e2)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        return p, np.repeat(n, 3, axis=0), np.arange(len(p)).reshape(-1, 3), False
    kind = shape.shape_type()
    params = mi.traverse(shape)
    m = _matrix(params["to_world"]) if "to_world" in params.keys() else np.eye(4)
    if kind == int(mi.ShapeType.Sphere):
        p, n, f = _uv_sphere(*SPHERE_SEGMENTS)
    elif kind == int(mi.ShapeType.Disk):
        p, n, f = _disk()
    else:
        return None
    return _apply(m, p), _normals(m, n), f, True


def _rgb(params, key) -> np.ndarray:
    value = params[key] if key in params.keys() else None
    if value is None:
        return np.zeros(3)
    return np.array(value, dtype=np.float64).reshape(-1)[:3] * np.ones(3)


def _material(shape, notes: set):
    """(k_d, k_s, (n, diffuse factor, specular normalization, blinn), emission) of a shape."""
    from local_shading.phong import Phong, blinn_normalization
    bsdf = shape.bsdf()
    emission = np.zeros(3)
    if shape.emitter() is not None:
        ep = mi.traverse(shape.emitter())
        emission = _rgb(ep, "radiance.value")
        notes.add("area lights are drawn with their radiance but light nothing")
    if is_plugin(bsdf, Phong):
        bp = mi.traverse(bsdf)
        n = float(np.array(bp["exponent"]).reshape(-1)[0])
        kd, ks = _rgb(bp, "diffuse_reflectance.value"), _rgb(bp, "specular_reflectance.value")
        blinn = bsdf.lobe == "blinn"
        if bsdf.normalized:
            norm = blinn_normalization(n) if blinn else (n + 2.0) / (2.0 * math.pi)
            return kd, ks, (n, 1.0 / math.pi, norm, float(blinn)), emission
        return kd, ks, (n, 1.0, 1.0, float(blinn)), emission
    bp = mi.traverse(bsdf)
    if set(bp.keys()) == {"reflectance.value"}:        # Mitsuba's diffuse
        return _rgb(bp, "reflectance.value"), np.zeros(3), (1.0, 1.0 / math.pi, 0.0, 0.0), emission
    notes.add(f"{bsdf.id() or type(bsdf).__name__}: a material without a local model (mirror, glass, …) is drawn black")
    return np.zeros(3), np.zeros(3), (1.0, 1.0 / math.pi, 0.0, 0.0), emission


def extract(scene, shading: str, supersample: int) -> tuple[dict, list]:
    """The arrays :mod:`local_shading.raster.worker` reads, and the notes on what the rasterizer leaves out."""
    notes: set = {"no shadows (a rasterizer has no shadow rays)"}
    columns = {k: [] for k in ("p", "n", "kd", "ks", "m", "em")}
    for shape in scene.shapes():
        tri = _triangles(shape)
        if tri is None:
            notes.add(f"shape {shape.id() or '?'} of a kind the rasterizer does not tessellate is left out")
            continue
        p, n, f, _ = tri
        kd, ks, m, em = _material(shape, notes)
        corners = f.reshape(-1)
        count = len(corners)
        columns["p"].append(p[corners])
        columns["n"].append(n[corners])
        for key, value in (("kd", kd), ("ks", ks), ("m", m), ("em", em)):
            columns[key].append(np.tile(np.asarray(value, np.float64), (count, 1)))
    if not columns["p"]:
        raise InputError("raster: the scene has no shape a rasterizer can draw")
    data = {k: np.concatenate(v).astype(np.float32) for k, v in columns.items()}

    light_pos, light_value = [], []
    for emitter in scene.emitters():
        name = type(emitter).__name__
        ep = mi.traverse(emitter)
        if "position" in ep.keys() and "intensity.value" in ep.keys():
            light_pos.append([*np.array(ep["position"]).reshape(-1)[:3], 1.0])
            light_value.append(_rgb(ep, "intensity.value"))
        elif "irradiance.value" in ep.keys():
            direction = _matrix(ep["to_world"])[:3, 2] if "to_world" in ep.keys() else np.array([0, 0, 1.0])
            light_pos.append([*direction, 0.0])
            light_value.append(_rgb(ep, "irradiance.value"))
        elif not mi.has_flag(emitter.flags(), mi.EmitterFlags.Surface):   # area lights: drawn, noted above
            notes.add(f"light {emitter.id() or name} is not a point or directional light: left out")
    if len(light_pos) > 16:
        raise InputError(f"raster: {len(light_pos)} lights; the rasterizer draws at most 16")

    sensor = scene.sensors()[0]
    sp = mi.traverse(sensor)
    to_world = _matrix(sensor.world_transform())
    width, height = sensor.film().crop_size()
    x_fov = math.radians(float(np.array(sp["x_fov"]).reshape(-1)[0]))
    sx = 1.0 / math.tan(x_fov / 2.0)
    sy = sx * width / height
    data.update({
        "view": np.linalg.inv(to_world).astype(np.float32), "eye": to_world[:3, 3].astype(np.float32),
        "projection": np.array([sx, sy, float(sp["near_clip"]), float(sp["far_clip"])], np.float32),
        "size": np.array([width, height]), "supersample": np.array(supersample),
        "gouraud": np.array(1 if shading == "gouraud" else 0),
        "light_pos": np.array(light_pos, np.float32).reshape(-1, 4),
        "light_value": np.array(light_value, np.float32).reshape(-1, 3)})
    return data, sorted(notes)
