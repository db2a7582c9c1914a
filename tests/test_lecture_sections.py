"""The lecture's sections: one dry-run mechanism, the row of finishes (§4), the wavelength figures (§1) and
Blinn against Phong measured on the plugin (§5), each caption checked against the numbers of the image it
describes (draft size)."""

import ast
from pathlib import Path

import numpy as np
import pytest

import mitsuba_scenes
from compare import lecture
from compare.image.io import read_exr
from compare.image.pixels import luminance
from compare.lecture import diagrams, phong_terms, quality, reflectance
from compare.lecture.context import Context
from local_shading.errors import InputError
from lecture_pages import claim_of, figure_of, write_draft

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ["light-meets-matter", "reflectance", "phong"]
# sections still testing ctx.dry themselves: being rewritten by another engineer (radiosity, issue 23)
DRY_ALLOWED = {"context.py", "radiosity_method.py", "patch_mesh.py"}


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    return write_draft(tmp_path_factory, store, "sections", SECTIONS)


def test_no_section_tests_the_dry_pass_itself():
    """Every section goes through Context.measured; only the context (and the sections named) read ctx.dry."""
    found = []
    for path in sorted((ROOT / "compare" / "lecture").glob("*.py")):
        if path.name in DRY_ALLOWED:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr == "dry":
                found.append(f"{path.name}:{node.lineno}")
    assert not found, "sections reading ctx.dry (use ctx.measured): " + ", ".join(found)


def test_measured_runs_only_on_the_real_pass(tmp_path, store):
    calls = []
    dry = Context(tmp_path, quality.get("draft"), store, dry=True)
    assert dry.measured(lambda: calls.append(1) or 5, dry=-1) == -1 and calls == []
    real = Context(tmp_path, quality.get("draft"), store)
    assert real.measured(lambda: calls.append(1) or 5, dry=-1) == 5 and calls == [1]


@pytest.mark.parametrize("section", ["light-meets-matter", "global-vs-local", "ray-casting", "reflectance", "phong",
                                     "light-sources", "global-illumination", "transport", "path-by-path"])
def test_the_dry_pass_plans_every_section_without_an_error(tmp_path, store, section):
    """The build swallows a planning error (best effort), so a section that breaks only on black images
    would lose its progress-bar plan silently: the dry pass of each section runs through."""
    ctx = Context(tmp_path, quality.get("draft"), store, dry=True)
    ctx.section = section
    built = lecture.module(section).build(ctx)
    assert ctx.planned and built.figures
    assert not any(tmp_path.iterdir())        # the dry pass writes nothing


def test_the_apple_scenes_finish_is_a_choice_and_its_default_is_the_apple():
    default = mitsuba_scenes.build("apple")["apple"]["bsdf"]
    assert default["specular_reflectance"]["value"] == [0.05] * 3            # the apple as before
    assert mitsuba_scenes.build("apple", finish="mirror")["apple"]["bsdf"]["type"] == "conductor"
    glossy = mitsuba_scenes.build("apple", finish="glossy")["apple"]["bsdf"]
    kd, ks = glossy["diffuse_reflectance"]["value"], glossy["specular_reflectance"]["value"]
    assert max(a + b for a, b in zip(kd, ks)) <= 1.0                        # k_d + k_s ≤ 1: energy conserving
    with pytest.raises(InputError, match="finish"):
        mitsuba_scenes.build("apple", finish="banana")


def test_mirror_diffuse_and_glossy_side_by_side_are_what_the_caption_says(written, store):
    out, page, sections = written
    s = sections["reflectance"]
    fig = figure_of(s, "finishes")
    assert [p["label"].split(" ")[0] for p in fig["panels"]] == list(reflectance.FINISHES)
    images = {f: read_exr(out / p["src"].replace(".png", ".exr")) for f, p in zip(reflectance.FINISHES, fig["panels"])}
    assert len({i.shape for i in images.values()}) == 1                     # one row: the same view three times
    ctx = Context(out, quality.get("draft"), store)
    p, n = ctx.positions("apple")
    v = {f: reflectance.finish_numbers(i, p, n) for f, i in images.items()}
    for f in reflectance.FINISHES:                                          # the numbers stored are the images'
        assert v[f] == pytest.approx(s["values"]["finishes"][f], rel=1e-9)
    # the mirror shows the lamp itself: its brightest pixel is the lamp's radiance (30 / 1.44) times
    # silver's reflectance (above 0.85 in the visible), which no diffuse or glossy ball reaches
    lamp = 30 / 1.44
    assert 0.85 * lamp < v["mirror"]["peak"] <= 1.001 * lamp
    assert v["diffuse"]["peak"] < v["glossy"]["peak"] < v["mirror"]["peak"]
    caption = fig["caption"]
    assert f"correlation {v['diffuse']['cos correlation']:.2f}" in caption
    assert f"{v['glossy']['peak'] / v['diffuse']['peak']:.1f}× the diffuse ball's peak" in caption
    assert f"{v['mirror']['peak'] / v['glossy']['peak']:.1f}× the glossy peak" in caption
    assert f"{v['glossy']['highlight angle']:.0f}° off" in caption and caption in page
    assert claim_of(s, "Diffuse follows the lamp's angle")["holds"]


def test_the_spectra_caption_is_the_plotted_spectras(written):
    """Recomputed with colour-science directly from the datasets the plot draws."""
    import colour
    out, page, sections = written
    s = sections["light-meets-matter"]
    fig = figure_of(s, "spectra")
    assert (out / fig["plot"]).is_file() and (out / fig["plot"]).with_suffix(".svg").is_file()
    apple = colour.quality.datasets.SDS_TCS["CIE 1995"]["TCS09"]
    line = colour.sd_gaussian(589.3, 5.0, colour.SpectralShape(360, 830, 1), method="FWHM")
    share = line.values[np.abs(line.wavelengths - 589.3) <= 5].sum() / line.values.sum()
    at_line, in_red = float(apple[589.3]), float(apple[650.0])
    assert f"{100 * share:.0f} % of its power" in fig["caption"]
    assert f"reflects {at_line:.2f} of the light" in fig["caption"]
    assert f"in the red: {in_red:.2f}" in fig["caption"] and in_red > 5 * at_line
    # one wavelength, one colour: the apple and a white under the line share their chromaticity
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    white = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["white 9.5 (.05 D)"]
    xy = [colour.XYZ_to_xy(colour.sd_to_XYZ(r.copy().align(line.shape), cmfs, line, method="Integration"))
          for r in (apple, white)]
    claim = claim_of(s, "One wavelength has one colour")
    assert claim["holds"] and claim["values"]["Δxy to white"] == pytest.approx(np.linalg.norm(xy[0] - xy[1]), abs=1e-3)


def _ball_xy(image, mask):
    import colour
    return colour.XYZ_to_xy(colour.RGB_to_XYZ(image[mask].astype(np.float64).mean(axis=0), "sRGB"))


def test_rgb_beside_spectral_under_sodium_light_measures_the_chromaticity_the_caption_states(written):
    from compare.studies import spectral
    out, page, sections = written
    s = sections["light-meets-matter"]
    fig = figure_of(s, "rgb-vs-spectral")
    rgb_panel, spectral_panel = fig["panels"]
    assert rgb_panel["label"].startswith("RGB") and spectral_panel["label"].startswith("spectral")
    rgb, spec = (read_exr(out / p["src"].replace(".png", ".exr")) for p in (rgb_panel, spectral_panel))
    h, w = rgb.shape[:2]
    masks = spectral.ball_masks(illuminant="LPS", resolution=f"{w}x{h}")
    (a, white_a), (b, white_b) = ((_ball_xy(i, masks["red"]), _ball_xy(i, masks["white"])) for i in (rgb, spec))
    v = s["values"]["rgb_vs_spectral"]
    assert v["Δxy"] == pytest.approx(float(np.linalg.norm(a - b)), rel=1e-6)
    assert v["Δxy white"] == pytest.approx(float(np.linalg.norm(white_a - white_b)), rel=1e-6)
    assert f"Δxy = {v['Δxy']:.3f}" in fig["caption"] and f"ΔE2000 = {v['ΔE2000']:.0f}" in fig["caption"]
    assert f"agrees within Δxy = {v['Δxy white']:.3f}" in fig["caption"]
    # physics: one wavelength has one colour, so in the spectral render the apple has the white ball's
    # chromaticity (the lamp's, as sRGB shows it); in RGB it stays far from it and redder (larger x)
    assert np.linalg.norm(b - white_b) < 0.01
    assert np.linalg.norm(a - white_a) > 0.05 and a[0] > white_a[0]
    assert claim_of(s, "Under the sodium lamp the RGB render")["holds"]
    assert v["ΔE2000"] > 3 * v["ΔE2000 noise"]
    # the grey ball's luminance is not what differs: both renders agree on it within a factor of 2
    y_rgb, y_spec = (luminance(i)[masks["grey"]].mean() for i in (rgb, spec))
    assert 0.5 < y_rgb / y_spec < 2.0
    # the sodium lamp's spectral render at LINE_SPP × the others' spp (its line is hit by few wavelengths)
    from compare.lecture import wavelength
    base = quality.get("draft").spp * wavelength.SPECTRAL_SPP
    assert spectral_panel["detail"].startswith(f"{base * wavelength.LINE_SPP['LPS']} spp")
    assert rgb_panel["detail"].startswith(f"{base} spp")
    assert f"rendered at {base * wavelength.LINE_SPP['LPS']} spp" in fig["caption"]


@pytest.mark.parametrize("angle", [20.0, 80.0])
def test_the_phong_plugins_lobes_are_the_formulas_the_blinn_fit_uses(angle):
    """The plugin that renders the page evaluates the lecture's cos α = max(R·E, 0) and max(N·H, 0): the
    matched exponent fitted on its eval is the one fitted on the formulas (and 4n only near the normal)."""
    eyes, weight, light = diagrams.hemisphere(angle, count=61)
    phong, blinn = phong_terms.plugin_lobe_cosines(eyes, light)
    r = np.array([-light[0], 0.0, light[2]])                                 # R = 2N(N·L) − L, N = z
    h = (eyes + light) / np.linalg.norm(eyes + light, axis=-1, keepdims=True)
    assert np.allclose(phong, np.maximum(eyes @ r, 0), atol=1e-6)
    assert np.allclose(blinn, np.maximum(h[..., 2], 0), atol=1e-6)
    assert phong_terms.plugin_blinn_fit(angle, 16.0) == pytest.approx(diagrams.lobe_fit(angle, 16.0), rel=0.02)


def test_the_blinn_caption_states_the_plugins_matched_exponents(written):
    _, page, sections = written
    s = sections["phong"]
    plugin = s["values"]["blinn_ratio_plugin"]
    caption = figure_of(s, "blinn-grazing")["caption"]
    assert f"{plugin['20.0']:.1f} n and {plugin['80.0']:.1f} n" in caption and caption in page
    assert 3 <= plugin["20.0"] <= 5 and plugin["80.0"] < 0.9 * plugin["20.0"]        # 4n near N, not grazing
    assert claim_of(s, "Near the normal Blinn-Phong matches Phong")["holds"]
