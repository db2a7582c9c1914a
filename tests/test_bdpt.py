"""bdpt: unbiased against Mitsuba's path and ptracer, per strategy, in closed form, and its refusals.

Statistics: 8 independent renders a side (different seeds), per-pixel Welch t-tests
(tests/stats.py) at family-wise α = 0.01 (Šidák over all channels), ≥ 99.5 % of channels
passing. Per-pixel tests at low spp cannot see a few-percent bias, so every comparison
also tests 4×4 block means (64 channels, same α, all must pass) and states its power:
the same test, run on the same renders with one side scaled by ``POWER_SCALE``, must fail.
"""

import mitsuba as mi
import numpy as np
import pytest

from global_shading.bdpt import strategies
from local_shading.errors import InputError
import mitsuba_scenes

from stats import pixel_welch_test as pixel_ztest

ALPHA = 0.01
RES = 32
RUNS = 8
POWER_SCALE = 1.03         # a 3 % bias must be detected by the block test


def renders(scene, integrator, spp, seed_offset=0, runs=RUNS):
    integ = mi.load_dict(integrator)
    return np.stack([np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed_offset + i))
                     for i in range(runs)])


def blocks(images, n=4):
    """Mean over n × n blocks of pixels: (K, n, n, C)."""
    k, h, w, c = images.shape
    return images[:, :h - h % n, :w - w % n].reshape(k, n, h // n, n, w // n, c).mean(axis=(2, 4))


def assert_agree(a, b, what, power=POWER_SCALE, n=4):
    """Per-pixel (≥ 99.5 %) and n × n block-mean (all) Welch tests pass; the block test fails when ``a``
    is scaled by ``power`` (its stated power: that bias is detected with these renders)."""
    pixels, _ = pixel_ztest(a, b, alpha=ALPHA)
    block, _ = pixel_ztest(blocks(a, n), blocks(b, n), alpha=ALPHA)
    scaled, _ = pixel_ztest(blocks(a, n) * power, blocks(b, n), alpha=ALPHA)
    assert pixels >= 0.995, f"{what}: only {pixels:.2%} of pixel channels agree"
    assert block == 1.0, f"{what}: only {block:.2%} of block means agree"
    assert scaled < 1.0, f"{what}: the test has no power: a {power - 1:.0%} scale still passes"


def load(name, **params):
    return mi.load_dict(mitsuba_scenes.build(name, **{"resolution": RES, **params}))


@pytest.mark.parametrize("name, params, depth, spp, power", [
    ("cornell-box", {}, 4, 16, 1.03),
    ("cornell-box-point", {}, 4, 16, 1.03),
    ("cornell-box", {"box_specular": 0.4, "box_exponent": 40.0}, 3, 16, 1.03),      # glossy phong boxes
    ("mirror-and-glass", {"light": "area"}, 5, 32, 1.05),     # caustics: noisier, 5 % power
])
def test_bdpt_agrees_with_path(name, params, depth, spp, power):
    scene = load(name, **params)
    bdpt = renders(scene, {"type": "bdpt", "max_depth": depth}, spp)
    path = renders(scene, {"type": "path", "max_depth": depth}, 2 * spp, seed_offset=100)
    assert_agree(bdpt, path, f"bdpt vs path on {name} {params}", power)


def test_bdpt_agrees_with_ptracer():
    scene = load("cornell-box")
    bdpt = renders(scene, {"type": "bdpt", "max_depth": 3}, 16)
    ptracer = renders(scene, {"type": "ptracer", "max_depth": 3}, 32, seed_offset=200)
    assert_agree(bdpt, ptracer, "bdpt vs ptracer on cornell-box")


@pytest.mark.parametrize("depth", [1, 3])
def test_furnace_closed_form(depth):
    """A closed sphere of albedo ρ glowing L_e: L = L_e (1 − ρ^k) / (1 − ρ) at max_depth k, every pixel."""
    rho = 0.5
    scene = load("furnace", albedo=rho, resolution=16)
    image = renders(scene, {"type": "bdpt", "max_depth": depth}, 16, runs=1)[0]
    expected = (1 - rho ** depth) / (1 - rho)
    assert np.all(np.isfinite(image))
    # the furnace is noiseless for path; for bdpt the s=0/t=1 splat mix leaves per-pixel noise
    assert abs(image.mean() / expected - 1) < 0.01, (image.mean(), expected)
    assert np.abs(image / expected - 1).max() < 0.25


def test_each_strategy_alone_is_unbiased_and_weighted_strategies_sum_to_the_image():
    depth = 3
    # a large ceiling light: camera subpaths hit it often, so the s = 0 strategy alone is not too sparse
    # for a per-pixel t-test at 16 spp (with the small light most pixels see no hit in 8 renders)
    scene = load("cornell-box", resolution=24, light_size=3.0)
    integ = {"type": "bdpt", "max_depth": depth, "strategies": True}
    names = mi.load_dict(integ).aov_names()
    runs = renders(scene, integ, 64)
    image = runs[..., :3]

    def channel(s, t, kind):
        i = 3 + names.index(f"s{s}t{t}.{kind}.R")
        return runs[..., i:i + 3]

    weighted_sum = sum(channel(s, t, "weighted") for s, t in strategies(depth))
    np.testing.assert_allclose(weighted_sum, image, rtol=1e-4, atol=1e-5)
    path = [renders(scene, {"type": "path", "max_depth": k}, 64, seed_offset=300) for k in range(1, depth + 1)]
    for k in range(1, depth + 1):
        # the light of exactly k segments, from path: independent differences of depth k and k − 1
        ladder = path[k - 1] - (path[k - 2] if k > 1 else 0.0)
        for s, t in strategies(depth):
            if s + t - 1 == k:
                # a strategy alone is noisy (s = 0 finds the light by chance, s, t >= 2 has 1/d² spikes):
                # 2 x 2 block means, and a stated power of 10 %
                assert_agree(channel(s, t, "unweighted"), ladder, f"strategy ({s},{t}) alone, {k} segments",
                             power=1.10, n=2)


def test_bdpt_is_deterministic():
    scene = load("cornell-box", resolution=16)
    integ = mi.load_dict({"type": "bdpt", "max_depth": 3})
    a = np.array(mi.render(scene, integrator=integ, spp=4, seed=3))
    b = np.array(mi.render(scene, integrator=integ, spp=4, seed=3))
    assert np.array_equal(a, b)


def _refused(scene_dict, integrator=None):
    from compare.render import SceneSpec, render_loaded
    scene = mi.load_dict(scene_dict)
    with pytest.raises(InputError) as info:
        render_loaded(scene, SceneSpec(name="test"), integrator or "bdpt:max_depth=3", 1, 0)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_refuses_what_it_does_not_render():
    base = mitsuba_scenes.build("cornell-box-point", resolution=8)
    ortho = dict(base, sensor={**base["sensor"], "type": "orthographic"})
    ortho["sensor"].pop("fov"), ortho["sensor"].pop("fov_axis")
    assert "OrthographicCamera" in _refused(ortho)
    assert "not supported" in _refused(dict(base, env={"type": "constant"}))
    assert "DirectionalEmitter" in _refused(dict(base, sun={"type": "directional", "direction": [0, -1, 0]}))
    fog = dict(base, fog={"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.5})
    fog["ball"] = {"type": "sphere", "radius": 0.2, "interior": {"type": "ref", "id": "fog"},
                   "bsdf": {"type": "null"}}
    assert "medium" in _refused(fog)
    assert "thindielectric" in _refused(dict(base, ball={"type": "sphere", "radius": 0.2,
                                                          "bsdf": {"type": "thindielectric"}})).lower()
    assert "max_depth" in _refused(base, "bdpt:max_depth=-1")


def test_cli_refusal_is_one_line(run_cli, tmp_path):
    code, _, err = run_cli("render", "cornell-box", "--method", "bdpt:max_depth=0", "-o", tmp_path / "x.exr")
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error:") and "max_depth" in lines[0]
    assert not (tmp_path / "x.exr").exists()
