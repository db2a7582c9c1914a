"""Spectral rendering: our plugins in Mitsuba's spectral variant against colour-science, RGB against
spectral, the why-red figures. Renders in other variants run in child processes
(tests/spectral_child.py; the test session itself stays in llvm_ad_rgb)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import colour
import numpy as np
import pytest

import mitsuba_scenes
from compare.studies import spectral
from local_shading.errors import InputError
from mitsuba_scenes import spectra

HERE = Path(__file__).resolve().parent
XY_TOLERANCE = 2e-3
# Mean over many pixels: a bias-free estimate lies within 4.5 standard errors (two-sided
# p ≈ 7e-6 per comparison, a few dozen comparisons here).
Z = 4.5


def child(script_args, env=None, timeout=600):
    out = subprocess.run([sys.executable, str(HERE / "spectral_child.py"), *script_args], cwd=HERE.parent,
                         capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=timeout)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def measured():
    return child(["128"])


def xy_of(srgb_mean):
    return colour.XYZ_to_xy(colour.RGB_to_XYZ(np.asarray(srgb_mean), "sRGB"))


@pytest.mark.parametrize("pair", ["apple/A", "green/FL11", "purplish-blue/D65"])
def test_local_in_the_spectral_variant_has_colour_sciences_chromaticity(measured, pair):
    assert measured["spectral_variant"] == "llvm_ad_spectral"
    surface, illuminant = pair.split("/")
    expected = spectra.chromaticity(spectra.reflectance(surface), spectra.illuminant(illuminant))
    mean, _ = measured["chromaticity"][pair]
    assert np.abs(xy_of(mean) - expected).max() < XY_TOLERANCE, (xy_of(mean), expected)


def test_rgb_and_spectral_agree_for_neutral_patches_and_under_d65(measured):
    """Grey patches under the equal-energy lamp E and D65, and the apple under D65: RGB's one
    triple per spectrum is then (nearly) exact. Stated tolerance: 1 % of the value + Z standard
    errors of the spectral mean, per channel; and ΔE2000 < 0.5 of the mean colours."""
    for case, both in measured["agreement"].items():
        rgb, (spec, se) = np.array(both["rgb"][0]), (np.array(v) for v in both["spectral"])
        assert np.all(np.abs(rgb - spec) <= 0.01 * spec + Z * se), (case, rgb, spec)
        lab = [colour.XYZ_to_Lab(colour.RGB_to_XYZ(v, "sRGB")) for v in (rgb / 0.35, spec / 0.35)]
        assert colour.delta_E(*lab, method="CIE 2000") < 0.5, case


@pytest.mark.parametrize("light", ["directional", "cosine_spot"])
def test_lit_plane_closed_forms_hold_in_the_spectral_variant(measured, light):
    case = measured["planes"][light]
    (mean, se), expected = case["measured"], case["expected"]
    assert np.all(np.abs(np.array(mean) - expected) <= Z * np.array(se) + 1e-4 * expected), (light, mean, expected)


def test_variant_switches_inside_one_process_keep_the_plugins_working(measured):
    """use_variant and a plain mi.set_variant: phong, cosine_spot and local load and render after each."""
    first = measured["agreement"]["neutral-5/E"]["rgb"][0]
    assert np.allclose(measured["back_to_rgb"], first, rtol=1e-5)
    assert np.allclose(measured["scalar_rgb_phong"], first, rtol=1e-4)
    assert measured["variant_after_gap"] == measured["start_variant"]


def test_rgb_vs_spectral_gap_is_noise_under_d65_and_large_under_a_fluorescent_lamp(measured):
    d65, fl2 = measured["gap"]["D65"], measured["gap"]["FL2"]
    assert d65["balls"]["red"] < 1.0                  # measured 0.15 (the spectral noise: 0.3)
    assert fl2["balls"]["red"] > 3.0                  # measured 4.8
    assert fl2["balls"]["red"] > 5 * fl2["noise"]["red"]


PLUGIN_SUBSET = ("test_eval_equals_the_closed_form or test_back_facing_directions_are_black or "
                 "test_sample_weight_is_eval_over_pdf or test_normalized_model_is_reciprocal or "
                 "test_kd_only_phong_renders_like_mitsuba_diffuse or test_cosine_spot_cutoff or "
                 "test_multiple_lights_sum_linearly or uniform_sky or test_depth_aov or test_aovs_split or "
                 "equals_mitsuba_direct_and_path_depth_2 and (point or cosine_spot)")


def test_plugin_closed_form_tests_pass_in_the_spectral_variant():
    """A representative subset of test_phong/test_local, run unchanged with LIGHTGAP_VARIANT=llvm_ad_spectral
    (their per-pixel rtol=1e-4 plane tests are replaced by the mean tests above: spectral pixels carry
    wavelength noise)."""
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "tests/test_phong.py", "tests/test_local.py", "-k", PLUGIN_SUBSET],
                         cwd=HERE.parent, capture_output=True, text=True, timeout=900,
                         env={**os.environ, "LIGHTGAP_VARIANT": "llvm_ad_spectral"})
    summary = out.stdout.strip().splitlines()[-1]
    assert out.returncode == 0, out.stdout[-3000:]
    assert "failed" not in summary and "skipped" not in summary and "error" not in summary, summary
    assert int(summary.split(" passed")[0].split()[-1]) >= 15, summary


def test_the_apple_is_not_red_under_low_pressure_sodium():
    rows = {r["illuminant"]: r for r in spectral.surface_under("apple", ["D65", "A", "FL11", "LPS"])}
    for name in ("D65", "A", "FL11"):
        assert rows[name]["chroma"] > 40 and rows[name]["a"] > 30      # red: strong +a*
    assert rows["LPS"]["chroma"] < 2.0                                  # grey next to the white ball
    assert np.allclose(rows["LPS"]["xy"], rows["LPS"]["white_xy"], atol=3e-3)


def test_metamers_match_under_d65_and_differ_under_a():
    rows = {r["illuminant"]: r["delta_e"] for r in spectral.metamerism("apple", ["D65", "A"])}
    assert rows["D65"] < 0.1
    assert rows["A"] > 2.0
    twin, original = spectra.metamer("apple"), spectra.reflectance("apple")
    assert not np.allclose(twin.values, original.values, atol=0.02)    # really another spectrum


def test_spectra_come_aligned_to_mitsubas_range():
    for sd in (spectra.illuminant("HP1"), spectra.illuminant("LPS"), spectra.reflectance("red")):
        assert sd.wavelengths[0] == 360 and sd.wavelengths[-1] == 830 and np.all(sd.values >= 0)
    ybar = spectra.cmfs().values[:, 1]
    assert np.sum(spectra.illuminant("FL11").values * ybar) / np.sum(ybar) == pytest.approx(1.0)
    # the sodium line sits at 589 nm
    lps = spectra.illuminant("LPS")
    assert abs(lps.wavelengths[np.argmax(lps.values)] - 589.3) < 1.0


def test_why_red_scene_and_bad_names():
    scene = mitsuba_scenes.build("why-red", illuminant="HP1", surface="red", metamer=True)
    assert {"white", "red", "grey", "metamer", "light"} <= set(scene)
    with pytest.raises(InputError, match="illuminant"):
        mitsuba_scenes.build("why-red", illuminant="D93")
    with pytest.raises(InputError, match="surface"):
        mitsuba_scenes.build("why-red", surface="mauve")
