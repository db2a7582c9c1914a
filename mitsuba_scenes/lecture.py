"""A scene made for the lecture's Phong section: spheres with the exponent n and k_s on separate axes."""

from __future__ import annotations

from .objects import MATERIAL
from .parts import material, point_light, sensor
from .registry import Parameter, scene

__all__ = ["caustic", "grid_centre", "GRID_EXPONENTS", "GRID_SPECULAR", "phong_grid", "SPACING"]

GRID_EXPONENTS = (4.0, 16.0, 64.0, 256.0)      # columns, left to right
GRID_SPECULAR = (0.6, 0.3, 0.1)                # rows, top to bottom
SPACING = 1.1


def grid_centre(row: int, column: int) -> tuple:
    return (SPACING * (column - 1.5), SPACING * (1 - row), 0.0)


@scene("phong-grid", "Spheres with the Phong exponent n across and k_s down",
       "Left to right the exponent n grows (4, 16, 64, 256): the highlight shrinks and sharpens. Top to bottom "
       "k_s falls (0.6, 0.3, 0.1): the highlight dims. Switch lobe to blinn for Blinn-Phong, material to "
       "phong-classic for the lecture's unnormalized formula.",
       ("Phong exponent", "specular coefficient", "Blinn-Phong", "energy conservation"),
       (Parameter("resolution", "192x144", "image size, N or WxH", kind="resolution"), MATERIAL,
        Parameter("lobe", "phong", "specular lobe", kind="str", choices=("phong", "blinn")),
        Parameter("diffuse", 0.3, "k_d of every sphere", low=0.0, high=1.0)))
def phong_grid(**p):
    kind = "phong" if p["material"] == "mitsuba" else p["material"]
    spheres = {}
    for row, ks in enumerate(GRID_SPECULAR):
        for column, n in enumerate(GRID_EXPONENTS):
            kd = min(p["diffuse"], 1.0 - ks) if kind == "phong" else p["diffuse"]
            spheres[f"sphere-{row}-{column}"] = {
                "type": "sphere", "center": list(grid_centre(row, column)), "radius": 0.45,
                "bsdf": material(kind, (kd, kd * 0.6, kd * 0.3), ks, n, lobe=p["lobe"])}
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 0, 9.0), target=(0, 0, 0), fov=28.0),
        **spheres,
        "light": point_light((-3.0, 4.0, 8.0), 150.0),
    }


@scene("caustic", "A glass ball focusing a small light onto the floor",
       "A small light behind and above a glass ball: the ball focuses its light into a bright spot on the floor in "
       "front of it, inside the ball's shadow. Ray casting shows only the shadow; the path tracer finds the "
       "caustic when the light has an area (and never from a point light); light tracing finds it from both.",
       ("caustics", "refraction", "forward vs backward tracing"),
       (Parameter("resolution", "160x120", "image size, N or WxH", kind="resolution"), MATERIAL,
        Parameter("light", "area", "a small spherical area light or a point light", kind="str",
                  choices=("area", "point")),
        Parameter("ior", 1.5, "index of refraction of the ball", low=1.0, high=3.0)))
def caustic(**p):
    from .objects import floor
    position = [0.0, 2.0, -3.0]
    intensity = 14.0                                 # W/sr, the same for both kinds of light
    radius = 0.15
    light = ({"type": "point", "position": position, "intensity": {"type": "rgb", "value": [intensity] * 3}}
             if p["light"] == "point" else
             {"type": "sphere", "center": position, "radius": radius,
              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [intensity / (3.14159265 * radius ** 2)] * 3}}})
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 2.6, 4.0), target=(0, 0.3, 0.4), fov=35.0),
        "floor": floor(p["material"], 0.7),
        "ball": {"type": "sphere", "center": [0.0, 0.5, 0.0], "radius": 0.5,
                 "bsdf": {"type": "dielectric", "int_ior": p["ior"], "ext_ior": 1.0}},
        "light": light,
    }
