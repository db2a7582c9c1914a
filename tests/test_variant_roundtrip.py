"""A scene kept loaded across a variant switch and back (the report's spectral sections do this) holds
plugin instances of the class its module defined before the switch re-imported it: bdpt and the
rasterizer must still know them as lightgap's (``local_shading.plugins.is_plugin``)."""

import mitsuba as mi
import numpy as np

import compare
from compare.engine.render import SceneSpec, load_scene
from compare.studies import spectral
from local_shading.phong import Phong
from local_shading.plugins import is_plugin

SCENE, RES = "phong-spheres", "16x12"


def _phong_bsdfs(scene):
    return [s.bsdf() for s in scene.shapes() if type(s.bsdf()).__name__ == "Phong"]


def test_a_scene_loaded_before_a_variant_round_trip_still_renders_with_bdpt():
    spec = SceneSpec.of(SCENE, resolution=RES)
    before = compare.render(SCENE, "bdpt", 2, 0, resolution=RES)
    with spectral.in_variant(spectral.plugins.spectral_variant()):
        pass
    from local_shading.phong import Phong as reimported
    bsdfs = _phong_bsdfs(load_scene(spec))
    assert bsdfs, "the scene has phong surfaces"
    # the situation itself: the kept scene's instances are of the earlier class object
    assert not any(isinstance(b, reimported) for b in bsdfs)
    assert all(is_plugin(b, reimported) for b in bsdfs)
    after = compare.render(SCENE, "bdpt", 2, 0, resolution=RES)
    assert np.array_equal(before.image, after.image)


def test_is_plugin_refuses_other_classes():
    assert not is_plugin(mi.load_dict({"type": "diffuse"}), Phong)
    assert is_plugin(mi.load_dict({"type": "phong"}), Phong)


def test_main_with_spectral_leaves_the_callers_variant(tmp_path):
    """`main(["render", ..., "--spectral"])` called from Python renders in the spectral variant and returns
    the process to the variant it found (a notebook's next render, the next test)."""
    from compare.cli import main
    before = mi.variant()
    out = tmp_path / "sodium.exr"
    assert main(["render", "why-red", "--spectral", "--set", "illuminant=LPS", "--res", "12", "--spp", "1",
                 "-o", str(out), "-q"]) == 0
    assert out.exists() and mi.variant() == before
