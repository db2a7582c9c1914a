"""bdpt: unbiased against Mitsuba's path and ptracer, per strategy, and in closed form (refusals: robustness/).

Statistics: 8 independent renders a side (different seeds), per-pixel Welch t-tests
(tests/stats.py) at family-wise α = 0.01 (Šidák over all channels), ≥ 99.5 % of channels
passing. Per-pixel tests at low spp cannot see a few-percent bias, so every comparison
also tests 4×4 block means (64 channels, same α, all must pass) and states its power:
the same test, run on the same renders with one side scaled by ``POWER_SCALE``, must fail.
"""

import mitsuba as mi
import numpy as np
import pytest

from global_shading.bdpt.integrator import strategies
import mitsuba_scenes

from stats import mean_and_stderr, pixel_welch_test as pixel_ztest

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
    ("cornell-box", {"box_specular": 0.4, "box_exponent": 40.0}, 3, 32, 1.03),      # glossy phong boxes
    ("mirror-and-glass", {"light": "area"}, 5, 64, 1.05),     # caustics: noisier, 5 % power
    ("cornell-box", {"material": "mitsuba", "box_specular": 0.3}, 3, 32, 1.03),    # diffuse + roughplastic
    ("light-types", {"light": "spot"}, 3, 16, 1.03),          # Mitsuba's spot: uniform-cone emission pdf
    ("indirect-room", {}, 3, 128, 1.05),   # cosine_spot (emission pdf ∝ cos^e); spiky: 128 spp, 5 % power
    ("multiple-lights", {}, 3, 64, 1.03),                     # three point lights: light selection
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


def test_bdpt_image_does_not_depend_on_the_pass_split():
    """A sample's random stream is keyed by its number in the image, not its lane in a pass: a render
    split into one pass per sample (a tiny pass_bytes) is the one-pass render bit for bit."""
    scene = load("cornell-box", resolution=24)
    one = mi.load_dict({"type": "bdpt", "max_depth": 3})
    split = mi.load_dict({"type": "bdpt", "max_depth": 3, "pass_bytes": 1 << 16})
    assert split.bytes_per_sample() * 24 * 24 * 2 > 1 << 16 >= split.bytes_per_sample() * 24 * 24   # 1 spp a pass
    a = np.array(mi.render(scene, integrator=one, spp=4, seed=3))
    b = np.array(mi.render(scene, integrator=split, spp=4, seed=3))
    assert np.array_equal(a, b)


def _pixels_not_seeing(scene, shape_index, sub=4):
    """Mask of pixels none of whose sub × sub sample rays hits ``scene.shapes()[shape_index]`` directly."""
    import drjit as dr
    sensor = scene.sensors()[0]
    width, height = (int(v) for v in sensor.film().crop_size())
    idx = dr.arange(mi.UInt32, width * height * sub * sub)
    pixel, offset = idx // (sub * sub), idx % (sub * sub)
    pos = mi.Vector2f(mi.Float(pixel % width) + (mi.Float(offset % sub) + 0.5) / sub,
                      mi.Float(pixel // width) + (mi.Float(offset // sub) + 0.5) / sub)
    ray, _ = sensor.sample_ray(0.0, 0.5, pos / mi.Vector2f(width, height), mi.Point2f(0.5))
    si = scene.ray_intersect(ray)
    target = dr.reinterpret_array(mi.UInt32, mi.ShapePtr(scene.shapes()[shape_index]))
    hits = np.array(dr.reinterpret_array(mi.UInt32, si.shape) == target).reshape(height, width, sub * sub)
    return ~hits.any(axis=-1)


def test_caustic_bdpt_agrees_with_ptracer_and_path_misses_it():
    """glass-caustic: where the camera sees no glass, bdpt = ptracer; path lacks the caustic's light."""
    scene = load("glass-caustic", resolution=24)
    ball = [i for i, s in enumerate(scene.shapes()) if s.class_name() == "Sphere"][0]
    mask = _pixels_not_seeing(scene, ball)
    bdpt = renders(scene, {"type": "bdpt", "max_depth": 5}, 32)
    ptracer = renders(scene, {"type": "ptracer", "max_depth": 5}, 64, seed_offset=400)
    path = renders(scene, {"type": "path", "max_depth": 5}, 64, seed_offset=500)
    pixels, _ = pixel_ztest(bdpt[:, mask], ptracer[:, mask], alpha=ALPHA)
    assert pixels >= 0.995, f"bdpt vs ptracer off the ball: only {pixels:.2%} agree"
    # the caustic (light through the ball onto the floor, which path never samples), found in renders
    # independent of the ones tested
    found_by = renders(scene, {"type": "ptracer", "max_depth": 5}, 64, seed_offset=800, runs=2).mean(axis=0)
    path_apart = renders(scene, {"type": "path", "max_depth": 5}, 64, seed_offset=900, runs=2).mean(axis=0)
    caustic = (found_by.sum(-1) > 2.0 * path_apart.sum(-1) + 0.3) & mask
    assert caustic.sum() >= 2, "no caustic found in ptracer's image"
    missing, _ = pixel_ztest(path[:, caustic], bdpt[:, caustic], alpha=ALPHA)
    assert missing < 0.5, f"path agrees with bdpt on {missing:.0%} of the caustic's pixels"


@pytest.mark.parametrize("lamp_facing, reference_method", [("slit", "path"), ("wall", "ptracer")])
def test_light_gap_bdpt_has_the_lowest_error_at_equal_spp(lamp_facing, reference_method):
    """light-gap: at equal spp bdpt's relMSE is below path's and ptracer's (the scene built for it). With the
    lamp facing the wall the reference is ptracer's (path's fireflies there need far more samples)."""
    from compare import metrics
    scene = load("light-gap", resolution=24, lamp_facing=lamp_facing)
    reference = renders(scene, {"type": reference_method, "max_depth": 6}, 4096, seed_offset=600, runs=1)[0]
    errors = {m: metrics.relmse(reference, renders(scene, {"type": m, "max_depth": 6}, 16, seed_offset=700,
                                                   runs=1)[0]) for m in ("path", "ptracer", "bdpt")}
    assert errors["bdpt"] < min(errors["path"], errors["ptracer"]), errors


def test_light_gap_lamp_facing_the_wall_bdpt_agrees_with_ptracer():
    """light-gap, lamp_facing=wall (all light bounced next door): bdpt = ptracer per pixel and in block means;
    a noisy scene (light through the slit only), so the stated power is 10 %."""
    scene = load("light-gap", resolution=24, lamp_facing="wall")
    bdpt = renders(scene, {"type": "bdpt", "max_depth": 4}, 32)
    ptracer = renders(scene, {"type": "ptracer", "max_depth": 4}, 128, seed_offset=1000)
    assert_agree(bdpt, ptracer, "bdpt vs ptracer on light-gap lamp_facing=wall", power=1.10)


# -- delta vertices: a narrow spot whose whole cone falls on a glass, mirror or rough-glass ball (issue 25 §1) --

DELTA_BALLS = {"glass": {"type": "dielectric", "int_ior": 1.5},
               "mirror": {"type": "conductor"},
               "rough-glass": {"type": "roughdielectric", "alpha": 0.1, "int_ior": 1.5}}
DELTA_DEPTH = 8     # the shortest path bdpt renders in the ball's pixels (a caustic seen through the ball) has 7
DELTA_RUNS = 8


def ball_in_a_box(ball_bsdf, light="spot", res=32):
    """A 2-unit box of diffuse walls with a ball on the floor, lit by a narrow Mitsuba ``spot`` whose whole cone
    (12°) falls on the ball, or (``light="area"``) by a small disk light under the ceiling instead, which
    ``path`` can find through the ball."""
    T = mi.ScalarTransform4f

    def wall(to_world, colour):
        return {"type": "rectangle", "to_world": to_world,
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": colour}}}
    if light == "spot":
        lamp = {"type": "spot", "cutoff_angle": 12.0, "beam_width": 8.0, "intensity": {"type": "rgb", "value": 30.0},
                "to_world": T().look_at(origin=[0, 0.95, 0], target=[0, -0.5, 0], up=[0, 0, 1])}
    else:
        lamp = {"type": "disk", "to_world": T().translate([0, 0.99, 0]).rotate([1, 0, 0], 90).scale(0.25),
                "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 48.0}},
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}}}
    grey = (0.7, 0.7, 0.7)
    return mi.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 40.0,
                   "to_world": T().look_at(origin=[0, 0, 3.8], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}},
        "floor": wall(T().translate([0, -1, 0]).rotate([1, 0, 0], -90), grey),
        "ceiling": wall(T().translate([0, 1, 0]).rotate([1, 0, 0], 90), grey),
        "back": wall(T().translate([0, 0, -1]), grey),
        "left": wall(T().translate([-1, 0, 0]).rotate([0, 1, 0], 90), (0.6, 0.1, 0.1)),
        "right": wall(T().translate([1, 0, 0]).rotate([0, 1, 0], -90), (0.1, 0.5, 0.1)),
        "ball": {"type": "sphere", "center": [0, -0.5, 0], "radius": 0.4, "bsdf": ball_bsdf},
        "light": lamp,
    })


def region_means(images, mask):
    """Each render's mean over the pixels of ``mask`` (all channels): (K,)."""
    return images[:, mask].mean(axis=(1, 2))


def assert_means_agree(a, b, what, detect=0.01, sigmas=3.0):
    """The means of the per-render values ``a`` and ``b`` agree within ``sigmas`` standard errors of their
    difference (α ≈ 0.01 two-sided for 8 + 8 renders, Welch's t with ~14 degrees of freedom), and the test
    has the stated power: that standard error is below ``detect`` / (sigmas + 1.3) of the mean, so a relative
    bias of ``detect`` lies outside the band with probability ≥ 0.9."""
    (mean_a, se_a), (mean_b, se_b) = mean_and_stderr(a), mean_and_stderr(b)
    se = float(np.hypot(se_a, se_b))
    assert se <= detect / (sigmas + 1.3) * mean_b, \
        f"{what}: too few samples to see a {detect:.0%} bias (SE {se / mean_b:.2%} of the mean)"
    assert abs(mean_a - mean_b) <= sigmas * se, \
        f"{what}: {mean_a:.5f} ± {se_a:.5f} against {mean_b:.5f} ± {se_b:.5f} ({(mean_a - mean_b) / se:+.1f} SE)"


@pytest.fixture(scope="module")
def spot_on_ball():
    """For each ball: (bdpt renders, ptracer renders, mask of pixels that see no ball), 8 + 8 renders of
    32² at max_depth 8 (bdpt 32 spp, ptracer 64 spp)."""
    out = {}
    for name, bsdf in DELTA_BALLS.items():
        scene = ball_in_a_box(bsdf)
        ball = [i for i, s in enumerate(scene.shapes()) if s.class_name() == "Sphere"][0]
        bdpt = renders(scene, {"type": "bdpt", "max_depth": DELTA_DEPTH}, 32, seed_offset=1100, runs=DELTA_RUNS)
        ptracer = renders(scene, {"type": "ptracer", "max_depth": DELTA_DEPTH}, 64, seed_offset=1200,
                          runs=DELTA_RUNS)
        out[name] = bdpt, ptracer, _pixels_not_seeing(scene, ball)
    return out


@pytest.mark.parametrize("name", list(DELTA_BALLS))
def test_spot_through_a_delta_ball_bdpt_mean_equals_ptracer_where_ptracer_sees(spot_on_ball, name):
    """Nearly all light crosses a delta vertex (glass, mirror) or a sharp glossy one (rough glass, α = 0.1)
    first. Where the camera does not look at the ball, bdpt's image mean equals ptracer's within 3 SE, a
    1 % bias detected (the SE of the difference, ~0.2 % of the mean here, is asserted ≤ 0.23 %). On the
    ball's own pixels ptracer cannot answer for a delta ball (next test): the mean over the whole image
    is compared for rough glass only, at a stated 5 % (the caustic seen through it is noisy)."""
    bdpt, ptracer, off_ball = spot_on_ball[name]
    assert_means_agree(region_means(bdpt, off_ball), region_means(ptracer, off_ball), f"{name}, off the ball")
    if name == "rough-glass":
        whole = np.ones_like(off_ball)
        assert_means_agree(region_means(bdpt, whole), region_means(ptracer, whole), f"{name}, whole image",
                           detect=0.05)


AREA_DEPTH = 5      # camera -> ball -> ball -> wall -> lamp and one bounce more: delta vertices on the camera side


@pytest.fixture(scope="module")
def area_on_ball():
    """For the glass and mirror balls lit by the disk light: (bdpt, path, ptracer renders, mask of pixels
    that see the ball), 32² at max_depth 5; bdpt 64 spp, path 256, ptracer 32 (8, 8 and 4 renders)."""
    out = {}
    for name in ("glass", "mirror"):
        scene = ball_in_a_box(DELTA_BALLS[name], light="area")
        ball = [i for i, s in enumerate(scene.shapes()) if s.class_name() == "Sphere"][0]
        bdpt = renders(scene, {"type": "bdpt", "max_depth": AREA_DEPTH}, 64, seed_offset=1300)
        path = renders(scene, {"type": "path", "max_depth": AREA_DEPTH}, 256, seed_offset=1400)
        ptracer = renders(scene, {"type": "ptracer", "max_depth": AREA_DEPTH}, 32, seed_offset=1500, runs=4)
        out[name] = bdpt, path, ptracer, ~_pixels_not_seeing(scene, ball)
    return out


@pytest.mark.parametrize("name, detect", [("glass", 0.10), ("mirror", 0.20)])
def test_in_a_delta_ball_bdpt_equals_path_and_ptracer_misses_the_light(area_on_ball, name, detect):
    """The third estimator for the ball's own pixels: with a disk light that ``path`` finds through the ball,
    bdpt's mean over those pixels equals path's within 3 SE (stated power: a 10 % bias on glass, 20 % on the mirror, whose image
    of the lamp both find only by hitting it; SE asserted), and
    ptracer's is less than half of it — a light tracer joins light vertices to the pinhole, which a delta
    surface seen by the camera never lets through. So bdpt's excess over ptracer on a delta ball (+4.3 %
    over the whole image for glass, +1.6 % for the mirror, with the spot) is light ptracer misses."""
    bdpt, path, ptracer, on_ball = area_on_ball[name]
    assert_means_agree(region_means(bdpt, on_ball), region_means(path, on_ball), f"{name}, on the ball",
                       detect=detect)
    assert region_means(ptracer, on_ball).mean() < 0.5 * region_means(path, on_ball).mean()


def test_a_new_spp_or_seed_compiles_no_new_kernel():
    """spp, pass counts and seeds are opaque values: after a render at 16 spp, renders at 17 and 23 spp
    (another seed, and a two-pass split) need no kernel new to the process — drjit's launch statistics
    count every kernel compiled or read from its disk cache — and their images do differ."""
    import drjit as dr
    scene = load("cornell-box", resolution=16)
    integ = mi.load_dict({"type": "bdpt", "max_depth": 3})
    first = np.array(mi.render(scene, integrator=integ, spp=16, seed=0))
    _, soft, hard = dr.detail.launch_stats()
    later = [np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed)) for spp, seed in ((17, 0), (23, 5))]
    split = mi.load_dict({"type": "bdpt", "max_depth": 3, "pass_bytes": 1 << 16})   # 1 spp a pass
    later.append(np.array(mi.render(scene, integrator=split, spp=2, seed=1)))
    _, soft_after, hard_after = dr.detail.launch_stats()
    assert (soft_after - soft, hard_after - hard) == (0, 0)
    assert not np.array_equal(first, later[0]) and not np.array_equal(later[0], later[1])


# -- unbounded depth: max_depth = -1, Russian roulette, symbolic loops (issue 25 §2) --

def test_unbounded_closed_furnace():
    """A closed sphere of albedo ρ = 0.8 glowing L_e = 1: unbounded, L = L_e / (1 − ρ) = 5 (a bounded depth k
    misses ρ^k: 17 % at 8). 16 renders × 128 spp of 16²: the mean is within 0.3 % and its SE (~0.06 %),
    asserted below 0.1 %, puts 0.3 % at ≥ 3 SE."""
    rho = 0.8
    scene = load("furnace", albedo=rho, resolution=16)
    means = renders(scene, {"type": "bdpt", "max_depth": -1}, 128, seed_offset=1600, runs=16).mean(axis=(1, 2, 3))
    mean, se = mean_and_stderr(means)
    expected = 1.0 / (1.0 - rho)
    assert se < 0.001 * expected, f"SE {se / expected:.3%} too large to test 0.3 %"
    assert abs(mean / expected - 1) < 0.003, (mean, se, expected)


@pytest.mark.parametrize("name, params, detect", [
    ("cornell-box", {}, 0.02),              # area light: s = 0 and (1, 1) weighted against the rest
    ("cornell-box-point", {}, 0.02),        # a delta light
    ("light-gap", {"resolution": 24}, 0.05),   # the scene built for bdpt; path is noisy there
])
def test_unbounded_bdpt_agrees_with_unbounded_path(name, params, detect):
    """bdpt and path both at max_depth −1: per-pixel Welch tests (≥ 99.5 % of channels) and the image means
    within 3 SE, with the power stated per scene (the bias ``detect`` is found, SE asserted)."""
    scene = load(name, **params)
    bdpt = renders(scene, {"type": "bdpt", "max_depth": -1}, 32, seed_offset=1700)
    path = renders(scene, {"type": "path", "max_depth": -1}, 256, seed_offset=1800)
    pixels, _ = pixel_ztest(bdpt, path, alpha=ALPHA)
    assert pixels >= 0.995, f"{name}: only {pixels:.2%} of pixel channels agree"
    assert_means_agree(bdpt.mean(axis=(1, 2, 3)), path.mean(axis=(1, 2, 3)), f"{name} unbounded", detect=detect)


def test_loop_kernel_at_a_finite_depth_agrees_with_path():
    """loop=true at max_depth 4 (the symbolic loops cut at a depth) = path at max_depth 4: Welch tests per pixel
    and in 4 × 4 blocks, 3 % power, as the unrolled kernel's tests."""
    scene = load("cornell-box-point")
    bdpt = renders(scene, {"type": "bdpt", "max_depth": 4, "loop": True}, 16)
    path = renders(scene, {"type": "path", "max_depth": 4}, 32, seed_offset=1900)
    assert_agree(bdpt, path, "bdpt loop=true vs path at max_depth 4")


def test_the_loop_kernel_does_not_grow_with_depth():
    """After an unbounded render, renders at max_depth 3 and 12 with loop=true (and another spp and seed) meet
    no kernel new to the process: the depth is an opaque value of one fixed pair of kernels."""
    import drjit as dr
    scene = load("cornell-box", resolution=16)
    np.array(mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": -1}), spp=4, seed=0))
    _, soft, hard = dr.detail.launch_stats()
    images = [np.array(mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": depth, "loop": True}),
                                 spp=spp, seed=seed)) for depth, spp, seed in ((3, 5, 1), (12, 4, 2))]
    _, soft_after, hard_after = dr.detail.launch_stats()
    assert (soft_after - soft, hard_after - hard) == (0, 0)
    assert images[0].mean() < images[1].mean()      # the depth did reach the kernel: more bounces, more light


def test_unbounded_is_deterministic_and_does_not_depend_on_the_pass_split():
    """max_depth −1: the same seed gives the same image bit for bit, in one pass or in passes of 9 samples
    (pass_bytes = 65536), since each sample's random stream is keyed by its number in the image."""
    from global_shading.bdpt.loop import BYTES_PER_SAMPLE
    scene = load("cornell-box", resolution=16)
    one = mi.load_dict({"type": "bdpt", "max_depth": -1})
    split = mi.load_dict({"type": "bdpt", "max_depth": -1, "pass_bytes": 1 << 16})
    assert (1 << 16) // BYTES_PER_SAMPLE < 16 * 16 * 4
    a, b, c = (np.array(mi.render(scene, integrator=i, spp=4, seed=3)) for i in (one, one, split))
    assert np.array_equal(a, b) and np.array_equal(a, c)


@pytest.mark.parametrize("name", ["glass", "mirror"])
def test_unbounded_spot_through_a_delta_ball_equals_ptracer_where_ptracer_sees(name):
    """The symbolic-loop kernel through delta vertices (d_VCM = 0, d_VC carried on): with max_depth −1 on
    both sides, bdpt's mean off the ball equals ptracer's within 3 SE, a 1 % bias detected (SE asserted
    ≤ 0.23 %), as the unrolled kernel's test above; 16 renders a side (8 left the SEs themselves too uncertain)."""
    scene = ball_in_a_box(DELTA_BALLS[name])
    ball = [i for i, s in enumerate(scene.shapes()) if s.class_name() == "Sphere"][0]
    off_ball = _pixels_not_seeing(scene, ball)
    bdpt = renders(scene, {"type": "bdpt", "max_depth": -1}, 32, seed_offset=2000, runs=16)
    ptracer = renders(scene, {"type": "ptracer", "max_depth": -1}, 64, seed_offset=2100, runs=16)
    assert_means_agree(region_means(bdpt, off_ball), region_means(ptracer, off_ball), f"{name} unbounded, off the ball")
