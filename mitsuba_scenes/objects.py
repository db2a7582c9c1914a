"""Scenes about materials and shading: the apple, the Phong spheres, the shading modes."""

from __future__ import annotations

import math
from pathlib import Path

import mitsuba as mi

from .parts import MATERIALS, material, point_light, rectangle, rgb, sensor
from .registry import Parameter, scene

__all__ = ["apple", "DATA", "FINISHES", "floor", "FOV", "light_by_type", "LIGHT_TYPES", "MATERIAL", "phong_spheres",
           "RESOLUTION", "shading_modes"]

T = mi.ScalarTransform4f
DATA = Path(__file__).parent / "data"

RESOLUTION = Parameter("resolution", 96, "image size, N or WxH", kind="resolution")
FOV = Parameter("fov", 35.0, "camera field of view in degrees", low=5.0, high=120.0)
MATERIAL = Parameter("material", "phong", "material flavour", kind="str", choices=MATERIALS)


def floor(kind, albedo=0.8, size=10.0) -> dict:
    return rectangle(T().rotate([1, 0, 0], -90).scale([size, size, 1]), material(kind, albedo))


def _grid_floor(kind, albedo=0.8, size=10.0) -> dict:
    """The floor of :func:`floor` as a 64 x 64 grid of triangles (data/floor_grid_64.obj): shading modes
    that light a triangle at its centroid or vertices light it almost as per pixel."""
    return {"type": "obj", "filename": str(DATA / "floor_grid_64.obj"), "bsdf": material(kind, albedo),
            "to_world": T().rotate([1, 0, 0], -90).scale([size, size, 1])}


def light_by_type(light: str, colour, strength: float, position=(2.0, 4.0, 3.0), exponent: float = 20.0) -> dict:
    """One light of the lecture's kinds, aimed at the origin, of comparable brightness."""
    colour = [c * strength for c in colour]
    if light == "point":
        return {"light": point_light(position, [c * 30 for c in colour])}
    if light == "area":
        to_world = T().look_at(origin=list(position), target=[0, 0, 0], up=[0, 1, 0]).scale([0.6, 0.6, 1])
        return {"light": rectangle(to_world, material("mitsuba", 0.0),
                                   {"type": "area", "radiance": rgb([c * 30 / 1.44 for c in colour])})}
    if light == "directional":
        return {"light": {"type": "directional", "direction": [-p for p in position],
                          "irradiance": rgb([c * 1.0 for c in colour])}}
    if light == "spot":
        return {"light": {"type": "spot", "cutoff_angle": 35.0, "beam_width": 25.0,
                          "to_world": T().look_at(origin=list(position), target=[0, 0, 0], up=[0, 1, 0]),
                          "intensity": rgb([c * 30 for c in colour])}}
    if light == "cosine_spot":
        return {"light": {"type": "cosine_spot", "position": list(position),
                          "direction": [-p for p in position], "exponent": float(exponent),
                          "intensity": rgb([c * 30 for c in colour])}}
    if light == "ambient":
        # the global counterpart of the lecture's ambient term: uniform radiance from every direction
        return {"light": {"type": "constant", "radiance": rgb([c * 0.3 for c in colour])}}
    raise ValueError(light)


LIGHT_TYPES = ("ambient", "directional", "point", "spot", "cosine_spot", "area")


FINISHES = ("plastic", "diffuse", "glossy", "mirror")
GLOSSY_KS = 0.4


def _ball_finish(kind: str, finish: str, colour) -> dict:
    """The apple's BSDF: its plastic, or the same colour diffuse or glossy (k_d scaled by 1 − k_s so that
    k_d + k_s ≤ 1), or a silver mirror (Mitsuba's smooth conductor, which has no colour of its own)."""
    if finish == "mirror":
        return {"type": "conductor", "material": "Ag"}
    if finish == "diffuse":
        return material(kind, colour, 0.0, 40)
    if finish == "glossy":
        return material(kind, [c * (1.0 - GLOSSY_KS) for c in colour], GLOSSY_KS, 40)
    return material(kind, colour, 0.05 if kind != "mitsuba" else 0.0, 40)


@scene("apple", "Why does red look red? A red ball on a white table",
       "The ball absorbs green and blue and reflects red. Under global illumination that red light "
       "lands on the white table: the table blushes around the ball and the shadow turns warm. "
       "Local illumination paints the table white and the shadow grey or black.",
       ("absorption", "colour bleeding", "shadows", "diffuse reflection"),
       (RESOLUTION, FOV, MATERIAL,
        Parameter("light", "area", "kind of light", kind="str", choices=("point", "area", "directional", "spot")),
        Parameter("light_colour", (1.0, 1.0, 1.0), "colour of the light", kind="rgb", low=0.0, high=100.0),
        Parameter("apple_colour", (0.8, 0.05, 0.04), "albedo of the ball", kind="rgb", low=0.0, high=1.0),
        Parameter("table_albedo", 0.8, "albedo of the table", low=0.0, high=1.0),
        Parameter("finish", "plastic", "the ball's surface: the apple's plastic (k_s 0.05), or the same ball "
                  "diffuse, glossy (k_s 0.4, n 40) or a mirror", kind="str", choices=FINISHES)))
def apple(**p):
    kind = p["material"]
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 1.6, 4.0), target=(0, 0.5, 0), fov=p["fov"]),
        "table": floor(kind, p["table_albedo"]),
        "apple": {"type": "sphere", "center": [0, 0.6, 0], "radius": 0.6,
                  "bsdf": _ball_finish(kind, p["finish"], p["apple_colour"])},
        **light_by_type(p["light"], p["light_colour"], 1.0, position=(1.5, 3.5, 1.5)),
    }


@scene("phong-spheres", "A row of spheres: the specular term k_s max(R·E, 0)^n",
       "From left to right the exponent n grows and the highlight shrinks and sharpens; k_s grows "
       "and the highlight brightens. Switch lobe to blinn to see Blinn-Phong's rounder highlights, "
       "and material to phong-classic for the lecture's unnormalized formula.",
       ("specular reflection", "Phong exponent", "Blinn-Phong", "energy conservation"),
       (Parameter("resolution", "160x48", "image size, N or WxH", kind="resolution"), FOV, MATERIAL,
        Parameter("lobe", "phong", "specular lobe", kind="str", choices=("phong", "blinn")),
        Parameter("diffuse", 0.3, "k_d of every sphere", low=0.0, high=1.0),
        Parameter("orbit", 0.0, "the camera turned by this many degrees about the vertical axis through the "
                  "middle sphere (positive: to the right, away from the light); it still looks at that sphere",
                  low=-60.0, high=60.0)))
def phong_spheres(**p):
    kind = "phong" if p["material"] == "mitsuba" else p["material"]
    exponents = (4.0, 16.0, 64.0, 256.0, 1024.0)
    specular = (0.1, 0.2, 0.35, 0.5, 0.65)
    turn = math.radians(p["orbit"])
    spheres = {}
    for i, (n, ks) in enumerate(zip(exponents, specular)):
        kd = min(p["diffuse"], 1.0 - ks) if kind == "phong" else p["diffuse"]
        bsdf = material(kind, (kd, kd * 0.6, kd * 0.3), ks, n, lobe=p["lobe"])
        if p["material"] == "mitsuba":
            bsdf = material("mitsuba", (kd, kd * 0.6, kd * 0.3), ks, n)
        spheres[f"sphere-{i}"] = {"type": "sphere", "center": [2.2 * (i - 2), 1.0, 0], "radius": 1.0, "bsdf": bsdf}
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(11.0 * math.sin(turn), 2.0, 11.0 * math.cos(turn)),
                         target=(0, 1.0, 0), fov=p["fov"]),
        "floor": floor(p["material"], 0.5, 30.0),
        **spheres,
        "light": point_light((-3.0, 6.0, 6.0), 120.0),
    }


@scene("shading-modes", "Flat, Gouraud and Phong shading on a coarse and a smooth sphere",
       "Left, a sphere of only 120 triangles; right, a smooth one. Render with local:shading=flat to "
       "see the facets, gouraud to see the highlight smeared or lost between vertices, phong to see "
       "interpolated normals restore a round highlight on the coarse sphere.",
       ("flat shading", "Gouraud shading", "Phong shading", "vertex normals"),
       (RESOLUTION, Parameter("fov", 45.0, "camera field of view in degrees (45: both spheres whole)", low=5.0,
                              high=120.0), MATERIAL,
        Parameter("exponent", 40.0, "Phong exponent n of the spheres", low=1.0, high=10000.0),
        Parameter("specular", 0.4, "k_s of the spheres", low=0.0, high=1.0),
        Parameter("smooth", "mesh", "the right sphere: a 48-segment mesh, or Mitsuba's analytic sphere "
                  "(no facets; shaded per pixel in every mode)", kind="str", choices=("mesh", "sphere")),
        Parameter("floor", "grid", "the floor: a 64 x 64 grid (every shading mode lights it alike) or "
                  "two triangles (flat and Gouraud light it at two centroids or four far corners)",
                  kind="str", choices=("grid", "quad"))))
def shading_modes(**p):
    kind = "phong" if p["material"] == "mitsuba" else p["material"]
    ks = p["specular"]
    kd = min(0.5, 1.0 - ks) if kind == "phong" else 0.5
    bsdf = material(kind, (kd, kd * 0.8, kd * 0.5), ks, p["exponent"])
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 0.8, 6.0), target=(0, 0.8, 0), fov=p["fov"]),
        "coarse": {"type": "obj", "filename": str(DATA / "uv_sphere_12.obj"), "bsdf": bsdf,
                   "to_world": T().translate([-1.2, 0.9, 0]).scale(0.9)},
        "smooth": {"type": "obj", "filename": str(DATA / "uv_sphere_48.obj"), "bsdf": bsdf,
                   "to_world": T().translate([1.2, 0.9, 0]).scale(0.9)} if p["smooth"] == "mesh" else
                  {"type": "sphere", "center": [1.2, 0.9, 0.0], "radius": 0.9, "bsdf": bsdf},
        "floor": floor(p["material"], 0.6) if p["floor"] == "quad" else _grid_floor(p["material"], 0.6),
        "light": point_light((2.0, 4.0, 4.0), 60.0),
    }
