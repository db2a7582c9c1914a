"""Each metric against hand-computed values and against the library it wraps."""

import math
import pickle

import numpy as np
import pytest

from compare import metrics
from compare.metrics import shared
from local_shading.errors import InputError


def const(value, h=16, w=16):
    return np.full((h, w, 3), value, dtype=np.float32)


def srgb_by_hand(x):
    return 1.055 * x ** (1 / 2.4) - 0.055


def test_radiance_metrics_by_hand():
    r, t = const(0.5), const(0.6)
    assert metrics.mse(r, t) == pytest.approx(0.01, rel=1e-5)
    assert metrics.rmse(r, t) == pytest.approx(0.1, rel=1e-5)
    assert metrics.mae(r, t) == pytest.approx(0.1, rel=1e-5)
    assert metrics.relmse(r, t) == pytest.approx(0.01 / (0.25 + 0.01), rel=1e-5)
    assert metrics.relmse(r, t, epsilon=0.25) == pytest.approx(0.01 / 0.5, rel=1e-5)
    assert metrics.mape(r, t) == pytest.approx(0.1 / 0.51, rel=1e-5)
    assert metrics.smape(r, t) == pytest.approx(0.2 / 1.1, rel=1e-5)
    assert metrics.missing_energy(r, t) == pytest.approx(-0.2, rel=1e-5)
    assert metrics.missing_energy(r, const(0.2)) == pytest.approx(0.6, rel=1e-5)


def test_missing_energy_weighs_channels_by_luminance():
    r = const(1.0)
    t = r.copy()
    t[:, :, 1] = 0                                   # no green: lose 71.52 % of the luminance
    assert metrics.missing_energy(r, t) == pytest.approx(0.7152, rel=1e-6)


def test_psnr_by_hand():
    r, t = const(0.5), const(0.6)
    err = (srgb_by_hand(0.6) - srgb_by_hand(0.5)) ** 2
    assert metrics.psnr(r, t) == pytest.approx(10 * math.log10(1 / err), rel=1e-5)


def test_mask_restricts_every_metric_to_the_region():
    r, t = const(0.5), const(0.5)
    t[:8] = 0.6
    top = np.zeros((16, 16), bool)
    top[:8] = True
    assert metrics.mse(r, t, mask=top) == pytest.approx(0.01, rel=1e-5)
    assert metrics.mse(r, t, mask=~top) == 0.0
    assert metrics.mse(r, t) == pytest.approx(0.005, rel=1e-5)
    assert metrics.missing_energy(r, t, mask=top) == pytest.approx(-0.2, rel=1e-5)


def test_an_image_against_itself():
    rng = np.random.default_rng(3)
    img = rng.random((32, 32, 3)).astype(np.float32)
    values = metrics.compute(img, img, "all")
    for name in ("mse", "rmse", "mae", "relmse", "mape", "smape", "flip", "flip_ldr",
                 "delta_e2000", "missing_energy"):
        assert values[name] == pytest.approx(0.0, abs=1e-7), name
    assert values["psnr"] == math.inf
    assert values["ssim"] == pytest.approx(1.0, abs=1e-7)


def test_ssim_and_flip_match_their_libraries():
    import flip_evaluator
    from skimage.metrics import structural_similarity
    from compare.image.io import srgb
    rng = np.random.default_rng(4)
    r = rng.random((40, 48, 3)).astype(np.float32)
    t = np.clip(r + rng.normal(0, 0.05, r.shape), 0, None).astype(np.float32)
    expected_ssim = structural_similarity(srgb(r), srgb(t), channel_axis=-1, data_range=1.0)
    assert metrics.ssim(r, t) == pytest.approx(expected_ssim, rel=1e-6)
    _, expected_flip, _ = flip_evaluator.evaluate(r, t, "HDR")
    assert metrics.flip(r, t) == pytest.approx(expected_flip, rel=1e-5)
    _, expected_ldr, _ = flip_evaluator.evaluate(srgb(r), srgb(t), "LDR")
    assert metrics.flip_ldr(r, t) == pytest.approx(expected_ldr, rel=1e-5)


def test_delta_e2000_white_against_black_is_100():
    # CIEDE2000 with only a lightness difference ΔL* = 100 around L̄ = 50: S_L = 1, ΔE00 = 100
    assert metrics.delta_e2000(const(1.0), const(0.0)) == pytest.approx(100.0, abs=1e-3)


def test_flip_survives_degenerate_references():
    mostly_black = const(0.0, 32, 32)
    mostly_black[:4, :4] = 1.0                      # median luminance 0
    value = metrics.flip(mostly_black, mostly_black * 0.5)
    assert 0.0 < value < 1.0
    huge_range = const(1e-30, 32, 32)
    huge_range[0, 0] = 1e30                          # FLIP alone would ask for ~200 exposures
    assert 0.0 <= metrics.flip(huge_range, huge_range * 0.5) <= 1.0


def test_a_black_reference_leaves_flip_and_missing_energy_undefined_and_the_rest_reported():
    black = const(0.0)
    values = metrics.compute(black, const(0.1), "all")
    for name in ("flip", "missing_energy"):
        assert isinstance(values[name], metrics.Undefined) and math.isnan(values[name]), name
        assert "reference is black" in values[name].reason
    assert values["mse"] == pytest.approx(0.01, rel=1e-5)
    # missing_reflected has no value without its emitter mask, black reference or not
    assert "no first-hit emitter mask" in values["missing_reflected"].reason
    assert all(not math.isnan(v) for k, v in values.items() if k not in ("flip", "missing_energy", "missing_reflected"))
    with pytest.raises(InputError, match="black"):
        metrics.flip_map(black, const(0.1))          # no map exists to draw
    assert pickle.loads(pickle.dumps(values["flip"])).reason == values["flip"].reason


def test_flip_exposures_are_flips_own_choice_taken_from_the_reference_alone():
    import flip_evaluator
    rng = np.random.default_rng(5)
    for h, w in ((17, 23), (32, 32), (40, 9)):       # odd and even pixel counts: FLIP's upper median
        r = (rng.random((h, w, 3)) ** 3 * rng.uniform(0.5, 50)).astype(np.float32)
        _, _, own = flip_evaluator.evaluate(r, r * 0.7, "HDR", applyMagma=False)
        ours = metrics.flip_exposures(r)
        assert ours.start == pytest.approx(own["startExposure"], abs=1e-5)
        assert ours.stop == pytest.approx(own["stopExposure"], abs=1e-5)
        assert ours.count == own["numExposures"]
        # every test of one reference gets the same exposures; passing them changes nothing
        for t in (r * 0.7, np.clip(r + rng.normal(0, 0.1, r.shape), 0, None).astype(np.float32)):
            assert metrics.flip(r, t, exposures=ours) == metrics.flip(r, t)
    for bad in ((0.0, 1.0, 0), (0.0, 1.0, 1000), (math.nan, 1.0, 3), (1.0, 2.0)):
        with pytest.raises(InputError, match="FLIP exposures"):
            metrics.flip(r, r, exposures=bad)         # FLIP itself might exit() on these


@pytest.mark.parametrize("make, message", [
    (lambda: (const(0.5, 16, 16), const(0.5, 16, 8)), "sizes differ"),
    (lambda: (const(0.5), np.where(np.arange(16 * 16 * 3).reshape(16, 16, 3) == 40, np.nan,
                                   0.5).astype(np.float32)), "1 pixel.*NaN"),
    (lambda: (const(-0.5), const(0.5)), "negative"),
])
def test_bad_pairs_are_refused(make, message):
    r, t = make()
    with pytest.raises(InputError, match=message):
        metrics.compute(r, t, ["mse"])


def test_unknown_metric_names_the_valid_ones():
    with pytest.raises(InputError, match="unknown metric nope.*valid: mse"):
        metrics.parse_names("mse,nope")


def test_compute_can_hand_back_the_flip_map_it_drew():
    rng = np.random.default_rng(9)
    r = rng.random((24, 24, 3)).astype(np.float32)
    t = (r * 0.8).astype(np.float32)
    values, maps = metrics.compute(r, t, ["mse", "flip"], return_maps=True)
    assert values["flip"] == pytest.approx(metrics.flip(r, t), rel=1e-6)
    assert np.array_equal(maps["flip"], metrics.flip_map(r, t))
    value, drawn = metrics.flip(r, t, return_map=True)
    assert value == values["flip"] and np.array_equal(drawn, maps["flip"])


def test_options_reach_only_the_metrics_whose_signature_names_them():
    r, t = const(0.5), const(0.6)
    values = metrics.compute(r, t, ["mse", "relmse", "mape"], epsilon=0.25)
    assert values["relmse"] == pytest.approx(0.01 / 0.5, rel=1e-5)
    assert values["mape"] == pytest.approx(0.1 / 0.75, rel=1e-5)
    assert values["mse"] == pytest.approx(0.01, rel=1e-5)
    assert [m for m in metrics.METRICS.values() if "epsilon" in m.options()] == \
        [metrics.METRICS["relmse"], metrics.METRICS["mape"]]
    with pytest.raises(InputError, match="unknown metric option epsilom"):
        metrics.compute(r, t, ["mse"], epsilom=0.1)
    for bad in (0.0, -1.0, math.inf, math.nan, "x"):
        with pytest.raises(InputError, match="epsilon"):
            metrics.compute(r, t, ["relmse"], epsilon=bad)
        with pytest.raises(InputError, match="epsilon"):
            metrics.relmse(r, t, epsilon=bad)


def test_every_metric_states_its_unit_once_in_its_docstring():
    for metric in metrics.METRICS.values():
        unit = metric.unit or "unitless"
        assert unit in metric.function.__doc__.split("Returns")[1].split("References")[0], metric.name
        assert "{unit}" not in metric.function.__doc__
        for section in ("Parameters", "Returns", "References", "Examples"):
            assert f"{section}\n    ---" in metric.function.__doc__, (metric.name, section)


def test_empty_images_are_refused():
    empty = np.zeros((0, 0, 3), dtype=np.float32)
    with pytest.raises(InputError, match="empty"):
        metrics.compute(empty, empty, ["mse"])


# -- the fast paths against the libraries they stand in for ------------------------------

def _noisy_pair(seed, h=48, w=40):
    """A reference with black, saturated, over-bright (> 1, clipped for display) and grey
    pixels, and a noisy test of it: every branch of the sRGB and CIEDE2000 formulas."""
    rng = np.random.default_rng(seed)
    r = (rng.random((h, w, 3)) ** 3 * 1.5).astype(np.float32)
    r[:4] = 0.0                                       # black: L* = 0, C' = 0
    r[4:8] = rng.random((4, w, 1)).astype(np.float32)  # grey: a* = b* = 0
    r[8:10, :, 1:] = 0.0                              # saturated reds
    r[10:12] = 1e-4                                   # the linear segment of sRGB and of L*
    t = np.clip(r + rng.normal(0, 0.05, r.shape), 0, None).astype(np.float32)
    t[:2] = 0.0                                       # black against black
    return r, t


def test_display_srgb_is_the_viewers_srgb_to_float32_noise():
    from compare.image.io import srgb
    for seed in (1, 2):
        r, _ = _noisy_pair(seed)
        ramp = np.linspace(0, 1.2, 3 * 1000, dtype=np.float32).reshape(1, 1000, 3)
        for image in (r, ramp):
            np.testing.assert_allclose(metrics.display_srgb(image), srgb(image), rtol=0, atol=3e-7)


def test_delta_e2000_is_colour_sciences_cie2000():
    import colour
    for seed in (11, 12):
        r, t = _noisy_pair(seed)

        def lab(img):
            return colour.XYZ_to_Lab(colour.RGB_to_XYZ(np.clip(img.astype(np.float64), 0, 1), "sRGB"))

        expected = colour.delta_E(lab(r), lab(t), method="CIE 2000")
        np.testing.assert_allclose(metrics.delta_e2000_map(r, t), expected, rtol=0, atol=1e-9)
        assert metrics.delta_e2000(r, t) == pytest.approx(float(np.mean(expected)), rel=1e-12)


def test_ciede2000_on_sharmas_test_pairs_and_random_lab():
    """Sharma, Wu and Dalal's (2005) published ΔE00 of pairs chosen to exercise every
    branch (hue wrap-around, achromatic pairs), and 200 000 random L*a*b* pairs against
    colour-science."""
    import colour
    from compare.metrics import ciede2000
    # (L1, a1, b1, L2, a2, b2, ΔE00): pairs 1, 7, 8, 13, 17, 18, 20, 25, 31, 34 of their table 1
    sharma = np.array([
        (50.0000, 2.6772, -79.7751, 50.0000, 0.0000, -82.7485, 2.0425),
        (50.0000, 0.0000, 0.0000, 50.0000, -1.0000, 2.0000, 2.3669),
        (50.0000, -1.0000, 2.0000, 50.0000, 0.0000, 0.0000, 2.3669),
        (50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0011, 7.2195),
        (50.0000, 2.5000, 0.0000, 73.0000, 25.0000, -18.0000, 27.1492),
        (50.0000, 2.5000, 0.0000, 50.0000, 3.1736, 0.5854, 1.0000),
        (50.0000, 2.5000, 0.0000, 50.0000, 3.2972, 0.0000, 1.0000),
        (60.2574, -34.0099, 36.2677, 60.4626, -34.1751, 39.4387, 1.2644),
        (22.7233, 20.0904, -46.6940, 23.0331, 14.9730, -42.5619, 2.0373),
        (2.0776, 0.0795, -1.1350, 0.9033, -0.0636, -0.5514, 0.9082),
    ])
    ours = ciede2000.delta_e2000(sharma[:, :3].T, sharma[:, 3:6].T)
    np.testing.assert_allclose(ours, sharma[:, 6], rtol=0, atol=5e-5)  # the table's 4 decimals
    rng = np.random.default_rng(13)
    n = 200_000
    lab_1 = np.stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, n), rng.uniform(-128, 128, n)])
    lab_2 = np.stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, n), rng.uniform(-128, 128, n)])
    lab_2[:, : n // 4] = lab_1[:, : n // 4] + rng.normal(0, 1, (3, n // 4))   # near pairs too
    expected = colour.delta_E(lab_1.T, lab_2.T, method="CIE 2000")
    np.testing.assert_allclose(ciede2000.delta_e2000(lab_1, lab_2), expected, rtol=0, atol=1e-9)


def test_ciede2000s_colour_constants_are_colour_sciences():
    """The sRGB -> XYZ matrix and D65's XYZ written in ciede2000.py equal colour-science's, bit for bit."""
    import colour
    from compare.metrics import ciede2000
    matrix, white = ciede2000._srgb_to_lab_constants()
    expected = np.asarray(colour.RGB_to_XYZ(np.eye(3), "sRGB"), dtype=np.float64).T
    d65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    assert matrix.tolist() == expected.tolist()
    assert white.tolist() == np.asarray(colour.xyY_to_XYZ(colour.xy_to_xyY(d65)), dtype=np.float64).tolist()


def test_flips_exposure_constant_is_flips_own():
    """FLIP_EXPOSURE_CONSTANT == FLIP's startExposure on a grey image of Y = 0.5, plus log2 0.5 (bit for bit)."""
    import importlib
    import flip_evaluator      # heavy: the reference the constant is read off
    flip = importlib.import_module("compare.metrics.flip")     # the module (compare.metrics.flip is the function)
    grey = np.full((8, 8, 3), 0.5, dtype=np.float32)
    _, _, params = flip_evaluator.evaluate(grey, grey, "HDR", applyMagma=False)
    assert flip.FLIP_EXPOSURE_CONSTANT == params["startExposure"] + math.log2(0.5)


def test_compute_shares_derived_images_and_gives_each_metrics_own_value():
    r, t = _noisy_pair(21)
    names = ["psnr", "ssim", "flip_ldr", "delta_e2000", "mse"]
    together = metrics.compute(r, t, names)
    for name in names:
        assert together[name] == metrics.METRICS[name].function(r, t), name
    mask = np.zeros(r.shape[:2], bool)
    mask[10:30] = True
    for name, value in metrics.compute(r, t, names, mask=mask).items():
        assert value == metrics.METRICS[name].function(r, t, mask=mask), name
    assert shared._SHARED.get() is None                     # nothing kept after compute()


def test_a_sharing_scope_derives_each_images_srgb_and_lab_once_across_computes(monkeypatch):
    """A reference, its two halves and two tests, measured as a comparison does (each test against
    the reference and both halves): inside metrics.sharing() each of the five images is encoded
    and converted to L*a*b* once, and every value is the metric's own, computed alone."""
    from compare.studies import analysis
    from compare.metrics import ciede2000
    r, t1 = _noisy_pair(31)
    _, t2 = _noisy_pair(32)
    half_a, half_b = np.clip(r * 0.9, 0, None), np.clip(r * 1.1, 0, None)
    calls = {"srgb": 0, "lab": 0}
    srgb, lab = shared.display_srgb, ciede2000.lab_planes

    def counted(kind, function):
        def wrapper(image):
            calls[kind] += 1
            return function(image)
        return wrapper
    monkeypatch.setattr(shared, "display_srgb", counted("srgb", srgb))
    monkeypatch.setattr(ciede2000, "lab_planes", counted("lab", lab))
    names = ["psnr", "ssim", "delta_e2000", "mse"]
    with metrics.sharing():
        together = {id(t): (metrics.compute(r, t, names), analysis.plus_minus(t, half_a, half_b, names, 0.01))
                    for t in (t1, t2)}
    assert calls == {"srgb": 5, "lab": 5} and shared._SHARED.get() is None
    monkeypatch.setattr(shared, "display_srgb", srgb)
    monkeypatch.setattr(ciede2000, "lab_planes", lab)
    for t in (t1, t2):
        values, spread = together[id(t)]
        for name in names:
            f = metrics.METRICS[name].function
            assert values[name] == f(r, t), name
            assert spread[name] == abs(f(half_a, t) - f(half_b, t)) / 2.0, name


def test_psnr_and_ssim_on_float32_srgb_equal_the_float64_encodings_to_a_millionth():
    """The display metrics now encode in float32 (display_srgb); on colour-science's float64
    encoding (compare.image.io.srgb, what they used before) they give the same values."""
    from skimage.metrics import structural_similarity
    from compare.image.io import srgb
    r, t = _noisy_pair(31, 64, 64)
    mse_display = float(np.mean((srgb(t).astype(np.float64) - srgb(r)) ** 2))
    assert metrics.psnr(r, t) == pytest.approx(10 * math.log10(1 / mse_display), rel=1e-6)
    expected = structural_similarity(srgb(r), srgb(t), channel_axis=-1, data_range=1.0)
    assert metrics.ssim(r, t) == pytest.approx(expected, abs=1e-6)
    _, full = structural_similarity(srgb(r), srgb(t), channel_axis=-1, data_range=1.0, full=True)
    np.testing.assert_allclose(metrics.ssim_map(r, t), full.mean(axis=2), rtol=0, atol=1e-5)
