"""bdpt under environment lights (``constant``, ``envmap``) and with anisotropic BSDFs, against Mitsuba's path.

Statistics: 8 independent renders a side (different seeds) of small images (16²; 16 a side for the anisotropic
ball, whose mean over the ball's pixels is compared too). Each comparison asserts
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
    overhead rectangle ("overhead", 20 × 20, the camera sees its underside at the top) beside or instead of the
    environment."""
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
        scene["lamp"] = {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(10.0),
                         "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 5.0}}}
    elif lamp is not None:
        scene["lamp"] = {"type": "disk", "to_world": T().translate([0.8, 1.5, 0.5]).rotate([1, 0, 0], 90).scale(0.3),
                         "emitter": {"type": "area", "radiance": {"type": "rgb", "value": lamp}}}
    return mi.load_dict(scene)


def renders(scene, integrator, spp, seed_offset, runs=RUNS):
    integ = mi.load_dict(integrator)
    return np.stack([np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed_offset + i))
                     for i in range(runs)])


def assert_same_image(bdpt, path, what, detect=DETECT, region=None):
    """Per-pixel Welch tests (≥ 99.5 %) and the image means within 3 SE, a bias of ``detect`` detectable (SE
    asserted below ``detect`` / 4.3 of the mean); ``region`` (a (RES, RES) mask): the same for its mean too."""
    pixels, _ = pixel_welch_test(bdpt, path, alpha=ALPHA)
    assert pixels >= 0.995, f"{what}: only {pixels:.2%} of pixel channels agree"
    assert_same_mean(bdpt.mean(axis=(1, 2, 3)), path.mean(axis=(1, 2, 3)), f"{what}, image", detect)
    if region is not None:
        assert_same_mean(bdpt[:, region].mean(axis=(1, 2)), path[:, region].mean(axis=(1, 2)),
                         f"{what}, region of {region.sum()} pixels", detect)


def assert_same_mean(means_a, means_b, what, detect):
    """Two sets of per-render means agree within 3 SE, their difference's SE below ``detect`` / 4.3 of the mean."""
    (mean_a, se_a), (mean_b, se_b) = mean_and_stderr(means_a), mean_and_stderr(means_b)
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
# the same ball with an isotropic lobe of the same area (α = √(α_u α_v)) and with the lobe turned by 90° (what a
# shading frame rebuilt from the normal does at some points): the scene must tell them from ANISOTROPIC
ISOTROPIC = {"type": "roughconductor", "alpha": float(np.sqrt(0.1 * 0.6))}
TURNED = {"type": "roughconductor", "alpha_u": 0.6, "alpha_v": 0.1}
# 16 renders a side, bdpt at 512 spp and path at 1024: the SE of the ball's mean difference measured 0.10-0.14 %
# of it (three seed sets) against the 1 % / 4.3 = 0.23 % asserted, the image's 0.06-0.08 %
ANISOTROPIC_RUNS = 16
ANISOTROPIC_SPP = {"bdpt": 512, "path": 1024}


def ball_pixels(scene) -> np.ndarray:
    """The pixels whose centre's camera ray hits the ball (a sphere of radius 0.8 at the origin), (RES, RES)."""
    import drjit as dr
    row, column = np.mgrid[0:RES, 0:RES]
    centres = mi.Point2f(((column + 0.5) / RES).ravel(), ((row + 0.5) / RES).ravel())
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.5, centres, mi.Point2f(0.5))
    si = scene.ray_intersect(ray)
    on_ball = si.is_valid() & (dr.abs(dr.norm(si.p) - 0.8) < 1e-3)
    return np.array(on_ball).reshape(RES, RES)


@pytest.fixture(scope="module")
def anisotropic_path():
    """path's renders of the anisotropic ball, of the isotropic and of the turned ones, and the ball's pixels."""
    spp = ANISOTROPIC_SPP["path"]
    rendered = {}
    for seed_offset, (name, bsdf) in enumerate({"anisotropic": ANISOTROPIC, "isotropic": ISOTROPIC,
                                                "turned": TURNED}.items()):
        scene = ball_on_a_floor(bsdf, lamp="overhead")
        rendered[name] = renders(scene, {"type": "path", "max_depth": 4}, spp, 300 + 100 * seed_offset,
                                 runs=ANISOTROPIC_RUNS if name == "anisotropic" else RUNS)
    return rendered, ball_pixels(scene)


def test_the_anisotropic_scene_tells_the_lobe_from_an_isotropic_or_turned_one(anisotropic_path):
    """The scene of the bdpt test below is one where anisotropy matters: path's ball is measurably different
    with an isotropic lobe of the same area and with the lobe turned by 90° (its mean by more than 5 %, five
    times the bias the comparison detects, and its pixels fail the Welch tests), so a bdpt that lost the
    shading frame's tangent could not pass it."""
    rendered, ball = anisotropic_path
    reference = rendered["anisotropic"][:, ball].mean()
    for name in ("isotropic", "turned"):
        pixels, _ = pixel_welch_test(rendered[name], rendered["anisotropic"], alpha=ALPHA)
        assert pixels < 0.9, f"{name}: {pixels:.1%} of pixel channels agree with the anisotropic ball's"
        change = rendered[name][:, ball].mean() / reference - 1.0
        assert abs(change) > 5 * DETECT, f"{name}: the ball's mean changes by only {change:+.2%}"


@pytest.mark.parametrize("kernel", [{"max_depth": 4}, {"max_depth": 4, "loop": True}], ids=["unrolled", "loop"])
def test_anisotropic_bsdf_bdpt_equals_path(kernel, anisotropic_path):
    """An anisotropic roughconductor ball under a large overhead light: the stored vertices keep their whole
    shading frame (not one rebuilt from the normal), so the joins evaluate the lobe the walk sampled. A 1 %
    bias is detectable both in the image's mean and in the ball's (the pixels where the lobe is seen, whose
    noise averages out over ~60 pixels): the lamp spans most of the sky the ball reflects, so the highlight
    is not a few spiky samples (a 6 × 6 lamp doubled the ball's variance), and the anisotropy still changes
    the ball's mean by > 20 % (test above)."""
    rendered, ball = anisotropic_path
    scene = ball_on_a_floor(ANISOTROPIC, lamp="overhead")
    bdpt = renders(scene, {"type": "bdpt", **kernel}, ANISOTROPIC_SPP["bdpt"], seed_offset=200,
                   runs=ANISOTROPIC_RUNS)
    assert_same_image(bdpt, rendered["anisotropic"], f"anisotropic, {kernel}", region=ball)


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
