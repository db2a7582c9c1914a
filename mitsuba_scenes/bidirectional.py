"""Scenes for the three directions of ray tracing: forward (from the lights), backward (from the eye), both.

``light-gap``: a room lit only through a slit in a wall from a lamp in the next room (Veach's
"light through a door"): backward tracing rarely finds the slit, forward tracing does.
``door-ajar``: Veach's door scene: the room seen by the camera is lit only through a door left ajar
from a lamp next door that faces away from it, and the camera sees glossy surfaces. Backward tracing
rarely finds the gap, forward tracing is noisy on the glossy surfaces, bidirectional does both.
``glass-caustic``: a point light focused by a glass ball onto the floor: backward tracing can
never end a path on a point light through glass, so ``path`` renders no caustic at all.
"""

from __future__ import annotations

import mitsuba as mi

from .objects import FOV, MATERIAL, RESOLUTION, floor
from .parts import material, point_light, rectangle, rgb, sensor
from .registry import Parameter, scene

__all__ = ["door_ajar", "glass_caustic", "light_gap"]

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


DOORWAY = (0.3, 1.5)        # door-ajar: half width and height of the doorway in the dividing wall
DOOR_OVERLAP = 0.05         # the closed door overlaps the doorway by this on each side: no crack lets light by
WALL = 0.02                 # half thickness of the dividing wall, at z = -1


@scene("door-ajar", "A room lit only through a door left ajar (Veach's door scene)",
       "The lamp is in the next room and faces its far wall: no light comes straight through the door. "
       "The light that bounced there enters through the gap of the door left ajar and lights this room, "
       "whose glossy floor and glossy balls the camera sees. Path tracing (backward) must find the gap "
       "by chance and is full of fireflies; light tracing (forward) gets through the gap but is noisy on "
       "the glossy surfaces; bidirectional path tracing joins an eye path and a light path in the middle "
       "and wins. With door_angle=0 the door is shut and the room is black.",
       ("bidirectional path tracing", "light tracing", "indirect light", "variance", "glossy reflection"),
       (Parameter("resolution", 64, "image size, N or WxH", kind="resolution"),
        Parameter("fov", 60.0, "camera field of view in degrees", low=5.0, high=120.0),
        MATERIAL,
        Parameter("door_angle", 8.0, "how far the door is open, in degrees (0: shut, no light enters)",
                  low=0.0, high=90.0),
        Parameter("glossy", 0.5, "k_s of the glossy floor and balls (k_d = 0.7 - k_s on the floor)", low=0.0,
                  high=0.7),
        Parameter("exponent", 200.0, "Phong exponent of the glossy floor and balls", low=1.0, high=1e4),
        Parameter("radiance", 20000.0, "radiance of the lamp (small, and its light bounces twice before it is seen)", low=0.0, high=1e6)))
def door_ajar(**p):
    kind, ks, n = p["material"], p["glossy"], p["exponent"]
    width, height = DOORWAY
    side = (1.0 - width) / 2.0                  # the wall's parts beside the doorway: x in [width, 1]
    above = (2.0 - height) / 2.0
    box = lambda x, y, z, sx, sy, sz: T().translate([x, y, z]).scale([sx, sy, sz])
    wall = {"type": "ref", "id": "wall"}
    door = width + DOOR_OVERLAP
    # the door hangs on a hinge at x = +door on the next room's face of the wall and opens into that room
    hinge = T().translate([door, 0, -1 - WALL]).rotate([0, 1, 0], -p["door_angle"])
    return {
        "type": "scene",
        "wall": material(kind, 0.7),
        "sensor": sensor(p["resolution"], origin=(-0.55, 1.3, 1.4), target=(0.1, 0.5, -1.0), fov=p["fov"]),
        "floor": rectangle(T().translate([0, 0, 0.25]).rotate([1, 0, 0], -90).scale([1, 1.25, 1]),
                           material(kind, 0.7 - ks, ks, n)),
        "floor-next": rectangle(T().translate([0, 0, -1.75]).rotate([1, 0, 0], -90).scale([1, 0.75, 1]), wall),
        "ceiling": rectangle(T().translate([0, 2, -0.5]).rotate([1, 0, 0], 90).scale([1, 2, 1]), wall),
        "left": rectangle(T().translate([-1, 1, -0.5]).rotate([0, 1, 0], 90).scale([2, 1, 1]),
                          material(kind, (0.7, 0.25, 0.2))),
        "right": rectangle(T().translate([1, 1, -0.5]).rotate([0, 1, 0], -90).scale([2, 1, 1]),
                           material(kind, (0.2, 0.3, 0.7))),
        "back": rectangle(T().translate([0, 1, -2.5]), wall),
        "front": rectangle(T().translate([0, 1, 1.5]).rotate([0, 1, 0], 180), wall),
        "divider-left": {"type": "cube", "bsdf": wall, "to_world": box(-(width + side), 1, -1, side, 1.01, WALL)},
        "divider-right": {"type": "cube", "bsdf": wall, "to_world": box(width + side, 1, -1, side, 1.01, WALL)},
        "divider-top": {"type": "cube", "bsdf": wall, "to_world": box(0, height + above, -1, width, above, WALL)},
        "door": {"type": "cube", "bsdf": material(kind, 0.6),
                 "to_world": hinge @ box(-door, (height + DOOR_OVERLAP - 0.01) / 2, -0.015,
                                         door, (height + DOOR_OVERLAP + 0.01) / 2, 0.015)},
        "ball-left": {"type": "sphere", "center": [-0.45, 0.3, -0.2], "radius": 0.3,
                      "bsdf": material(kind, (0.05, 0.05, 0.1), ks, n)},
        "ball-right": {"type": "sphere", "center": [0.5, 0.25, 0.3], "radius": 0.25,
                       "bsdf": material(kind, (0.1, 0.05, 0.05), ks, n)},
        # the lamp faces the far wall of the next room: its light reaches the door only after a bounce
        "lamp": rectangle(T().translate([-0.4, 1.0, -2.2]).rotate([0, 1, 0], 180).scale(0.15),
                          material(kind, 0.0), {"type": "area", "radiance": rgb(p["radiance"])}),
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
