"""Scenes about lights: one of each kind, and several at once."""

from __future__ import annotations

import mitsuba as mi

from .objects import FOV, LIGHT_TYPES, MATERIAL, RESOLUTION, floor, light_by_type
from .parts import material, point_light
from .registry import Parameter, scene

__all__ = ["light_types", "multiple_lights", "sensor_for"]

T = mi.ScalarTransform4f


def _still_life(kind) -> dict:
    """A sphere and a box on a floor: something round, something flat, something to cast shadows on."""
    return {
        "floor": floor(kind, 0.7),
        "ball": {"type": "sphere", "center": [-0.7, 0.6, 0], "radius": 0.6,
                 "bsdf": material(kind, (0.2, 0.4, 0.7), 0.2 if kind != "mitsuba" else 0.0, 30)},
        "box": {"type": "cube", "to_world": T().translate([0.8, 0.45, -0.2]).rotate([0, 1, 0], 30).scale(0.45),
                "bsdf": material(kind, (0.7, 0.6, 0.2))},
    }


@scene("light-types", "One still life under each kind of light",
       "Pick the light: the lecture's ambient term has no direction and no shadows; here ambient is a "
       "uniform sky, which both local (through its shadow rays) and the path tracer shadow; directional "
       "light falls off nowhere; a point "
       "light falls off as 1/d²; a spotlight adds a cone (spot: Mitsuba's linear edge, cosine_spot: "
       "the lecture's cos^e); an area light casts soft shadows.",
       ("ambient light", "directional light", "point light", "spotlight", "area light"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("light", "point", "kind of light", kind="str", choices=LIGHT_TYPES),
        Parameter("strength", 1.0, "scale of the light's power", low=0.0, high=1000.0),
        Parameter("spot_exponent", 20.0, "exponent e of cosine_spot's cos^e falloff", low=0.0, high=10000.0)))
def light_types(**p):
    return {
        "type": "scene",
        "sensor": sensor_for(p),
        **_still_life(p["material"]),
        **light_by_type(p["light"], (1.0, 1.0, 1.0), p["strength"], exponent=p["spot_exponent"]),
    }


def sensor_for(p):
    from .parts import sensor
    return sensor(p["resolution"], origin=(0, 2.2, 4.5), target=(0, 0.4, 0), fov=p["fov"])


@scene("multiple-lights", "Three coloured point lights",
       "A red, a green and a blue light: where all three reach, the floor is lit by their sum (tinted by "
       "how far each light is); each object casts "
       "three shadows, each the colour of the two lights that still reach it (cyan, magenta, yellow). "
       "The local model sums the lights one by one.",
       ("multiple lights", "additive colour", "shadows", "point lights"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("intensity", 8.0, "intensity of each light (W/sr)", low=0.0, high=1e4),
        Parameter("height", 3.0, "height of the lights", low=0.5, high=20.0)))
def multiple_lights(**p):
    h, i = p["height"], p["intensity"]
    return {
        "type": "scene",
        "sensor": sensor_for(p),
        **_still_life(p["material"]),
        "red": point_light((-2.0, h, 1.0), (i, 0.0, 0.0)),
        "green": point_light((0.0, h, 2.5), (0.0, i, 0.0)),
        "blue": point_light((2.0, h, 1.0), (0.0, 0.0, i)),
    }
