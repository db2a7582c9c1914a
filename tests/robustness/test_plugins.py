"""Bad input to lightgap's Mitsuba plugins (phong, cosine_spot, local) and their edge cases.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import math

import mitsuba as mi
import numpy as np
import pytest

T = mi.ScalarTransform4f
ALBEDO = 0.6
INTENSITY = 5.0
FOOTPRINT = 1e-5        # the camera sees a tiny patch of the plane: one radiance, up to 1e-5


def plane_radiance(light: dict, x: float) -> np.ndarray:
    """``local``'s image of a tiny patch at (x, 0, 0) of a Lambertian plane z = 0 lit by ``light``."""
    scene = mi.load_dict({
        "type": "scene",
        "sensor": {"type": "orthographic",
                   "to_world": T().look_at(origin=[x, 0, 5], target=[x, 0, 0], up=[0, 1, 0])
                   .scale([FOOTPRINT, FOOTPRINT, 1]),
                   "film": {"type": "hdrfilm", "width": 4, "height": 4, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "plane": {"type": "rectangle", "to_world": T().scale([20, 20, 1]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [ALBEDO] * 3}}},
        "light": light})
    return np.array(mi.render(scene, integrator=mi.load_dict({"type": "local"}), spp=4))


def lambert_under_a_point(x: float, height: float) -> float:
    """L = ρ/π · I cos θ / d² at (x, 0, 0) under an isotropic point of intensity I at (0, 0, height)."""
    d2 = x * x + height * height
    return ALBEDO / math.pi * INTENSITY * (height / math.sqrt(d2)) / d2


# -- cosine_spot beyond 90° (issue 10, item 18) -------------------------------------------------

def spot_pointing_up(exponent: float, cutoff: float) -> dict:
    """A cosine_spot 1 above the plane with its axis pointing away from it (+z)."""
    return {"type": "cosine_spot", "position": [0, 0, 1], "direction": [0, 0, 1], "exponent": exponent,
            "cutoff_angle": cutoff, "intensity": {"type": "rgb", "value": [INTENSITY] * 3}}


def test_cosine_spot_exponent_0_cutoff_120_lights_up_to_the_cutoff():
    """cosine_spot exponent=0, cutoff_angle=120 pointing away from a plane -> I cos θ/d² where φ ≤ 120°, dark beyond."""
    light = spot_pointing_up(0.0, 120.0)
    # at x = 2.5 the light leaves at φ = 180° − atan(2.5) = 111.8°: inside the cutoff, cos^0 φ = 1
    assert np.allclose(plane_radiance(light, 2.5), lambert_under_a_point(2.5, 1.0), rtol=1e-4)
    # at x = 0.5, φ = 153.4° > 120°: outside
    assert np.all(plane_radiance(light, 0.5) == 0)


def test_cosine_spot_positive_exponent_sends_nothing_behind_it():
    """cosine_spot exponent=2, cutoff_angle=150, a point at φ = 112° -> black (max(cos φ, 0)^e = 0), not NaN."""
    image = plane_radiance(spot_pointing_up(2.0, 150.0), 2.5)
    assert np.all(image == 0)


@pytest.mark.parametrize("exponent, cutoff, power", [
    (0.0, 120.0, 2 * math.pi * (1 - math.cos(math.radians(120)))),   # uniform over the cap
    (0.0, 180.0, 4 * math.pi),                                        # a point light
    (3.0, 120.0, 2 * math.pi / 4),                                    # ∫ cos^3 φ dω over the hemisphere
])
def test_cosine_spot_light_paths_carry_the_closed_form_power(exponent, cutoff, power):
    """cosine_spot's sample_ray (ptracer) with a cutoff above 90° -> every ray inside the lit cone, weight = I ∫ falloff dω."""
    spot = mi.load_dict({**spot_pointing_up(exponent, cutoff), "intensity": {"type": "rgb", "value": [1.0] * 3}})
    n = 4096
    rng = np.random.default_rng(1)
    u = [mi.Point2f(mi.Float(rng.random(n)), mi.Float(rng.random(n))) for _ in range(2)]
    ray, weight = spot.sample_ray(mi.Float(0.0), mi.Float(rng.random(n)), u[0], u[1])
    cos_phi = np.array(ray.d)[2]
    lowest = math.cos(math.radians(cutoff)) if exponent == 0 else 0.0
    assert np.all(cos_phi >= lowest - 1e-6)
    assert np.allclose(np.array(weight), power, rtol=1e-5)
    # and the directions follow the falloff: E[cos φ] of the density ∝ cos^e φ on [lowest, 1]
    e1 = exponent + 1
    expected_mean = (e1 / (e1 + 1)) * (1 - lowest ** (e1 + 1)) / (1 - lowest ** e1)
    assert abs(cos_phi.mean() - expected_mean) < 5 * cos_phi.std() / math.sqrt(n)
