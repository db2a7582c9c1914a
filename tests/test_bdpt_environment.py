"""bdpt under environment lights (``constant``, ``envmap``) and with anisotropic BSDFs, against Mitsuba's path.

Statistics: 8 independent renders a side (different seeds) of small images (16²). Each comparison asserts
(1) per-pixel Welch t-tests at family-wise α = 0.01 (Šidák over all channels, tests/stats.py), ≥ 99.5 % of
channels passing, and (2) the image means within 3 standard errors of their difference (α ≈ 0.01 two-sided,
Welch's t with ~14 degrees of freedom), with the stated power: that standard error is asserted below
1 % / 4.3 of the mean, so a 1 % bias lies outside the band with probability ≥ 0.9.
The environment map is made here from numpy (a gradient sky with a bright patch: a glossy ball shows it).
"""

import mitsuba as mi
import numpy as np
import pytest

import global_shading  # noqa: F401  (registers bdpt)

from stats import mean_and_stderr, pixel_welch_test

ALPHA = 0.01
RUNS = 8
RES = 16
DETECT = 0.01
T = mi.ScalarTransform4f


def sky() -> mi.Bitmap:
    """A 16 × 32 latitude-longitude map: a warm gradient and a small bright patch (the sun of a glossy highlight)."""
    v = np.linspace(0.0, 1.0, 16)[:, None, None]
    u = np.linspace(0.0, 1.0, 32)[None, :, None]
    patch = (u > 0.6) & (u < 0.7) & (v < 0.4)
    value = (0.2 + 2.0 * (1.0 - v) * u + 3.0 * patch) * np.array([1.0, 0.7, 0.4])
    return mi.Bitmap(np.ascontiguousarray(value, dtype=np.float32))


def ball_on_a_floor(ball_bsdf, environment=None, lamp=None) -> mi.Scene:
    """A ball on a diffuse square floor, open to the environment; ``lamp``: a disk light (radiance) or a large
    overhead rectangle ("overhead") beside or instead of the environment."""
    scene = {
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 40.0,
                   "to_world": T().look_at(origin=[0, 1, 4], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": RES, "height": RES, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}},
        "ball": {"type": "sphere", "radius": 0.8, "bsdf": ball_bsdf},
        "floor": {"type": "rectangle", "to_world": T().translate([0, -0.8, 0]).rotate([1, 0, 0], -90).scale(2.0),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}}},
    }
    if environment is not None:
        scene["environment"] = environment
    if lamp == "overhead":
        scene["lamp"] = {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(3.0),
                         "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 5.0}}}
    elif lamp is not None:
        scene["lamp"] = {"type": "disk", "to_world": T().translate([0.8, 1.5, 0.5]).rotate([1, 0, 0], 90).scale(0.3),
                         "emitter": {"type": "area", "radiance": {"type": "rgb", "value": lamp}}}
    return mi.load_dict(scene)


def renders(scene, integrator, spp, seed_offset):
    integ = mi.load_dict(integrator)
    return np.stack([np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed_offset + i))
                     for i in range(RUNS)])


def assert_same_image(bdpt, path, what, detect=DETECT):
    """Per-pixel Welch tests (≥ 99.5 %) and the image means within 3 SE, a bias of ``detect`` detectable (SE
    asserted below ``detect`` / 4.3 of the mean)."""
    pixels, _ = pixel_welch_test(bdpt, path, alpha=ALPHA)
    assert pixels >= 0.995, f"{what}: only {pixels:.2%} of pixel channels agree"
    (mean_a, se_a), (mean_b, se_b) = (mean_and_stderr(images.mean(axis=(1, 2, 3))) for images in (bdpt, path))
    se = float(np.hypot(se_a, se_b))
    assert se <= detect / 4.3 * mean_b, f"{what}: too few samples to see a {detect:.0%} bias (SE {se / mean_b:.2%})"
    assert abs(mean_a - mean_b) <= 3.0 * se, \
        f"{what}: bdpt {mean_a:.5f} ± {se_a:.5f} against path {mean_b:.5f} ± {se_b:.5f} ({(mean_a - mean_b) / se:+.1f} SE)"


CASES = {
    # (a) a diffuse ball under a uniform sky: the escape, next-event estimation and the disk's light subpaths
    "constant, diffuse": ({"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.6}},
                          {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}}, None, -1),
    # (b) a glossy metal ball mirrors the map's bright patch: importance-sampled envmap directions
    "envmap, roughconductor": ({"type": "roughconductor", "alpha": 0.2}, "sky", None, -1),
    # (c) the map and an area light together, at a finite depth (the loops, with light selection over both)
    "envmap + area light, roughplastic": ({"type": "roughplastic", "alpha": 0.2}, "sky", 20.0, 5),
}


@pytest.mark.parametrize("case", list(CASES))
def test_environment_lit_bdpt_equals_path(case):
    """bdpt (64 spp) and path (256 spp) at the same max_depth give the same image under the environment."""
    ball, environment, lamp, depth = CASES[case]
    if environment == "sky":
        environment = {"type": "envmap", "bitmap": sky()}
    scene = ball_on_a_floor(ball, environment, lamp)
    bdpt = renders(scene, {"type": "bdpt", "max_depth": depth}, 64, seed_offset=0)
    path = renders(scene, {"type": "path", "max_depth": depth}, 256, seed_offset=100)
    assert_same_image(bdpt, path, case)


ANISOTROPIC = {"type": "roughconductor", "alpha_u": 0.1, "alpha_v": 0.6}


@pytest.mark.parametrize("kernel", [{"max_depth": 4}, {"max_depth": 4, "loop": True}], ids=["unrolled", "loop"])
def test_anisotropic_bsdf_bdpt_equals_path(kernel):
    """An anisotropic roughconductor ball under a large overhead light, bdpt 128 spp and path 512: the stored
    vertices keep their whole shading frame (not one rebuilt from the normal), so the joins evaluate the lobe
    the walk sampled. The sharp lobe is spiky: the power stated here is a 2 % bias (a frame rebuilt from the
    normal alone measured +0.7 %, 2.4 SE, in one run of this scene)."""
    scene = ball_on_a_floor(ANISOTROPIC, lamp="overhead")
    bdpt = renders(scene, {"type": "bdpt", **kernel}, 128, seed_offset=200)
    path = renders(scene, {"type": "path", "max_depth": 4}, 512, seed_offset=300)
    assert_same_image(bdpt, path, f"anisotropic, {kernel}", detect=0.02)


def test_environment_scene_renders_in_the_loops_at_a_finite_depth():
    """An environment makes bdpt use the symbolic loops whatever max_depth: a render at max_depth 3 after
    one at 5 compiles no new kernel (the unrolled kernel, whose size depends on the depth, would)."""
    import drjit as dr
    scene = ball_on_a_floor({"type": "diffuse"}, {"type": "constant"})
    np.array(mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": 5}), spp=2))
    _, soft, hard = dr.detail.launch_stats()
    np.array(mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": 3}), spp=3, seed=1))
    _, soft_after, hard_after = dr.detail.launch_stats()
    assert (soft_after - soft, hard_after - hard) == (0, 0)
