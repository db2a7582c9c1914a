"""Validation scenes with closed-form answers: the furnace and the lit plane.

``furnace``: the camera inside a closed sphere whose inner surface emits
radiance L_e and reflects diffusely with albedo ρ. Every path sees the same
thing, so after k bounces L = L_e (1 − ρ^k)/(1 − ρ) and, summed to infinity,
L = L_e/(1 − ρ). Path tracing with max_depth k gives exactly the k-term sum.

``lit-plane``: a Lambertian plane z = 0 under one point light of intensity I at
height h, seen by an orthographic camera from above: L = I ρ cos θ / (π d²)
(normalized materials) or I k_d cos θ / d² (the lecture's classic formula).
:func:`lit_plane_radiance` gives that image analytically.
"""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np

from .parts import MATERIALS, material, rgb
from .registry import Parameter, scene

__all__ = ["furnace", "lit_plane", "LIT_PLANE_PARAMETERS", "lit_plane_radiance", "pixel_positions"]

T = mi.ScalarTransform4f


@scene("furnace", "The furnace: a closed glowing diffuse sphere",
       "Every direction sees the same glowing wall. Local illumination shows L_e plus one bounce of "
       "direct light, L_e(1+ρ); each further bounce adds ρ times the previous one, up to L_e/(1−ρ).",
       ("energy conservation", "interreflection", "validation"),
       (Parameter("resolution", 32, "image size, N or WxH", kind="resolution"),
        Parameter("material", "phong", "material flavour", kind="str", choices=MATERIALS),
        Parameter("albedo", 0.5, "diffuse albedo ρ of the wall", low=0.0, high=0.99),
        Parameter("radiance", 1.0, "emitted radiance L_e of the wall", low=0.0, high=1e4)))
def furnace(**p):
    from .parts import sensor
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 0, 0), target=(0, 0, 1), fov=60),
        "wall": {"type": "sphere", "radius": 1.0, "flip_normals": True,
                 "bsdf": material(p["material"], p["albedo"]),
                 "emitter": {"type": "area", "radiance": rgb(p["radiance"])}},
    }


LIT_PLANE_PARAMETERS = (
    Parameter("resolution", 32, "image size, N or WxH", kind="resolution"),
    Parameter("material", "phong", "material flavour", kind="str", choices=MATERIALS),
    Parameter("albedo", 0.5, "diffuse albedo ρ (k_d) of the plane", low=0.0, high=1.0),
    Parameter("intensity", 10.0, "intensity I of the point light (W/sr)", low=0.0, high=1e6),
    Parameter("height", 1.0, "height h of the light above the plane", low=0.01, high=100.0),
    Parameter("light_x", 0.3, "x of the light", low=-10.0, high=10.0),
    Parameter("light_y", -0.2, "y of the light", low=-10.0, high=10.0),
    Parameter("extent", 1.0, "half size of the visible square of the plane", low=1e-4, high=100.0),
)


@scene("lit-plane", "A Lambertian plane under one point light",
       "The brightest spot lies right under the light and fades as cos θ / d². "
       "Nothing else is in the scene, so local and global illumination agree exactly.",
       ("point lights", "1/d² falloff", "Lambert's cosine law", "validation"),
       LIT_PLANE_PARAMETERS)
def lit_plane(**p):
    s = p["extent"]
    width, height = p["resolution"]
    return {
        "type": "scene",
        # Orthographic, looking down -z: pixel (i, j) sees the plane point pixel_positions() gives.
        "sensor": {"type": "orthographic",
                   "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
                   .scale([s * width / min(width, height), s * height / min(width, height), 1]),
                   "film": {"type": "hdrfilm", "width": width, "height": height,
                            "pixel_format": "rgb", "component_format": "float32",
                            "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 16}},
        "plane": {"type": "rectangle", "to_world": T().scale([4 * s, 4 * s, 1]),
                  "bsdf": material(p["material"], p["albedo"])},
        "light": {"type": "point", "position": [p["light_x"], p["light_y"], p["height"]],
                  "intensity": rgb(p["intensity"])},
    }


def pixel_positions(resolution, extent, subsamples: int = 1):
    """World (x, y) on the plane of every pixel's sub-samples, shape (H, W, S², 2)."""
    width, height = resolution
    short = min(width, height)
    offsets = (np.arange(subsamples) + 0.5) / subsamples
    u = (np.arange(width)[:, None] + offsets[None, :]).reshape(-1) / width      # 0..1, left to right
    v = (np.arange(height)[:, None] + offsets[None, :]).reshape(-1) / height    # 0..1, top to bottom
    # Looking down -z with up = +y, image right is world +x and image top is world +y.
    x = (2.0 * u - 1.0) * extent * width / short
    y = (1.0 - 2.0 * v) * extent * height / short
    xs = x.reshape(width, subsamples)
    ys = y.reshape(height, subsamples)
    grid = np.stack(np.broadcast_arrays(xs[None, :, None, :], ys[:, None, :, None]), axis=-1)
    return grid.reshape(height, width, subsamples * subsamples, 2)


def lit_plane_radiance(resolution=32, albedo=0.5, intensity=10.0, height=1.0, light_x=0.3,
                       light_y=-0.2, extent=1.0, normalized=True, subsamples=8, **_):
    """The lit plane's exact image, averaged over each pixel's area (HxW, one channel).

    L(x) = I k_d cos θ / (π d²) (normalized) or I k_d cos θ / d² (classic), cos θ = h / d."""
    from .registry import parse_resolution
    res = parse_resolution(resolution)
    xy = pixel_positions(res, extent, subsamples)
    d2 = (xy[..., 0] - light_x) ** 2 + (xy[..., 1] - light_y) ** 2 + height ** 2
    cos_theta = height / np.sqrt(d2)
    value = intensity * albedo * cos_theta / d2
    if normalized:
        value /= math.pi
    return value.mean(axis=2)
