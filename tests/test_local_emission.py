"""local's area_lights option: the lecture's emissive term k_e glows and lights nothing, analytically."""

import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from mitsuba_scenes.cornell import LIGHT_RADIANCE

SPP = 4


def render(scene_dict, **options):
    """(image, {aov: HxWx3}) of ``local`` with ``options`` (emission, diffuse and specular AOVs)."""
    integrator = mi.load_dict({"type": "local", "aovs": "emission,diffuse,specular", **options})
    data = np.array(mi.render(mi.load_dict(scene_dict), integrator=integrator, spp=SPP, seed=3))
    return data[:, :, :3], {name: data[:, :, 3 + 3 * i:6 + 3 * i] for i, name in enumerate(("emission", "diffuse",
                                                                                           "specular"))}


@pytest.fixture(scope="module")
def box():
    """The Cornell box: its only light is the ceiling lamp, an emissive rectangle of radiance L_e."""
    return mitsuba_scenes.build("cornell-box", resolution=32)


def test_a_room_lit_only_by_an_emissive_surface_is_black_but_for_the_emitter(box):
    image, aov = render(box, area_lights="false")
    le = np.asarray(LIGHT_RADIANCE)
    assert np.array_equal(image, aov["emission"])                 # nothing but the glow
    assert aov["diffuse"].max() == 0 and aov["specular"].max() == 0
    lit = image.max(axis=2) > 0
    assert 0 < lit.sum() < 0.1 * lit.size                          # the lamp's few pixels, nothing else
    # every pixel that is not black is the lamp's L_e times the share of the pixel it covers
    share = image[lit] / le
    assert np.allclose(share, share[:, :1], rtol=1e-5)
    assert share.max() == pytest.approx(1.0, rel=1e-5)             # a pixel wholly on the lamp: exactly L_e
    with_lights, _ = render(box)
    assert (with_lights.max(axis=2) > 0).mean() > 0.5             # the default: the lamp lights the walls (not the ceiling)


def test_without_area_lights_a_point_light_still_lights_as_alone(box):
    # the lamp and a point light: without area_lights the room is the point light's alone plus the lamp's glow
    scene = {**box, "bulb": mitsuba_scenes.parts.point_light([0.2, 0.5, 0.1], [1.0, 0.8, 0.6])}
    dark_lamp = {**scene, "light": {k: v for k, v in box["light"].items() if k != "emitter"}}
    image, aov = render(scene, area_lights=False)
    alone, _ = render(dark_lamp)
    assert aov["emission"].max() > 1.0
    assert np.allclose(image - aov["emission"], alone, rtol=1e-5, atol=1e-7)


def test_area_lights_true_is_the_default_bit_for_bit(box):
    default, _ = render(box)
    explicit, _ = render(box, area_lights="true")
    assert np.array_equal(default, explicit)


def test_the_method_option_reaches_the_plugin():
    from compare.engine import methods
    integrator = methods.parse("local:area_lights=false").integrator()
    assert mi.load_dict(integrator).area_lights is False
