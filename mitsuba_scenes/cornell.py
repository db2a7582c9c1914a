"""The Cornell box, lit by its area light or by a single point light.

Geometry and colours follow Mitsuba's ``mi.cornell_box()`` (the box spans
[-1, 1]³, the camera looks in through the open front).
"""

from __future__ import annotations

import mitsuba as mi

from .parts import MATERIALS, material, point_light, rectangle, sensor
from .registry import Parameter, scene

__all__ = ["COMMON", "cornell_box", "cornell_box_point", "GREEN", "LIGHT_HALF_SIZE", "LIGHT_RADIANCE", "RED",
           "ref", "WHITE"]

T = mi.ScalarTransform4f
WHITE = (0.885809, 0.698859, 0.666422)
RED = (0.570068, 0.0430135, 0.0443706)
GREEN = (0.105421, 0.37798, 0.076425)
LIGHT_RADIANCE = (18.387, 13.9873, 6.75357)
LIGHT_HALF_SIZE = (0.23, 0.19)

COMMON = (
    Parameter("resolution", 128, "image size, N or WxH", kind="resolution"),
    Parameter("fov", 39.3, "camera field of view in degrees", low=5.0, high=120.0),
    Parameter("material", "phong", "material flavour", kind="str", choices=MATERIALS),
    Parameter("wall_albedo", 1.0, "scale of every wall's albedo", low=0.0, high=1.12),
    Parameter("box_specular", 0.0, "k_s of the two boxes (their k_d shrinks to keep k_d+k_s<=1)",
              low=0.0, high=1.0),
    Parameter("box_exponent", 30.0, "Phong exponent n of the boxes", low=0.1, high=10000.0),
)


def ref(name: str) -> dict:
    return {"type": "ref", "id": name}


def _box(p, light: dict) -> dict:
    """The box with ``light``; materials are named (white, red, green, box) so that
    ``mi.traverse`` keys stay stable even when Mitsuba merges shapes that share one."""
    kind = p["material"]
    scale = p["wall_albedo"]
    white = [min(1.0, c * scale) for c in WHITE]
    ks = p["box_specular"]
    box_bsdf = material(kind, [c * (1.0 - ks) for c in WHITE], ks, p["box_exponent"])
    walls = {
        "white": material(kind, white), "red": material(kind, [min(1.0, c * scale) for c in RED]),
        "green": material(kind, [min(1.0, c * scale) for c in GREEN]),
        "box": box_bsdf,
    }
    return {
        "type": "scene",
        **walls,
        "sensor": sensor(p["resolution"], origin=(0, 0, 3.9), target=(0, 0, 0), fov=p["fov"]),
        "floor": rectangle(T().translate([0, -1, 0]).rotate([1, 0, 0], -90), ref("white")),
        "ceiling": rectangle(T().translate([0, 1, 0]).rotate([1, 0, 0], 90), ref("white")),
        "back": rectangle(T().translate([0, 0, -1]), ref("white")),
        "red-wall": rectangle(T().translate([-1, 0, 0]).rotate([0, 1, 0], 90), ref("red")),
        "green-wall": rectangle(T().translate([1, 0, 0]).rotate([0, 1, 0], -90), ref("green")),
        "large-box": {"type": "cube", "bsdf": ref("box"),
                      "to_world": T().translate([-0.33, -0.4, -0.28]).rotate([0, 1, 0], 18.25)
                      .scale([0.3, 0.61, 0.3])},
        "small-box": {"type": "cube", "bsdf": ref("box"),
                      "to_world": T().translate([0.335, -0.7, 0.38]).rotate([0, 1, 0], -17)
                      .scale([0.3, 0.3, 0.3])},
        **light,
    }


@scene("cornell-box", "The Cornell box",
       "Look at the ceiling: no light reaches it directly, yet the path tracer shows it lit. "
       "Look at the white boxes next to the red and green walls: under global illumination "
       "they turn pink and green (colour bleeding). The area light gives soft shadow edges.",
       ("colour bleeding", "indirect light", "soft shadows", "area lights"),
       COMMON + (Parameter("light_size", 1.0, "scale of the ceiling light's side lengths",
                           low=0.05, high=4.0),))
def cornell_box(**p):
    sx, sz = (h * p["light_size"] for h in LIGHT_HALF_SIZE)
    light = rectangle(T().translate([0, 0.99, 0.01]).rotate([1, 0, 0], 90).scale([sx, sz, 1]),
                      material(p["material"], 0.0),
                      {"type": "area", "radiance": {"type": "rgb", "value": list(LIGHT_RADIANCE)}})
    return _box(p, {"light": light})


@scene("cornell-box-point", "The Cornell box under one point light",
       "The classic local-illumination look: hard shadows and walls lit only where the light sees them "
       "(the light hangs below the ceiling, so the ceiling is lit directly too). The path tracer fills "
       "the same box with bounced light: shadows are no longer black.",
       ("point lights", "1/d² falloff", "hard shadows", "indirect light"),
       COMMON + (Parameter("light_height", 0.5, "height of the point light", low=-0.95, high=0.99),
                 Parameter("intensity", 1.0, "scale of the light's intensity (W/sr)", low=0.0,
                           high=1000.0)))
def cornell_box_point(**p):
    # on-axis intensity of the area light it replaces: L · A
    area = 4 * LIGHT_HALF_SIZE[0] * LIGHT_HALF_SIZE[1]
    intensity = [c * area * p["intensity"] for c in LIGHT_RADIANCE]
    return _box(p, {"light": point_light((0, p["light_height"], 0), intensity)})
