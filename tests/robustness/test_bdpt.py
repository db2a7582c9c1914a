"""Bad input to the bdpt integrator: what it does not render is refused in one line, never a wrong image.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import mitsuba as mi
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


@pytest.fixture
def base():
    return mitsuba_scenes.build("cornell-box-point", resolution=8)


def test_orthographic_camera(base):
    """bdpt with an orthographic camera -> InputError naming OrthographicCamera"""
    base["sensor"] = {**base["sensor"], "type": "orthographic"}
    del base["sensor"]["fov"], base["sensor"]["fov_axis"]
    assert "OrthographicCamera" in refusal(base)


def test_environment_light(base):
    """bdpt with an environment (constant) light -> InputError naming the emitter type"""
    base["env"] = {"type": "constant"}
    assert "not supported" in refusal(base)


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
    """bdpt with an anisotropic roughconductor (roughdielectric, twosided roughconductor) -> InputError saying anisotropic"""
    base["ball"] = {"type": "sphere", "radius": 0.2, "bsdf": bsdf}
    message = refusal(base)
    assert "anisotropic" in message and "'ball'" in message


@pytest.mark.parametrize("depth", [-1, 0])
def test_unbounded_or_zero_depth(base, depth):
    """bdpt:max_depth=-1 or 0 (it stores every depth) -> InputError naming max_depth"""
    assert "max_depth" in refusal(base, f"bdpt:max_depth={depth}")


def test_cli_refusal_is_one_line(run_cli, tmp_path):
    """lightgap render --method bdpt:max_depth=0 -> one error line, exit 2, no file written"""
    code, _, err = run_cli("render", "cornell-box", "--method", "bdpt:max_depth=0", "-o", tmp_path / "x.exr")
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error:") and "max_depth" in lines[0]
    assert not (tmp_path / "x.exr").exists()
