"""Atmospheric attenuation: local's Beer–Lambert against closed forms and Mitsuba's volpath, the fog
term and its fit (local_shading/media.py, compare/studies/fog_fit.py)."""

import math

import mitsuba as mi
import numpy as np
import pytest
from stats import pixel_welch_test

import mitsuba_scenes
from compare.engine import methods
from compare.studies import fog_fit
from local_shading import media
from local_shading.errors import InputError

T = mi.ScalarTransform4f
ALPHA = 0.01
Z = 4.5       # a mean of many independent samples lies within 4.5 standard errors (p ≈ 7e-6)


def render(scene_dict, integrator, spp, seed=0):
    scene = scene_dict if isinstance(scene_dict, mi.Scene) else mi.load_dict(scene_dict)
    return np.array(mi.render(scene, integrator=mi.load_dict(integrator), spp=spp, seed=seed), dtype=np.float64)


def absorbing(sigma_t):
    return {"type": "homogeneous", "sigma_t": float(sigma_t), "albedo": 0.0}


def unit_sphere_scene(sigma_t=1.0, res=8):
    """The camera at the centre of a null-BSDF sphere of radius 1 holding an absorbing medium,
    under a constant sky of radiance 1. near_clip is tiny: rays start at the camera, not 0.01 on."""
    return {
        "type": "scene",
        "inside": absorbing(sigma_t),
        "sensor": {"type": "perspective", "fov": 60, "near_clip": 1e-5, "medium": {"type": "ref", "id": "inside"},
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}}},
        "boundary": {"type": "sphere", "radius": 1.0, "bsdf": {"type": "null"},
                     "interior": {"type": "ref", "id": "inside"}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0] * 3}},
    }


def test_camera_inside_an_absorbing_unit_sphere_sees_e_to_the_minus_one():
    local = render(unit_sphere_scene(), {"type": "local"}, spp=4)
    assert np.allclose(local, math.exp(-1.0), rtol=1e-4)
    # volpath's transmittance is a free-flight estimate (0 or 1 per sample): its mean
    vol = render(unit_sphere_scene(res=16), {"type": "volpath", "max_depth": -1}, spp=256)
    n = vol[..., 0].size * 256
    se = math.sqrt(math.exp(-1) * (1 - math.exp(-1)) / n)
    assert abs(vol.mean() - math.exp(-1.0)) < Z * se, (vol.mean(), se)


def slab_scene(sigma_t, slab=True):
    """A Lambertian plane z = 0 lit by a point light at height 2 through a null-BSDF slab
    z ∈ [0.9, 1.1] (|x|, |y| < 0.3) of absorbing medium; the camera looks from the side, so its
    rays miss the slab: only the light is attenuated."""
    scene = {
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 0.5, "near_clip": 1e-3,
                   "to_world": T().look_at(origin=[3, 0, 3], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 4, "height": 4, "rfilter": {"type": "box"}}},
        "plane": {"type": "rectangle", "to_world": T().scale([5, 5, 1]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5] * 3}}},
        "light": {"type": "point", "position": [0, 0, 2], "intensity": {"type": "rgb", "value": [4.0] * 3}},
    }
    if slab:
        scene["absorber"] = absorbing(sigma_t)
        scene["slab"] = {"type": "cube", "to_world": T().translate([0, 0, 1.0]).scale([0.3, 0.3, 0.1]),
                         "bsdf": {"type": "null"}, "interior": {"type": "ref", "id": "absorber"}}
    return scene


def test_a_slab_of_optical_depth_tau_transmits_e_to_the_minus_tau():
    tau = 1.0
    sigma_t = tau / 0.2                                 # the slab is 0.2 thick
    clear = render(slab_scene(0.0, slab=False), {"type": "local"}, spp=4)
    through = render(slab_scene(sigma_t), {"type": "local"}, spp=4)
    assert clear.min() > 0.01
    assert np.allclose(through, clear * math.exp(-tau), rtol=1e-4)
    vol = render(slab_scene(sigma_t), {"type": "volpath", "max_depth": 2}, spp=1024)
    vol_clear = render(slab_scene(0.0, slab=False), {"type": "volpath", "max_depth": 2}, spp=64)
    ratio = vol.mean() / vol_clear.mean()
    se = math.sqrt(math.exp(-tau) * (1 - math.exp(-tau)) / (vol[..., 0].size * 1024))
    assert abs(ratio - math.exp(-tau)) < Z * se + 1e-3, ratio


def fog_scene(**params):
    return mitsuba_scenes.build("fog", resolution=16, **params)


def test_zero_density_is_the_image_without_a_medium_exactly():
    with_medium = fog_scene(density=0.0)
    without = fog_scene(density=0.0)
    del without["haze"], without["sensor"]["medium"]
    for options in ({"type": "local"}, {"type": "local", "fog": "exp", "fog_colour": "0.3,0.2,0.1"}):
        a, b = render(with_medium, options, spp=2), render(without, options, spp=2)
        assert np.array_equal(a, b)
        assert a.max() > 0.05


def test_absorbing_medium_local_equals_volpath_at_max_depth_2():
    """Albedo 0: nothing scatters, so volpath's direct light (max_depth 2) is exactly what local
    computes — camera and shadow rays attenuated by e^{−σ_t d}. Per-pixel Welch test, 8 renders a side."""
    scene = mi.load_dict(fog_scene(density=0.6, albedo=0.0))
    local = [render(scene, {"type": "local"}, spp=16, seed=s) for s in range(8)]
    vol = [render(scene, {"type": "volpath", "max_depth": 2}, spp=256, seed=100 + s) for s in range(8)]
    fraction, _ = pixel_welch_test(local, vol, alpha=ALPHA)
    assert fraction >= 0.995, fraction
    # not vacuous: the medium changes the image by much more than the test's resolution
    clear = render(mi.load_dict(fog_scene(density=0.0)), {"type": "local"}, spp=16)
    assert np.mean(local) < 0.8 * np.mean(clear) and np.mean(local) > 0.002


def test_fog_modes_follow_opengl():
    """C = f C_surface + (1 − f) C_fog on the unit sphere (sky 1 as the 'surface', τ = σ_t)."""
    sigma_t = 0.7
    fog_colour = 0.25
    for mode, f in (("exp", math.exp(-sigma_t)), ("exp2", math.exp(-sigma_t ** 2)),
                    ("linear", 1 - sigma_t / 2.0)):
        image = render(unit_sphere_scene(sigma_t), {"type": "local", "fog": mode, "fog_colour": fog_colour}, spp=2)
        assert np.allclose(image, f * 1.0 + (1 - f) * fog_colour, rtol=1e-5), mode


def test_fog_fit_finds_the_colour_that_fakes_an_even_haze():
    """Where the in-scattered light is a constant colour, the fit recovers it exactly; on the fog
    scene it removes part of the missing light and leaves the cone (what a constant cannot fake)."""
    rng = np.random.default_rng(3)
    clear = rng.random((8, 8, 3)).astype(np.float32)
    weight = rng.random((8, 8, 3)).astype(np.float32)
    reference = clear + weight * np.array([0.2, 0.1, 0.05], dtype=np.float32)
    fit = fog_fit.fit_fog_colour(reference, clear, clear + weight)
    assert np.allclose(fit["fog_colour"], [0.2, 0.1, 0.05], rtol=1e-4)
    result = fog_fit.run("fog", resolution=16, spp=2, ref_spp=64)
    assert 0 < result["missing_energy_after_fit"] < result["missing_energy"]
    assert result["missing_energy_after_fit"] > 0.05          # the cone and the glow remain
    assert min(result["fog_colour"]) > 0


def test_methods_and_bad_options():
    assert methods.parse("voldepth:2").integrator() == {"type": "volpath", "max_depth": 2}
    assert methods.parse("volpath").side == "global"
    with pytest.raises(Exception, match="unknown fog"):
        mi.load_dict({"type": "local", "fog": "smoke"})
    with pytest.raises(Exception, match="fog_end"):
        mi.load_dict({"type": "local", "fog": "linear", "fog_end": 0})
    heterogeneous = unit_sphere_scene()
    heterogeneous["inside"] = {"type": "heterogeneous", "sigma_t": {"type": "gridvolume", "grid":
                                                                    mi.VolumeGrid(np.ones((2, 2, 2, 1), np.float32))}}
    with pytest.raises(InputError, match="not homogeneous"):      # what local asks before tracing
        media.scene_has_media(mi.load_dict(heterogeneous))
