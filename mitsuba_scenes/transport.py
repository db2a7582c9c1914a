"""Scenes about light transport: mirrors and glass, and a room lit only indirectly."""

from __future__ import annotations

import mitsuba as mi

from .objects import FOV, MATERIAL, RESOLUTION, floor
from .parts import material, point_light, rectangle, rgb, sensor
from .registry import Parameter, scene

__all__ = ["indirect_room", "mirror_and_glass"]

T = mi.ScalarTransform4f


@scene("mirror-and-glass", "A mirror ball and a glass ball",
       "Ray casting shows both balls black: a perfect mirror or glass reflects no light from a light "
       "of finite size. Recursive (Whitted) ray tracing shows the floor reflected and refracted; the "
       "path tracer adds the light bounced between them. From the point light no method that starts "
       "at the eye finds a caustic (see the scene caustic).",
       ("recursive ray tracing", "reflection", "refraction", "caustics"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("ior", 1.5, "index of refraction of the glass", low=1.0, high=3.0),
        Parameter("light", "point", "kind of light", kind="str", choices=("point", "area"))))
def mirror_and_glass(**p):
    kind = p["material"]
    light = point_light((0.5, 4.0, 1.5), 40.0) if p["light"] == "point" else rectangle(
        T().translate([0.5, 4.0, 1.5]).rotate([1, 0, 0], 90).scale(0.5), material("mitsuba", 0.0),
        {"type": "area", "radiance": rgb(40.0)})
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 2.0, 5.0), target=(0, 0.7, 0), fov=p["fov"]),
        "floor": floor(kind, (0.7, 0.7, 0.6)),
        "back": rectangle(T().translate([0, 0, -2.5]).scale([10, 10, 1]), material(kind, (0.3, 0.5, 0.7))),
        "mirror-ball": {"type": "sphere", "center": [-1.0, 0.8, 0], "radius": 0.8,
                        "bsdf": {"type": "conductor", "material": "Ag"}},
        "glass-ball": {"type": "sphere", "center": [1.0, 0.8, 0.4], "radius": 0.8,
                       "bsdf": {"type": "dielectric", "int_ior": p["ior"], "ext_ior": 1.0}},
        "light": light,
    }


@scene("indirect-room", "A room lit only by light bounced off its ceiling",
       "A spotlight points at the ceiling; nothing else is lit directly. Local illumination shows one "
       "bright patch on the ceiling and a black room. The path tracer shows what really happens: the "
       "ceiling lights the whole room. The largest gap between the two, by design.",
       ("indirect light", "interreflection", "radiosity", "ambient term"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("wall_albedo", 0.75, "albedo of walls, floor and ceiling", low=0.0, high=0.95),
        Parameter("intensity", 150.0, "intensity of the spotlight (W/sr)", low=0.0, high=1e5)))
def indirect_room(**p):
    kind, a = p["material"], p["wall_albedo"]
    wall = material(kind, a)
    size = 2.0
    return {
        "type": "scene",
        "wall": wall,
        "sensor": sensor(p["resolution"], origin=(0, 1.0, 1.9), target=(0, 0.9, -2), fov=p["fov"] + 25),
        "floor": rectangle(T().rotate([1, 0, 0], -90).scale(size), {"type": "ref", "id": "wall"}),
        "ceiling": rectangle(T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(size),
                             {"type": "ref", "id": "wall"}),
        "back": rectangle(T().translate([0, 1.25, -size]).scale([size, 1.25, 1]), {"type": "ref", "id": "wall"}),
        "front": rectangle(T().translate([0, 1.25, size]).rotate([0, 1, 0], 180).scale([size, 1.25, 1]),
                           {"type": "ref", "id": "wall"}),
        "left": rectangle(T().translate([-size, 1.25, 0]).rotate([0, 1, 0], 90).scale([size, 1.25, 1]),
                          material(kind, (a, a * 0.4, a * 0.3))),
        "right": rectangle(T().translate([size, 1.25, 0]).rotate([0, 1, 0], -90).scale([size, 1.25, 1]),
                           material(kind, (a * 0.4, a * 0.5, a))),
        "table": {"type": "cube", "to_world": T().translate([0.9, 0.4, -1.2]).scale([0.6, 0.4, 0.4]),
                  "bsdf": material(kind, (0.6, 0.5, 0.4))},
        "light": {"type": "cosine_spot", "position": [-0.3, 0.2, -0.3], "direction": [0, 1, 0],
                  "exponent": 30.0, "cutoff_angle": 45.0, "intensity": rgb(p["intensity"])},
    }
