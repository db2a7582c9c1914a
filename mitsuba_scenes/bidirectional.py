"""Scenes for the three directions of ray tracing: forward (from the lights), backward (from the eye), both.

``light-gap``: a room lit only through a slit in a wall from a lamp in the next room (Veach's
"light through a door"): backward tracing rarely finds the slit, forward tracing does.
``glass-caustic``: a point light focused by a glass ball onto the floor: backward tracing can
never end a path on a point light through glass, so ``path`` renders no caustic at all.
"""

from __future__ import annotations

import mitsuba as mi

from .objects import FOV, MATERIAL, RESOLUTION, floor
from .parts import material, point_light, rectangle, rgb, sensor
from .registry import Parameter, scene

__all__ = ["glass_caustic", "light_gap"]

T = mi.ScalarTransform4f


@scene("light-gap", "A room lit through a slit from a lamp next door",
       "The lamp is in the room behind the wall; its light enters only through the slit. The path "
       "tracer (backward, from the eye) must find the slit by chance and stays noisy; light tracing "
       "(forward) gets light through it easily but is noisy on the glossy floor; bidirectional path "
       "tracing joins both and has the lowest error per sample. With lamp_facing=wall the lamp lights only "
       "the wall behind it (Veach's door ajar): the room gets only light that bounced next door, which "
       "the path tracer finds as rare fireflies.",
       ("bidirectional path tracing", "light tracing", "indirect light", "variance"),
       (Parameter("resolution", 64, "image size, N or WxH", kind="resolution"),
        Parameter("fov", 70.0, "camera field of view in degrees", low=5.0, high=120.0),
        MATERIAL,
        Parameter("gap", 0.06, "half width of the slit in the wall (the wall is 2 wide)", low=0.005, high=0.9),
        Parameter("floor_specular", 0.3, "k_s of the glossy floor (k_d = 0.7 - k_s)", low=0.0, high=0.7),
        Parameter("radiance", 300.0, "radiance of the lamp", low=0.0, high=1e6),
        Parameter("lamp_facing", "slit", "where the lamp shines: at the slit, or at the wall behind it (a wall "
                  "washer: the room then gets only light that bounced in the next room)", kind="str",
                  choices=("slit", "wall"))))
def light_gap(**p):
    kind, g = p["material"], p["gap"]
    wall = material(kind, 0.7)
    ks = p["floor_specular"]
    half_part = (1.0 - g) / 2.0
    return {
        "type": "scene",
        "wall": wall,
        "sensor": sensor(p["resolution"], origin=(0, 1.0, 0.95), target=(0, 0.7, -1.0), fov=p["fov"]),
        "floor": rectangle(T().translate([0, 0, -0.5]).rotate([1, 0, 0], -90).scale([1, 1.5, 1]),
                           material(kind, 0.7 - ks, ks, 40.0)),
        "ceiling": rectangle(T().translate([0, 2, -0.5]).rotate([1, 0, 0], 90).scale([1, 1.5, 1]),
                             {"type": "ref", "id": "wall"}),
        "left": rectangle(T().translate([-1, 1, -0.5]).rotate([0, 1, 0], 90).scale([1.5, 1, 1]),
                          material(kind, (0.7, 0.25, 0.2))),
        "right": rectangle(T().translate([1, 1, -0.5]).rotate([0, 1, 0], -90).scale([1.5, 1, 1]),
                           material(kind, (0.2, 0.3, 0.7))),
        "back": rectangle(T().translate([0, 1, -2]), {"type": "ref", "id": "wall"}),
        "front": rectangle(T().translate([0, 1, 1]).rotate([0, 1, 0], 180), {"type": "ref", "id": "wall"}),
        "divider-left": {"type": "cube", "bsdf": {"type": "ref", "id": "wall"},
                         "to_world": T().translate([-(g + half_part), 1, -1]).scale([half_part, 1, 0.02])},
        "divider-right": {"type": "cube", "bsdf": {"type": "ref", "id": "wall"},
                          "to_world": T().translate([g + half_part, 1, -1]).scale([half_part, 1, 0.02])},
        "lamp": rectangle(T().translate([0.55, 0.9, -1.9]).rotate([0, 1, 0], 180 if p["lamp_facing"] == "wall" else 0)
                          .scale(0.12), material(kind, 0.0),
                          {"type": "area", "radiance": rgb(p["radiance"])}),
    }


@scene("glass-caustic", "A glass ball focusing a point light onto the floor",
       "The bright spot on the floor beside the ball is a caustic: light refracted twice by the glass. "
       "Backward tracing (path) can never end a path on a point light through glass, so it renders the "
       "ball's shadow without the caustic; forward tracing (ptracer) and bidirectional tracing find it.",
       ("caustics", "refraction", "light tracing", "bidirectional path tracing"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("ior", 1.5, "index of refraction of the ball", low=1.0, high=3.0),
        Parameter("intensity", 30.0, "intensity of the point light (W/sr)", low=0.0, high=1e5)))
def glass_caustic(**p):
    kind = p["material"]
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 1.8, 3.2), target=(0.3, 0.3, 0), fov=p["fov"]),
        "floor": floor(kind, 0.8),
        "back": rectangle(T().translate([0, 0, -2.5]).scale([10, 10, 1]), material(kind, (0.5, 0.5, 0.45))),
        "ball": {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.5,
                 "bsdf": {"type": "dielectric", "int_ior": p["ior"], "ext_ior": 1.0}},
        "light": point_light((-1.0, 2.2, 0.0), p["intensity"]),
    }
