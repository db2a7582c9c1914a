"""The HTML report: every section of the lecture in order, every file it references exists, the numbers
are the comparison's own, and every caption claim is the one its numbers support."""

import html
import json
import math
from html.parser import HTMLParser

import numpy as np
import pytest

from compare import lecture
from compare.cli import main
from compare.image.io import read_exr
from compare.lecture import quality, report

SCENES = ["cornell-box"]


class Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.links, self.sections, self.cells, self.text = [], [], [], [], []
        self._in_td = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img" and "src" in attrs:
            self.images.append(attrs["src"])
            self.images += json.loads(attrs.get("data-srcs", "[]"))
        if tag in ("a", "link") and "href" in attrs:
            self.links.append(attrs["href"])
        if tag == "script" and "src" in attrs:
            self.links.append(attrs["src"])
        if tag == "section":
            self.sections.append(attrs.get("id"))
        self._in_td = tag == "td"

    def handle_data(self, data):
        self.text.append(data)
        if self._in_td and data.strip():
            self.cells.append(data.strip())


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("report")
    path = report.write(SCENES, out, quality="draft", store=store)
    page = Collector()
    page.feed(path.read_text())
    return out, path, page, json.loads((out / "sections.json").read_text())


def test_every_lecture_section_in_the_lectures_order(written):
    _, path, page, _ = written
    assert page.sections == list(lecture.SECTIONS) + ["scenes"]
    text = path.read_text()
    assert "The path-traced references of the sections and their own noise" in text
    assert "local misses" in text and "faster" in text                        # the headline


def test_every_referenced_file_exists_and_nothing_comes_from_the_network(written):
    out, _, page, _ = written
    assert len(page.images) > 60
    for ref in page.images + page.links:
        if ref.startswith("#"):
            continue
        assert not ref.startswith(("http:", "https:", "//", "/")), ref
        assert (out / ref).is_file(), ref
    text = (out / "index.html").read_text()
    assert "cdn" not in text.lower() and "mathjax" not in text.lower()


def test_formulas_are_inline_svg(written):
    _, path, _, _ = written
    text = path.read_text()
    assert text.count("<svg") >= 20          # one per formula (and the exposure filter)
    assert "&lt;svg" not in text              # not escaped into text


def test_nothing_is_escaped_twice(written):
    _, path, _, _ = written
    text = path.read_text()
    assert "&amp;amp;" not in text and "&amp;lt;" not in text and "&amp;#" not in text
    assert "−" in text                        # a unicode minus from a caption, as itself


def test_scene_numbers_are_the_comparisons(written, store):
    out, path, page, _ = written
    saved = json.loads((out / "scenes" / "cornell-box" / "metrics.json").read_text())
    local = saved["rows"][0]
    assert f"{local['mse']:.4g}" in page.cells
    # the headline leads with the light surfaces reflect, then all of it (the lamp's pixels counted)
    text = html.unescape(path.read_text())
    assert (f"misses {100 * local['missing_reflected']:.0f} % of the light that surfaces reflect "
            f"({100 * local['missing_energy']:.0f} % of all the light") in text
    assert f"{local['missing_reflected']:.4g}" in page.cells
    assert "the lamp alone: " in text                      # the bounce ladder's first rung, on the report
    # and compare run again in Python on the page's converged reference gives the same values (same store)
    from compare import comparison
    from compare.lecture.context import scene_reference
    q = quality.get("draft")
    res = "x".join(map(str, q.resolution("cornell-box")))
    given, done = scene_reference("cornell-box", store, res, ["local"], q.spp, q.ref_spp, q.ref_cap)
    assert saved["reference"]["spp"] == done.spp
    again = comparison.run("cornell-box", ["local"], spp=q.spp, ref_spp=q.ref_spp, resolution=res, store=store,
                           given_reference=given)
    assert again.rows[0].values["mse"] == pytest.approx(local["mse"], rel=1e-12)


def test_each_claim_shows_the_sentence_its_numbers_support(written):
    _, path, _, data = written
    text = path.read_text()
    import html
    claims = [c for s in data["sections"] for c in s["claims"]]
    assert len(claims) >= 25
    for c in claims:
        expected = c["text"] if c["holds"] else (c["otherwise"] or "Not seen at this quality")
        assert c["sentence"].startswith(expected[:40])
        assert c["sentence"] in html.unescape(text), c["sentence"]


class ClaimChecks(HTMLParser):
    """The claims' checks of a page: each ``<details class="check">`` with its ``open`` flag, summary, text and
    the text just before it (its claim's sentence)."""

    def __init__(self):
        super().__init__()
        self.checks, self._in_check, self._in_summary, self._before = [], False, False, ""

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "details" and "check" in (attrs.get("class") or "").split():
            self.checks.append({"open": "open" in attrs, "summary": "", "text": "", "before": self._before})
            self._in_check = True
        self._in_summary = self._in_check and tag == "summary"

    def handle_endtag(self, tag):
        if tag == "details":
            self._in_check = False
        if tag == "summary":
            self._in_summary = False

    def handle_data(self, data):
        if self._in_check:
            self.checks[-1]["summary" if self._in_summary else "text"] += data
        else:
            self._before = data


def test_each_claims_check_is_collapsed_and_holds_its_rule_and_numbers(written):
    """The claims read as prose (REVIEW2, problem 14): each one's rule and measured numbers are in a "check"
    closed until a student opens it, right after its sentence, on the report and on the slides."""
    out, path, _, data = written
    sections = data["sections"]
    on_page = [c for s in sections for c in s["claims"]]
    on_slides = [c for s in sections if s["figures"] for c in s["claims"]]    # under a section's last figure
    for page, claims in ((path, on_page), (out / "slides.html", on_slides)):
        text = page.read_text()
        found = ClaimChecks()
        found.feed(text)
        assert len(found.checks) == len(claims) >= 25, page.name
        for c, check in zip(claims, found.checks):
            assert not check["open"] and check["summary"] == "check", (page.name, c["text"])
            assert check["text"].startswith(f"{c['rule']}: "), (page.name, c["rule"], check["text"])
            for name, value in c["values"].items():
                assert f"{name} = {value:.4g}" in check["text"], (page.name, name, check["text"])
            assert ("does not hold" in check["text"]) == (not c["holds"])
            assert check["before"].strip() == c["sentence"]          # right after its sentence
        assert f"[{claims[0]['rule']}:" not in html.unescape(text)         # no rule in brackets in the prose


def claim(data, section, start):
    s = next(s for s in data["sections"] if s["id"] == section)
    return next(c for c in s["claims"] if c["text"].startswith(start))


def test_known_wrong_captions_now_follow_the_pictures(written):
    """The captions the issue found wrong, checked against the renders (draft size)."""
    out, _, _, data = written
    # the furnace: local shows L_e (1 + ρ), not L_e alone — its claim's number is the render's mean (the furnace
    # is drawn as a chart of its means: tests/test_section_figures.py)
    local = claim(data, "global-illumination", "Local illumination shows L_e plus")
    assert local["values"]["local"] == pytest.approx(1.5, rel=0.02) and local["holds"]
    # the caustic is found by light tracing, never by path tracing from a point light
    assert claim(data, "global-illumination", "With a point light the path tracer")["holds"]
    assert claim(data, "global-illumination", "Light tracing shows the caustic")["holds"]
    # multiple lights: the floor lit by all three is not white
    rgb = next(s for s in data["sections"] if s["id"] == "light-sources")["values"]["floor_rgb"]
    assert max(rgb) < 0.8 or max(rgb) / min(rgb) > 1.2
    # the lecture's ambient term has no shadows, but the sky does, under local too
    assert claim(data, "light-sources", "The lecture's ambient term has no shadows")["holds"]
    assert claim(data, "light-sources", "Light from a uniform sky does cast shadows")["holds"]


def test_cornell_box_point_ceiling_is_lit_directly(store):
    """The point light hangs below the ceiling: local lights the ceiling (no 'black ceiling')."""
    import mitsuba_scenes
    assert "black ceiling" not in mitsuba_scenes.describe("cornell-box-point")["look"]
    image = store.render("cornell-box-point", "local", 4, 0, resolution=24).image
    top_rows = image[:2, 6:18].mean()
    assert top_rows > 0.05 * image.mean()


def test_final_quality_keeps_the_scenes_aspect_and_is_large():
    q = quality.get("final")
    for scene in ("cornell-box", "phong-spheres", "phong-grid", "caustic"):
        import mitsuba_scenes
        default = next(p["default"] for p in mitsuba_scenes.describe(scene)["parameters"] if p["name"] == "resolution")
        w0, h0 = mitsuba_scenes.parse_resolution(default)
        w, h = q.resolution(scene)
        assert max(w, h) >= 512
        assert w / h == pytest.approx(w0 / h0, rel=0.02)


def test_report_refuses_an_unknown_scene_or_section_before_rendering(tmp_path, capsys):
    assert main(["report", "--scenes", "cornell-box,nope", "--out", str(tmp_path)]) == 2
    assert "unknown scene 'nope'" in capsys.readouterr().err
    assert main(["report", "--sections", "phong,nope", "--out", str(tmp_path)]) == 2
    assert "unknown section 'nope'" in capsys.readouterr().err
    assert main(["report", "--quality", "superb", "--out", str(tmp_path)]) == 2
    assert "unknown quality 'superb'" in capsys.readouterr().err
    assert not (tmp_path / "cornell-box").exists() and not (tmp_path / "phong").exists()


def test_figure_exports_png_pdf_svg_with_caption(tmp_path, store, capsys):
    assert main(["figure", "phong", "--quality", "draft", "--out", str(tmp_path / "s"),
                 "--cache", str(store.root)]) == 0
    files = {p.name for p in (tmp_path / "s").iterdir()}
    for stem in ("phong-terms", "phong-grid", "phong-ambient"):
        assert {f"{stem}.png", f"{stem}.pdf", f"{stem}.svg", f"{stem}.txt"} <= files, stem
    terms = (tmp_path / "s" / "phong-terms.txt").read_text()
    assert "phong-classic" in terms and "Alt: " in terms          # the figure's own caption and alt
    assert "The three terms add up" not in terms                   # not the whole section's claims…
    assert "The three terms add up" in (tmp_path / "s" / "phong-claims.txt").read_text()   # …which go beside
    assert main(["figure", "cornell-box", "--quality", "draft", "--out", str(tmp_path / "c"),
                 "--cache", str(store.root)]) == 0
    assert "faster" in (tmp_path / "c" / "cornell-box.txt").read_text()
    assert (tmp_path / "c" / "cornell-box.pdf").stat().st_size > 1000
    assert main(["figure", "nothing", "--out", str(tmp_path / "n")]) == 2
    assert "neither a section" in capsys.readouterr().err


def test_signed_colour_error_keeps_colour():
    from compare.lecture.figures import signed_colour
    reference = np.full((4, 4, 3), 0.5, np.float32)
    test = reference.copy()
    test[..., 0] -= 0.2                     # the test misses red light
    shown, limit = signed_colour(test, reference)
    assert limit == pytest.approx(0.2)
    assert shown[0, 0, 0] == pytest.approx(1.0) and shown[0, 0, 1] == pytest.approx(0.5)


def test_diffraction_minimum_is_lambda_over_a():
    from compare.lecture.light_matter import diffraction
    _, _, first, expected = diffraction(width_um=40.0, wavelength_nm=500.0)
    assert first == pytest.approx(expected, rel=0.02)
    assert math.isclose(expected, 500e-9 / 40e-6)


def test_flat_and_gouraud_render_after_a_radiosity_render(store):
    """a radiosity patch mesh (no vertex normals) alive in the process -> flat/Gouraud local still renders"""
    store.render("cornell-box", "radiosity", 1, 0, resolution=12)
    for shading in ("flat", "gouraud"):
        image = store.render("shading-modes", f"local:shading={shading}", 1, 0, resolution=12).image
        assert image.mean() > 0


# -- issue 28 §6: each caption checked against the picture it stands under --------------------------------

def figure(data, section, figure_id):
    s = next(s for s in data["sections"] if s["id"] == section)
    return next(f for f in s["figures"] if f["id"] == figure_id)


def shown(out, panel, exposure):
    """The radiance of a panel as the page shows it: its EXR times 2^EV, and the share of pixels its PNG clips."""
    from PIL import Image
    image = read_exr(out / panel["src"].replace(".png", ".exr"))
    png = np.asarray(Image.open(out / panel["src"]).convert("RGB"))
    return image * 2.0 ** exposure, float(np.mean(np.any(png == 255, axis=2)))


def test_the_exposures_the_captions_name_do_not_clip(written):
    out, _, _, data = written
    plane = figure(data, "phong", "classic")
    assert f"{plane['exposure']:+g} EV" in plane["caption"]
    for p in plane["panels"]:
        radiance, clipped_png = shown(out, p, plane["exposure"])
        assert radiance.max() <= 1.0 and clipped_png == 0.0, p["src"]
    grid = figure(data, "phong", "grid")
    assert "phong-classic" in grid["caption"]
    phong = next(s for s in data["sections"] if s["id"] == "phong")["values"]
    assert max(phong["grid_clipped"]) <= 0.03
    for p in grid["panels"]:
        _, clipped_png = shown(out, p, grid["exposure"])
        assert clipped_png <= 0.005, p["src"]
    # the k_s rows differ: the brightest pixel of each row of spheres falls with k_s (0.6, 0.3, 0.1)
    radiance, _ = shown(out, grid["panels"][0], grid["exposure"])
    rows = np.array_split(radiance.max(axis=2), 3, axis=0)
    peaks = [r.max() for r in rows]
    assert peaks[0] > peaks[1] > peaks[2]


def test_the_monte_carlo_guide_has_relmses_slope(written):
    from compare.lecture import global_local
    _, _, _, data = written
    tradeoff = next(s for s in data["sections"] if s["id"] == "global-vs-local")["values"]["tradeoff"]["cornell-box"]
    # against the samples, the time a render spends on them: at draft size a render's seconds are mostly its
    # fixed cost, which the machine's load moves
    samples = np.log(quality.get("draft").tradeoff_spps)
    slope = np.polyfit(samples, np.log([p[1] for p in tradeoff["path"]]), 1)[0]
    assert global_local.GUIDE_SLOPE == -1.0
    assert abs(slope - global_local.GUIDE_SLOPE) < abs(slope + 0.5)
    # the guide's t^-1 is explained at the plot: relMSE ∝ 1/N is RMSE ∝ 1/√N
    assert global_local.GUIDE_NOTE in figure(data, "global-vs-local", "tradeoff-cornell-box")["caption"]


def test_the_ambient_figure_shows_the_lectures_term_and_the_sky_apart(written):
    out, _, _, data = written
    types = figure(data, "light-sources", "types")
    assert not any(p["label"].startswith("ambient") for p in types["panels"])       # the sky is called a sky
    apart = figure(data, "light-sources", "ambient-vs-sky")
    term, sky_local, _ = apart["panels"]
    assert "k_a I_a" in term["label"] and "sky" in sky_local["label"]
    flat = read_exr(out / term["src"].replace(".png", ".exr"))
    sky = read_exr(out / sky_local["src"].replace(".png", ".exr"))
    # the term has no shadow: its floor is one value; the sky's floor is darkened next to the ball
    from compare.image.pixels import luminance
    y_term, y_sky = luminance(flat), luminance(sky)
    bottom = slice(int(0.85 * y_term.shape[0]), None)
    floor = y_term[bottom] > 0
    assert np.ptp(y_term[bottom][floor]) < 1e-4 * y_term.max()
    assert y_sky[bottom][floor].min() < 0.8 * y_sky[bottom][floor].max()


def test_the_captions_state_what_the_numbers_measure(written):
    out, _, _, data = written
    import html
    text = html.unescape((out / "index.html").read_text())
    # Gouraud: the share lost is named, and it is the measured one
    gouraud = claim(data, "shading", "On the coarse sphere Gouraud")
    lost = 1 - gouraud["values"]["Gouraud"] / gouraud["values"]["Phong"]
    assert f"loses {100 * lost:.0f} %" in gouraud["sentence"]
    # the fitted ambient: the caption says which way relMSE went, with the numbers
    fit = next(s for s in data["sections"] if s["id"] == "phong")["values"]["ambient_fit"]
    caption = figure(data, "phong", "ambient")["caption"]
    assert f"relMSE {fit['relmse off']:.3g} → {fit['relmse fitted']:.3g}" in caption
    assert ("worse" in caption) == (fit["relmse fitted"] > fit["relmse off"])
    # the highlight's peak: where the picture clips it, the sentence says so
    peak = claim(data, "reflectance", "As n grows the highlight")
    assert ("clips the highlight" in peak["sentence"]) == (peak["values"]["clipped n=1024"] > 0.03)
    assert "clips the highlight" not in peak["sentence"] or "EV, where 0 %" in peak["sentence"]
    assert peak["sentence"] in text


def test_the_rasterizer_is_compared_with_a_render_the_page_shows(written):
    out, _, _, data = written
    raster_section = next(s for s in data["sections"] if s["id"] == "ray-casting")
    ids = [f["id"] for f in raster_section["figures"]]
    if "raster" not in ids:
        pytest.skip("no OpenGL on this machine: the rasterizer's figure is a note")
    fig = figure(data, "ray-casting", "raster")
    free = next(p for p in fig["panels"] if "shadows=false" in p["label"])
    raster = next(p for p in fig["panels"] if p["label"].startswith("OpenGL, Phong"))
    from compare.image.pixels import luminance
    y_f = luminance(read_exr(out / free["src"].replace(".png", ".exr")))
    y_r = luminance(read_exr(out / raster["src"].replace(".png", ".exr")))
    both = y_f > 1e-3
    agree = claim(data, "ray-casting", "Without shadows, the rasterizer")
    assert np.median(np.abs(y_r - y_f)[both] / y_f[both]) == pytest.approx(agree["values"]["median"], rel=1e-4)


def test_tone_curves_are_drawn_and_applied_to_a_scene_with_a_range(written):
    from PIL import Image
    from compare.image import display
    out, _, _, data = written
    curves = figure(data, "global-illumination", "tone-curves")
    assert (out / curves["plot"]).is_file()
    applied = figure(data, "global-illumination", "tone-applied")
    assert [p["label"].split(",")[0] for p in applied["panels"]] == list(display.TONEMAPS)
    white = next(s for s in data["sections"] if s["id"] == "global-illumination")["values"]["tone_white"]
    for p in applied["panels"]:           # the share the label states is the picture's
        png = np.asarray(Image.open(out / p["src"]).convert("RGB"))
        name = p["label"].split(",")[0]
        assert np.mean(np.all(png >= 254, axis=2)) == pytest.approx(white[name], abs=0.01)
        assert f"{100 * white[name]:.1f} % of the pixels white" in p["detail"]
    # Reinhard maps 1 to a half; clip is the identity below 1: the curves are the ones named
    assert display.CURVES["reinhard"](np.array(1.0)) == pytest.approx(0.5)
    assert display.CURVES["clip"](np.array(0.3)) == pytest.approx(0.3)


def test_the_lectures_diagrams_are_computed_from_the_scenes_numbers(written):
    from compare.lecture import diagrams, phong_terms
    out, path, page, data = written
    phong = next(s for s in data["sections"] if s["id"] == "phong")
    v = phong["values"]["vectors"]
    n, l, r = (np.array(v[k]) for k in ("N", "L", "R"))
    assert np.allclose(r, 2 * n * n.dot(l) - l)                        # R = 2N(N·L) − L
    assert v["theta"] == pytest.approx(np.degrees(np.arccos(n.dot(l))))
    centre = np.array(phong_terms.SPHERE_CENTRE)
    import mitsuba_scenes
    scene = mitsuba_scenes.build("phong-spheres")
    assert list(scene["light"]["position"]) == list(phong_terms.LIGHT)
    assert list(centre) == list(scene["sphere-2"]["center"])
    # Blinn against Phong: 4n near the normal, not at a grazing light (measured over the hemisphere)
    assert 3 <= phong["values"]["blinn_ratio_near"] <= 5
    assert phong["values"]["blinn_ratio_grazing"] < 0.9 * phong["values"]["blinn_ratio_near"]
    assert diagrams.lobe_fit(0.0, 16.0) / 16 == pytest.approx(4.0, rel=0.1)
    # the spot's half angles: cos^e φ½ = 1/2
    halves = next(s for s in data["sections"] if s["id"] == "light-sources")["values"]["spot_half_angles"]
    for e, h in halves.items():
        assert np.cos(np.radians(h)) ** float(e) == pytest.approx(0.5)
    for section, figure_id in (("phong", "vectors"), ("phong", "blinn-grazing"), ("light-sources", "spot-diagram"),
                               ("light-sources", "inverse-square"), ("ray-casting", "rays")):
        f = figure(data, section, figure_id)
        assert (out / f["plot"]).is_file() and len(f["alt"]) > 40, figure_id


def test_every_formula_carries_its_tex_as_text_and_every_figure_an_alt(written):
    import html as html_mod
    import re
    from compare.lecture.formulas import tex_of
    _, path, page, _ = written
    text = path.read_text()
    formulas = re.findall(r'<div class="formula"[^>]*>(<svg.*?</svg>)\s*<code class="tex">(.*?)</code>', text, re.S)
    assert len(formulas) >= 20
    for svg_text, code in formulas:
        tex = tex_of(svg_text)
        assert tex and html_mod.unescape(code) == tex
        assert f"<title>{html_mod.escape(tex, quote=True)}</title>" in svg_text and 'aria-label="' in svg_text
    assert not re.search(r'<img[^>]*alt=""[^>]*class="(plot|render)"', text)
    assert not re.search(r'<img class="(plot|render)"[^>]*alt=""', text)


def test_every_render_of_the_page_is_at_its_qualitys_size(written):
    """Issue 28 §5: no figure at a size of its own; the manifest lists every render the sections and the
    scene pages made (the scene's aspect kept, its long side the preset's)."""
    out, _, _, data = written
    q = quality.get("draft")
    renders = data["renders"]
    sections = {r["section"] for r in renders}
    assert {"light-sources", "phong", "transport", "radiosity", "scenes"} <= sections
    wrong = [r for r in renders if max(r["width"], r["height"]) != q.long_side]
    assert not wrong, wrong[:5]


def test_every_reference_states_its_noise_over_its_gap_at_most_one_percent_or_its_cap(written):
    out, path, _, data = written
    q = quality.get("draft")
    text = html.unescape(path.read_text())
    assert data["references"]
    for name, r in data["references"].items():
        c = r["convergence"]
        assert c is not None, name
        assert c["ratio"] == pytest.approx(r["noise"]["relmse"] / c["gap"], rel=1e-9)
        assert c["ratio"] <= 0.01 or (c["capped"] and r["spp"] == c["cap"] and c["cap"] <= q.ref_cap), (name, c)
        said = f"noise / gap = {100 * c['ratio']:.2g} % at {r['spp']} spp"
        assert said in text, said
        if c["capped"]:
            assert said + f" (stopped by the cap of {c['cap']} spp" in text
    scene = json.loads((out / "scenes" / "cornell-box" / "metrics.json").read_text())
    assert "noise / gap = " in text and scene["reference"]["spp"] >= q.ref_spp


def test_a_reference_is_rendered_once_per_scene_and_quality_and_reused(tmp_path):
    """§5 emission and the scene page both measure against cornell-box's reference: in a cold store every
    render misses once (misses = entries stored) and the second asker reads the first one's renders back."""
    from compare.engine.store import Store
    fresh = Store(tmp_path / "cache")
    data_dir = tmp_path / "out"
    report.write(["cornell-box"], data_dir, quality="draft", store=fresh, sections=["emission"])
    assert fresh.misses == len(list(fresh.keys()))
    assert fresh.hits >= 2                    # at least the two halves of the reference's first level
    refs = json.loads((data_dir / "sections.json").read_text())["references"]
    (emission,) = refs.values()                  # the section's one reference: cornell-box's
    scene = json.loads((data_dir / "scenes" / "cornell-box" / "metrics.json").read_text())
    assert scene["reference"]["spp"] == emission["spp"]
