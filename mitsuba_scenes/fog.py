"""Scenes about atmospheric attenuation: a light cone in a hazy room (media: :mod:`local_shading.media`)."""

from __future__ import annotations

import mitsuba as mi

from .objects import FOV
from .parts import material, rectangle, rgb, sensor
from .registry import Parameter, scene

__all__ = ["CAMERA", "CONE", "fog", "homogeneous", "HOUSING", "LAMP", "ROOM", "TARGET"]

T = mi.ScalarTransform4f
ROOM = 2.0          # half the room's width and depth; it is 2.5 high
LAMP, TARGET = (-0.8, 2.3, -0.6), (0.3, 0.0, -0.4)     # the spotlight and the point its axis aims at
CAMERA = (0.0, 1.2, 1.9)                              # the camera's position (inside the haze)
CONE = {"exponent": 30.0, "cutoff_angle": 25.0}        # cosine_spot's falloff cos^e φ and its cut-off (degrees)
HOUSING = 0.15      # the lecture's clear air around the lamp (parameter housing): bounded variance, no fireflies


def homogeneous(density: float, albedo: float) -> dict:
    """Mitsuba's ``homogeneous`` medium: extinction σ_t = ``density`` (1/m), isotropic phase."""
    return {"type": "homogeneous", "sigma_t": float(density), "albedo": float(albedo),
            "phase": {"type": "isotropic"}}


@scene("fog", "A spotlight's cone in a hazy room",
       "The room is filled with a haze: every ray is attenuated by e^(−σ_t d) (Beer–Lambert). The "
       "local model attenuates what it sees and the light reaching each surface, and nothing more: the "
       "cone of the spotlight stays invisible and the haze black. volpath scatters light out of the "
       "beam towards the camera: the cone glows, the haze brightens the whole room. OpenGL's fog adds one "
       "constant colour for that (local:fog=exp,fog_colour=...): it can brighten the haze, but not "
       "draw the cone, its shadow in the haze, or the glow around the lamp. housing > 0 puts the lamp in a "
       "ball of clear air: with haze right up to a point light, the light a path tracer samples from a "
       "scattering point at distance d is ∝ 1/d², whose variance diverges (∫ d⁻⁴ d³x) and shows as "
       "fireflies in volpath; methods without media (path, ptracer, bdpt) see the ball's boundary as opaque.",
       ("atmospheric attenuation", "participating media", "fog", "spotlight", "in-scattering"),
       (Parameter("resolution", 64, "image size, N or WxH", kind="resolution"), FOV,
        Parameter("material", "phong", "material flavour", kind="str", choices=("phong", "mitsuba")),
        Parameter("density", 0.25, "extinction σ_t of the haze (1/m); 0 is clear air", low=0.0, high=50.0),
        Parameter("albedo", 0.8, "single-scattering albedo of the haze (0: it only absorbs)", low=0.0, high=1.0),
        Parameter("light", "cosine_spot", "the lamp", kind="str", choices=("cosine_spot", "spot")),
        Parameter("intensity", 40.0, "intensity of the lamp on its axis (W/sr)", low=0.0, high=1e5),
        Parameter("housing", 0.0, "radius (m) of clear air around the lamp, a null-BSDF ball; 0: none",
                  low=0.0, high=0.2)))
def fog(**p):
    kind = p["material"]
    wall = material(kind, 0.6)
    lamp, target = list(LAMP), list(TARGET)
    if p["light"] == "spot":
        light = {"type": "spot", "cutoff_angle": 22.0, "beam_width": 15.0, "intensity": rgb(p["intensity"]),
                 "to_world": T().look_at(origin=lamp, target=target, up=[0, 0, 1])}
    else:
        light = {"type": "cosine_spot", "position": lamp, **CONE,
                 "direction": [t - l for t, l in zip(target, lamp)], "intensity": rgb(p["intensity"])}
    camera = sensor(p["resolution"], origin=CAMERA, target=(0, 0.9, -1.0), fov=p["fov"] + 25)
    camera["medium"] = {"type": "ref", "id": "haze"}
    housing = {} if p["housing"] <= 0 else {"housing": {
        "type": "sphere", "center": list(LAMP), "radius": float(p["housing"]), "bsdf": {"type": "null"},
        "exterior": {"type": "ref", "id": "haze"}}}
    return {
        "type": "scene",
        "haze": homogeneous(p["density"], p["albedo"]),
        "wall": wall,
        "sensor": camera,
        "floor": rectangle(T().rotate([1, 0, 0], -90).scale(ROOM), {"type": "ref", "id": "wall"}),
        "ceiling": rectangle(T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(ROOM),
                             {"type": "ref", "id": "wall"}),
        "back": rectangle(T().translate([0, 1.25, -ROOM]).scale([ROOM, 1.25, 1]), {"type": "ref", "id": "wall"}),
        "front": rectangle(T().translate([0, 1.25, ROOM]).rotate([0, 1, 0], 180).scale([ROOM, 1.25, 1]),
                           {"type": "ref", "id": "wall"}),
        "left": rectangle(T().translate([-ROOM, 1.25, 0]).rotate([0, 1, 0], 90).scale([ROOM, 1.25, 1]),
                          material(kind, (0.6, 0.25, 0.2))),
        "right": rectangle(T().translate([ROOM, 1.25, 0]).rotate([0, 1, 0], -90).scale([ROOM, 1.25, 1]),
                           material(kind, (0.2, 0.3, 0.6))),
        "ball": {"type": "sphere", "center": [0.3, 0.35, -0.4], "radius": 0.35,
                 "bsdf": material(kind, (0.7, 0.6, 0.3))},
        "light": light,
        **housing,
    }
