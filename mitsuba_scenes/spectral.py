"""Scenes about wavelength: why does red look red, under real lamps (spectra: :mod:`.spectra`)."""

from __future__ import annotations

import mitsuba as mi

from . import spectra
from .objects import FOV
from .registry import Parameter, scene

__all__ = ["BALLS", "LIGHT_DIRECTION", "RADIUS", "REFLECTANCES", "spectral_material", "sun", "why_red"]

T = mi.ScalarTransform4f
LIGHT_DIRECTION = (-0.4, -1.0, -0.7)     # where the light travels to: from above, front left
BALLS = ("white", "red", "grey")                  # left to right; the metamer goes right of red
REFLECTANCES = {"white": "white-95", "grey": "neutral-5"}
RADIUS = 0.5


def spectral_material(kind: str, reflectance) -> dict:
    """A diffuse material with a measured reflectance: our ``phong`` (k_s = 0) or Mitsuba's ``diffuse``."""
    texture = spectra.to_mitsuba(reflectance)
    if kind == "mitsuba":
        return {"type": "diffuse", "reflectance": texture}
    return {"type": "phong", "diffuse_reflectance": texture, "specular_reflectance": 0.0}


def sun(illuminant: str, strength: float, direction=LIGHT_DIRECTION) -> dict:
    """A directional light whose irradiance is the illuminant's spectrum (luminance ``strength``)."""
    return {"type": "directional", "direction": list(direction),
            "irradiance": spectra.to_mitsuba(spectra.illuminant(illuminant), strength)}


@scene("why-red", "Why does red look red? A red, a white and a grey ball under a real lamp",
       "The red ball reflects long wavelengths. Under daylight (D65) it is red; under incandescent "
       "light (A) everything turns orange and the red deepens; under a low-pressure sodium lamp (LPS, "
       "one line at 589 nm) there is no red light to reflect and the ball is a dark yellow-grey like "
       "the others (and grainy: Mitsuba picks wavelengths without looking at the lamp, so few hit the "
       "line). Rendered in RGB the lamp is a single RGB colour: RGB cannot show the lamp's spectrum "
       "(`--spectral` renders it wavelength by wavelength). With metamer=true a fourth ball, right of the red one, has the red "
       "ball's colour under D65 but another spectrum: the two match under D65 and differ under A.",
       ("colour", "wavelength", "spectral rendering", "metamerism", "light sources"),
       (Parameter("resolution", (96, 48), "image size, N or WxH", kind="resolution"), FOV,
        Parameter("material", "phong", "material flavour (diffuse either way)", kind="str",
                  choices=("phong", "mitsuba")),
        Parameter("illuminant", "D65", "the lamp (colour-science's names; LPS: low-pressure sodium)",
                  kind="str", choices=spectra.ILLUMINANTS),
        Parameter("surface", "apple", "reflectance of the red ball (apple, or a ColorChecker patch)",
                  kind="str", choices=spectra.surfaces()),
        Parameter("metamer", False, "add a ball metameric to the red one under D65", kind="bool"),
        Parameter("strength", 2.0, "luminance of the lamp's irradiance", low=0.0, high=1e4)))
def why_red(**p):
    from .parts import sensor
    kind = p["material"]
    balls = list(BALLS)
    if p["metamer"]:
        balls.insert(2, "metamer")
    shapes = {}
    for i, name in enumerate(balls):
        if name == "metamer":
            reflectance = spectra.metamer(p["surface"], "D65")
        else:
            reflectance = spectra.reflectance(REFLECTANCES.get(name, p["surface"]))
        x = (i - (len(balls) - 1) / 2.0) * 2.4 * RADIUS
        shapes[name] = {"type": "sphere", "center": [x, RADIUS, 0.0], "radius": RADIUS,
                        "bsdf": spectral_material(kind, reflectance)}
    return {
        "type": "scene",
        "sensor": sensor(p["resolution"], origin=(0, 1.5, 4.6), target=(0, 0.4, 0), fov=p["fov"]),
        "floor": {"type": "rectangle", "to_world": T().rotate([1, 0, 0], -90).scale([8, 8, 1]),
                  "bsdf": spectral_material(kind, spectra.reflectance("neutral-8"))},
        **shapes,
        "light": sun(p["illuminant"], p["strength"]),
    }
