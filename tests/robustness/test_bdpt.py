"""Bad input to the bdpt integrator: what it does not render is refused in one line, never a wrong image.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import re

import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from local_shading.errors import InputError


def refusal(scene_dict, method="bdpt:max_depth=3") -> str:
    from compare.engine.render import SceneSpec, render_loaded
    scene = mi.load_dict(scene_dict)
    with pytest.raises(InputError) as info:
        render_loaded(scene, SceneSpec(name="test"), method, 1, 0)
    message = str(info.value)
    assert "\n" not in message
    return message


def loading_refusal(integrator_dict) -> str:
    """The one-line InputError bdpt raised while Mitsuba loaded it (Mitsuba wraps it in a RuntimeError)."""
    from local_shading.errors import plugin_error
    with pytest.raises(Exception) as info:
        mi.load_dict(integrator_dict)
    error = plugin_error(info.value)
    assert error is not None, info.value
    assert "\n" not in str(error)
    return str(error)


@pytest.fixture
def base():
    return mitsuba_scenes.build("cornell-box-point", resolution=8)


def test_orthographic_camera(base):
    """bdpt with an orthographic camera -> InputError naming OrthographicCamera"""
    base["sensor"] = {**base["sensor"], "type": "orthographic"}
    del base["sensor"]["fov"], base["sensor"]["fov_axis"]
    assert "OrthographicCamera" in refusal(base)


def test_projector_light(base):
    """bdpt with a projector light -> InputError naming Projector and why (no usable emission density for MIS)"""
    base["slide"] = {"type": "projector", "fov": 30.0}
    message = refusal(base)
    assert "Projector is not supported" in message and "density of the directions" in message


def test_environment_with_strategies(base):
    """bdpt:max_depth=3,strategies=true with a constant environment -> InputError: no per-strategy images there"""
    base["env"] = {"type": "constant"}
    message = refusal(base, "bdpt:max_depth=3,strategies=true")
    assert "strategies=true is not available with an environment light" in message


def test_directional_light(base):
    """bdpt with a directional light -> InputError naming DirectionalEmitter"""
    base["sun"] = {"type": "directional", "direction": [0, -1, 0]}
    assert "DirectionalEmitter" in refusal(base)


def test_participating_medium(base):
    """bdpt with a shape bounding a medium -> InputError saying bdpt renders surfaces only"""
    base["fog"] = {"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.5}
    base["ball"] = {"type": "sphere", "radius": 0.2, "interior": {"type": "ref", "id": "fog"},
                    "bsdf": {"type": "null"}}
    assert "medium" in refusal(base)


def test_unsupported_bsdf(base):
    """bdpt with a BSDF it does not know (thindielectric) -> InputError naming it"""
    base["ball"] = {"type": "sphere", "radius": 0.2, "bsdf": {"type": "thindielectric"}}
    assert "thindielectric" in refusal(base).lower()


@pytest.mark.parametrize("bsdf", [{"type": "roughconductor", "alpha_u": 0.05, "alpha_v": 0.3},
                                  {"type": "roughdielectric", "alpha_u": 0.1, "alpha_v": 0.2},
                                  {"type": "twosided", "bsdf": {"type": "roughconductor", "alpha_u": 0.1, "alpha_v": 0.2}}])
def test_anisotropic_bsdf(base, bsdf):
    """bdpt with an anisotropic roughconductor (roughdielectric, twosided roughconductor) -> rendered, not refused"""
    from compare.engine.render import SceneSpec, render_loaded
    base["ball"] = {"type": "sphere", "radius": 0.2, "bsdf": bsdf}
    image = render_loaded(mi.load_dict(base), SceneSpec(name="test"), "bdpt:max_depth=3", 4, 0).image
    # a finite, lit image (that it is the right one: tests/test_bdpt_environment.py against path)
    assert np.isfinite(image).all() and image.min() >= 0 and image.mean() > 0


@pytest.mark.parametrize("depth", [-2, 0])
def test_zero_or_negative_depth(base, depth):
    """bdpt:max_depth=0 or -2 (-1 is unbounded) -> InputError naming max_depth"""
    assert "max_depth" in refusal(base, f"bdpt:max_depth={depth}")


def test_unbounded_strategies_refused():
    """bdpt max_depth=-1 with strategies=true (a symbolic loop has no per-strategy images) -> InputError"""
    message = loading_refusal({"type": "bdpt", "max_depth": -1, "strategies": True})
    assert "strategies=true needs the unrolled kernel" in message


def test_cli_refusal_is_one_line(run_cli, tmp_path):
    """lightgap render --method bdpt:max_depth=0 -> one error line, exit 2, no file written"""
    code, _, err = run_cli("render", "cornell-box", "--method", "bdpt:max_depth=0", "-o", tmp_path / "x.exr")
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error:") and "max_depth" in lines[0]
    assert not (tmp_path / "x.exr").exists()


def test_camera_in_a_medium(base):
    """bdpt with a medium attached to the camera (fog) -> InputError saying the camera sits in a medium"""
    base["haze"] = {"type": "homogeneous", "sigma_t": 0.5, "albedo": 0.5}
    base["sensor"] = {**base["sensor"], "medium": {"type": "ref", "id": "haze"}}
    message = refusal(base)
    assert "camera" in message and "medium" in message and "volpath" in message


def test_fog_scene_is_refused_not_rendered_too_bright(run_cli, tmp_path):
    """lightgap render fog --method bdpt (its camera is in the haze) -> one error line, exit 2"""
    code, _, err = run_cli("render", "fog", "--res", "8", "--spp", "1", "--method", "bdpt:max_depth=3",
                           "-o", tmp_path / "x.exr")
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and "medium" in lines[0]
    assert not (tmp_path / "x.exr").exists()


@pytest.mark.parametrize("depth", [33, 200, 1000])
def test_depth_beyond_the_stated_range(base, depth):
    """bdpt:max_depth=33, 200 or 1000 (kernel size grows as max_depth²) -> InputError stating 1..32, before any kernel"""
    from global_shading.bdpt import budget
    message = refusal(base, f"bdpt:max_depth={depth}")
    # compare.methods checks the range first ("outside its range [1, 32]"); the integrator says the same
    assert "max_depth" in message and f"{budget.MAX_DEPTH}" in message and f"{depth}" in message


def test_depth_beyond_the_range_through_the_python_api():
    """mi.load_dict({"type": "bdpt", "max_depth": 1000}) -> InputError stating -1 or 1..32 and the kernel's size"""
    message = loading_refusal({"type": "bdpt", "max_depth": 1000})
    assert message.startswith("bdpt: max_depth must be -1 (unbounded, Russian roulette) or lie in 1..32, "
                              "got 1000 (an unrolled kernel of")


def test_the_cli_range_is_the_integrators():
    """compare.engine.methods' max_depth range for bdpt -> the integrator's own (budget.MAX_DEPTH)"""
    from compare.engine.methods import SPECS
    from global_shading.bdpt import budget
    option = SPECS["bdpt"].options["max_depth"]
    assert (option.low, option.high) == (-1, budget.MAX_DEPTH)


def test_memory_estimate_refuses_before_allocating():
    """bdpt:max_depth=32,strategies=true on a 2048² film (~100 GiB) -> InputError with the estimate, before allocating"""
    from global_shading.bdpt import budget
    integ = mi.load_dict({"type": "bdpt", "max_depth": 32, "strategies": True})
    cost = integ.estimate(2048 * 2048, 1)
    assert cost.bytes > 64 * 2**30 and cost.kernel_ops == budget.kernel_ops(32)
    message = refusal(mitsuba_scenes.build("cornell-box-point", resolution=2048), "bdpt:max_depth=32,strategies=true")
    assert re.search(r"needs ~\d+ GiB .* more than the", message), message


def test_unbounded_memory_estimate_is_the_loops():
    """bdpt:max_depth=-1's estimate -> the loop kernels' fixed size, passes of whole samples within pass_bytes"""
    from global_shading.bdpt import budget, loop
    integ = mi.load_dict({"type": "bdpt", "max_depth": -1})
    cost = integ.estimate(256 * 256, 64)
    assert cost.kernel_ops == budget.LOOP_KERNEL_OPS
    assert cost.bytes <= budget.LOOP_KERNEL_OPS * budget.BYTES_PER_OP + (1 << 28) + 8 * 7 * 256 * 256
    assert integ.bytes_per_sample() == loop.BYTES_PER_SAMPLE


def test_memory_estimate_grows_with_depth_spp_and_size():
    """bdpt's memory estimate at max_depth 8, 64², 16 spp -> under 1 GiB, over its film; larger with depth and size"""
    small = mi.load_dict({"type": "bdpt", "max_depth": 8})
    deep = mi.load_dict({"type": "bdpt", "max_depth": 16})
    base_cost = small.estimate(64 * 64, 16)
    assert 8 * 7 * 64 * 64 < base_cost.bytes < 2**30
    assert deep.estimate(64 * 64, 16).bytes > base_cost.bytes < small.estimate(512 * 512, 16).bytes


@pytest.mark.parametrize("value, expected", [("false", False), ("true", True), ("0", False), (False, False)])
def test_strategies_read_as_a_boolean(value, expected):
    """bdpt strategies="false" (an XML string) -> false, not bool("false") = True"""
    assert mi.load_dict({"type": "bdpt", "max_depth": 2, "strategies": value}).strategies is expected


def test_strategies_not_a_boolean():
    """bdpt strategies="banana" -> InputError naming strategies and the value"""
    assert loading_refusal({"type": "bdpt", "strategies": "banana"}) == \
        "bdpt: strategies must be true or false, got 'banana'"


def test_strategies_false_in_xml():
    """<string name="strategies" value="false"/> in a user's XML -> no strategy AOVs"""
    integ = mi.load_string('<integrator version="3.0.0" type="bdpt"><integer name="max_depth" value="2"/>'
                           '<string name="strategies" value="false"/></integrator>')
    assert integ.aov_names() == []


@pytest.mark.parametrize("value", ["2.5", "abc", "inf"])
def test_max_depth_not_a_whole_number(value):
    """bdpt max_depth="2.5" (or "abc", "inf") -> InputError naming max_depth"""
    assert loading_refusal({"type": "bdpt", "max_depth": value}).startswith("bdpt: max_depth must be")


def test_shape_without_an_id_is_named_by_type_and_index():
    """an unsupported BSDF (thindielectric) on a shape with no id in a user's XML -> the message names 'shape 1, a Sphere'"""
    scene = mi.load_string("""<scene version="3.0.0">
        <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/>
            <integer name="height" value="4"/></film></sensor>
        <emitter type="point"><point name="position" x="0" y="2" z="0"/></emitter>
        <shape type="rectangle"/>
        <shape type="sphere"><bsdf type="thindielectric"/></shape>
    </scene>""")
    integ = mi.load_dict({"type": "bdpt", "max_depth": 2})
    with pytest.raises(RuntimeError) as info:      # Mitsuba's render wraps the integrator's InputError
        mi.render(scene, integrator=integ, spp=1)
    assert isinstance(info.value.__cause__, InputError)
    info = info.value.__cause__
    sphere = [i for i, s in enumerate(scene.shapes()) if s.class_name() == "Sphere"][0]
    assert f"shape {sphere}, a Sphere" in str(info) and "''" not in str(info)


def test_emitter_without_an_id_is_named_by_type_and_index():
    """a directional light with no id in a user's XML -> the message names 'emitter 0 of type DirectionalEmitter'"""
    scene = mi.load_string("""<scene version="3.0.0">
        <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/>
            <integer name="height" value="4"/></film></sensor>
        <emitter type="directional"/><shape type="rectangle"/>
    </scene>""")
    with pytest.raises(RuntimeError) as info:
        mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": 2}), spp=1)
    assert "emitter 0 of type DirectionalEmitter" in str(info.value.__cause__)
