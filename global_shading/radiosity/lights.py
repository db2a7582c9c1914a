r"""The first shot of the delta lights: irradiance H_0 on every patch, with shadow rays.

Point, spot, ``cosine_spot`` and directional lights have no area to put into the
radiosity system, so (as progressive radiosity's first step) each shoots its
light onto the patches directly: at a patch centre c with normal n,

.. math:: H_0 = \sum_{\text{lights}} L_\text{light}(c) \, \max(n · ω, 0) \, V(c, \text{light}),

``L_light`` being what the emitter's own ``sample_direction`` returns (I/d² for a
point light, with its falloff for spots), ``V`` a shadow ray through the patch
scene. Area lights are patches already (their B_e), the environment is gathered
by the form-factor rays that escape.
"""

from __future__ import annotations

import warnings

import drjit as dr
import mitsuba as mi
import numpy as np


def delta_emitters(scene) -> list:
    return [e for e in scene.emitters() if mi.has_flag(e.flags(), mi.EmitterFlags.Delta)]


def first_shot(scene, patches, occluders) -> np.ndarray:
    """H_0 (N, 3) from the delta lights of ``scene``; ``occluders`` is the scene that casts shadows.

    Parameters
    ----------
    scene : mi.Scene
        The scene whose emitters shoot.
    patches : Patches
    occluders : mi.Scene
        Usually the patch scene of :class:`global_shading.form_factors.Tracer`.

    Returns
    -------
    (N, 3) ndarray, W/m².
    """
    others = [e for e in scene.emitters() if not mi.has_flag(e.flags(), mi.EmitterFlags.Delta)
              and not mi.has_flag(e.flags(), mi.EmitterFlags.Surface)
              and not mi.has_flag(e.flags(), mi.EmitterFlags.Infinite)]
    if others:
        warnings.warn(f"radiosity ignores {len(others)} emitter(s) that are neither delta, area nor "
                      f"environment lights", stacklevel=3)
    return first_shot_at(scene, patches.centroids, patches.patch_normals, occluders)


def first_shot_at(scene, points: np.ndarray, normals: np.ndarray, occluders) -> np.ndarray:
    """H_0 (len(points), 3) at any ``points`` with unit ``normals`` (patch centres, or vertices)."""
    n = len(points)
    H = np.zeros((n, 3))
    lights = delta_emitters(scene)
    if not lights:
        return H
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.p = mi.Point3f(*np.asarray(points).T.astype(np.float32))
    si.n = mi.Normal3f(*np.asarray(normals).T.astype(np.float32))
    si.sh_frame = mi.Frame3f(si.n)
    for emitter in lights:
        ds, radiance = emitter.sample_direction(si, mi.Point2f(0.5), True)
        cos_theta = dr.dot(mi.Vector3f(si.n), ds.d)
        lit = (ds.pdf > 0) & (cos_theta > 0)
        lit &= ~occluders.ray_test(si.spawn_ray_to(ds.p), lit)
        value = dr.select(lit, radiance * cos_theta, 0.0)
        rows = np.array(value, dtype=np.float64).reshape(3, -1).T
        H += np.broadcast_to(rows, (n, 3)) if len(rows) == 1 else rows
    return H
