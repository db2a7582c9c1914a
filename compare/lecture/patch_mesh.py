"""A radiosity solve's patch mesh as seen by the camera: the wireframe the patch-size study draws.

:func:`edges` casts one ray per pixel of a ``scale``-times finer grid into the solution's patch
triangles and marks the pixels whose triangle differs from the one right or below: the mesh's
edges in image space, exactly where the display's triangles meet (no projection of our own).
The mask is kept in the render store under a key derived from the render's own key, so a second
build neither solves nor casts again. :func:`overlay` draws it over the (upscaled) image.
"""

from __future__ import annotations

import hashlib
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np

import mitsuba_scenes
from global_shading.radiosity import patches as patches_mod
from local_shading.errors import InputError

from ..engine import methods as methods_mod
from ..engine import render as render_mod
from ..engine.render import Render, load_scene
from ..engine.store import render_key

__all__ = ["COLOUR", "edges", "overlay", "stored_numbers", "triangle_ids"]

COLOUR = np.array([0.15, 0.75, 1.0], np.float32)     # the wire's colour (linear RGB), visible on dark and light
WIRE = 0.7                                           # the wire's opacity over the image


def triangle_ids(scene, solution, scale: int) -> np.ndarray:
    """(H·scale, W·scale) id of the patch triangle each finer pixel's centre sees (−1: none)."""
    width, height = (int(v) for v in scene.sensors()[0].film().crop_size())
    w, h = width * scale, height * scale
    view = mi.load_dict({"type": "scene", "patches": patches_mod.mesh(solution.patches, "wire")})
    ys, xs = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u = mi.Float(((xs.reshape(-1) + 0.5) / w).astype(np.float32))
    v = mi.Float(((ys.reshape(-1) + 0.5) / h).astype(np.float32))
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5, 0.5))
    si = view.ray_intersect(ray)
    ids = np.array(dr.select(si.is_valid(), mi.Int32(si.prim_index), -1), dtype=np.int64)
    return ids.reshape(h, w)


def _mask(ids: np.ndarray) -> np.ndarray:
    wire = np.zeros(ids.shape, bool)
    wire[:, :-1] |= ids[:, :-1] != ids[:, 1:]
    wire[:-1, :] |= ids[:-1, :] != ids[1:, :]
    return wire


def edges(ctx, spec, method: str, scale: int, seed: int = 0) -> np.ndarray:
    """The wireframe mask (H·scale, W·scale) of ``method``'s (a radiosity method) mesh on ``spec``.

    Call after ``ctx.render(spec, method, …, seed)``: on a store miss the engine's integrator still
    holds that solve and it is reused; otherwise the scene is solved once here."""
    parsed = methods_mod.parse(method)
    key = hashlib.sha256(f"patch-mesh|{scale}|{render_key(spec, parsed, 1, seed)}".encode()).hexdigest()
    if ctx.dry:
        w, h = mitsuba_scenes.parse_resolution(dict(spec.params)["resolution"])
        return np.zeros((h * scale, w * scale), bool)
    stored = ctx.store.get(key)
    if stored is not None:
        return stored.image[:, :, 0] > 0.5
    scene = load_scene(spec)
    integrator = render_mod._integrator(parsed)     # the engine's instance: it keeps its last solve
    ids = triangle_ids(scene, integrator.solution(scene, seed), scale)
    wire = _mask(ids)
    image = np.repeat(wire[:, :, None].astype(np.float32), 3, axis=2)
    _keep(ctx.store, key, Render(image, {}, 0.0, 1, seed, {"patch_mesh": parsed.label, "scale": scale,
                                                           "scene": spec.as_dict()}))
    return wire


def _keep(store, key: str, result: Render) -> None:
    """Put ``result`` in the store; a store that cannot be written only costs the next build a solve."""
    try:
        store.put(key, result)
    except (OSError, InputError) as exc:
        warnings.warn(f"not cached: {exc}", stacklevel=3)


def stored_numbers(ctx, what: str, spec, method: str, compute) -> dict:
    """``compute()`` (a dict of numbers measured on a solve of ``method`` on ``spec``), kept in the
    store under a key derived from the render's, so that a second build does not solve again."""
    key = hashlib.sha256(f"{what}|{render_key(spec, methods_mod.parse(method), 1, 0)}".encode()).hexdigest()
    stored = ctx.store.get(key)
    if stored is not None and what in stored.provenance:
        return stored.provenance[what]
    values = compute()
    _keep(ctx.store, key, Render(np.zeros((1, 1, 3), np.float32), {}, 0.0, 1, 0, {what: values, "scene": spec.as_dict()}))
    return values


def overlay(image: np.ndarray, wire: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """``image`` upscaled (nearest) to the wire's size with the wire drawn over it (linear RGB)."""
    scale = wire.shape[0] // image.shape[0]
    big = np.repeat(np.repeat(np.asarray(image, np.float32), scale, axis=0), scale, axis=1)
    colour = COLOUR * 2.0 ** -exposure               # the PNG is written at ``exposure`` EV: the wire shows as COLOUR
    big[wire] = (1 - WIRE) * big[wire] + WIRE * colour
    return big
