"""The figures of §4 (reflectance), §8 (shading) and §9 (global illumination) that the second review (REVIEW2 B3)
found hard to read: the spheres framed whole, the smooth sphere smooth, the floor shaded alike in every mode, the
n = 1024 highlight shown unclipped, the furnace as a chart of its measured means, the photographs on the Cornell
box. Each caption's numbers are recomputed from the written images (draft size)."""


import numpy as np
import pytest

import mitsuba_scenes
from compare import metrics
from compare.image.io import read_exr
from compare.lecture import furnace_chart, gi_phenomena, quality, reflectance, shading_modes
from compare.lecture.claims import fmt
from compare.lecture.common import ball, clipped_share, erode, plane
from compare.lecture.context import Context
from lecture_pages import claim_of, figure_of, write_draft

SECTIONS = ["reflectance", "shading", "global-illumination"]


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    return write_draft(tmp_path_factory, store, "b3-sections", SECTIONS)


@pytest.fixture(scope="module")
def ctx(written, store):
    return Context(written[0], quality.get("draft"), store)


def _touches_border(mask):
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def test_both_spheres_are_framed_whole_and_the_old_camera_cut_them(ctx):
    """The scene's default view (fov 45) holds both spheres inside the frame; at the old 35° they touched it."""
    for fov, cut in ((None, False), (35.0, True)):
        p, _ = ctx.positions(shading_modes.SCENE, **({} if fov is None else {"fov": fov}))
        spheres = [ball(p, *shading_modes.COARSE, margin=0.12), ball(p, *reflectance.SMOOTH, margin=0.12)]
        assert all(m.any() for m in spheres)
        assert any(_touches_border(m) for m in spheres) == cut, fov


def test_the_smooth_sphere_of_section_4_is_analytic():
    scene = mitsuba_scenes.build(shading_modes.SCENE, **reflectance.SCENE_PARAMS)
    assert scene["smooth"]["type"] == "sphere" and scene["coarse"]["type"] == "obj"
    assert mitsuba_scenes.build(shading_modes.SCENE)["smooth"]["type"] == "obj"     # §8 keeps its mesh


def test_the_floor_is_shaded_alike_in_every_mode_as_the_claim_says(written, ctx):
    """The floor's mean luminance in each written image; flat and Gouraud within 5 % of Phong, and the
    sentence names the measured share. On the two-triangle floor (floor=quad) they are far apart."""
    out, page, sections = written
    s = sections["shading"]
    p, n = ctx.positions(shading_modes.SCENE)
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    y = {m: float(metrics.luminance(read_exr(out / "shading" / f"{m}.exr"))[floor].mean())
         for m in ("flat", "gouraud", "phong")}
    c = claim_of(s, "The floor is a fine grid")
    off = max(abs(y[m] / y["phong"] - 1) for m in ("flat", "gouraud"))
    assert c["values"]["floor flat"] == pytest.approx(y["flat"], rel=1e-6)
    assert c["holds"] and off < 0.05 and f"within {100 * off:.1f} %" in c["sentence"] and c["sentence"] in page
    quad = {m: ctx.render(shading_modes.SCENE, f"local:shading={m}", floor="quad").image for m in ("flat", "gouraud",
                                                                                                   "phong")}
    yq = {m: float(metrics.luminance(im)[floor].mean()) for m, im in quad.items()}
    assert abs(yq["gouraud"] / yq["phong"] - 1) > 0.05                 # the old floor: the claim would fail


def test_the_n1024_highlight_is_shown_where_it_does_not_clip(written, ctx):
    out, page, sections = written
    s = sections["reflectance"]
    fig = figure_of(s, "exponent-unclipped")
    ev = float(fig["panels"][1]["label"].split(", ")[1].split(" EV")[0])      # each panel at its own EV
    last = read_exr(out / fig["panels"][1]["src"].replace(".png", ".exr"))
    p, _ = ctx.positions(shading_modes.SCENE, **reflectance.SCENE_PARAMS)
    smooth = ball(p, *reflectance.SMOOTH, margin=0.05)
    y = metrics.luminance(last)
    highlight = smooth & (y > 0.5 * y[smooth].max())
    assert clipped_share(last, ev, highlight) < 0.01 <= clipped_share(last, ev + 1.0, highlight)   # the largest EV
    c = claim_of(s, "As n grows the highlight")
    assert c["holds"] and f"at {ev:+.1f} EV" in c["sentence"]
    assert f"n = 1024 peak ({fmt(c['values']['peak n=1024'])})" in fig["caption"] and fig["caption"] in page


def test_each_exponent_is_shown_at_its_own_exposure_and_both_peaks_are_readable(written, ctx):
    """The n = 4 panel was almost black at the n = 1024 panel's EV (0.8 % of white): now each panel's peak,
    recomputed from its EXR at the EV its label names, is a readable share of white, and §4 says which lobe."""
    out, page, sections = written
    s = sections["reflectance"]
    fig = figure_of(s, "exponent-unclipped")
    p, _ = ctx.positions(shading_modes.SCENE, **reflectance.SCENE_PARAMS)
    smooth = ball(p, *reflectance.SMOOTH, margin=0.05)
    shown = []
    for panel in fig["panels"]:
        ev = float(panel["label"].split(", ")[1].split(" EV")[0])
        peak = float(metrics.luminance(read_exr(out / panel["src"].replace(".png", ".exr")))[smooth].max())
        shown.append(peak * 2 ** ev)
    assert all(0.35 <= v <= 1.0 for v in shown), shown
    assert claim_of(s, "Both highlights are readable")["holds"]
    signpost = figure_of(s, "exponent")["caption"]
    assert signpost.startswith("This section renders the energy-normalized Phong lobe") and "§5" in signpost


def test_the_furnace_chart_holds_the_measured_means(written, ctx):
    """The claim's numbers are the means of the furnace's renders at max_depth 1…4; each adds ρ times the
    light of the one before."""
    _, page, sections = written
    s = sections["global-illumination"]
    q = ctx.quality
    means = [float(ctx.render("furnace", f"depth:{k}", q.ladder_spp).image.mean()) for k in (1, 2, 3, 4)]
    v = s["values"]["furnace"]
    assert v["added"] == pytest.approx([b - a for a, b in zip(means, means[1:])], rel=1e-9)
    c = claim_of(s, "Each bounce adds about ρ times")
    assert c["holds"] and all(f"{a:.3f}" in c["sentence"] for a in v["added"]) and c["sentence"] in page
    assert figure_of(s, "furnace")["plot"].endswith("furnace-series.png")
    assert not any(f["id"] == "furnace" and f["panels"] for f in s["figures"])      # no grey squares


def test_a_furnace_that_loses_energy_fails_the_series():
    """series_numbers on the exact series: ratios ρ, error 0; on a furnace whose bounces fall off faster
    (each 0.3 of the last), the ratios are not ρ = 0.5 and the bars miss the series."""
    exact = [furnace_chart.bounce_series(1.0, 0.5, k) for k in (1, 2, 3, 4)]
    v = furnace_chart.series_numbers(exact, 2.0, 1.0, 0.5)
    assert v["ratios"] == pytest.approx([0.5, 0.5]) and v["largest bar error"] == pytest.approx(0.0, abs=1e-12)
    lossy = [furnace_chart.bounce_series(1.0, 0.3, k) for k in (1, 2, 3, 4)]
    w = furnace_chart.series_numbers(lossy, 1.43, 1.0, 0.5)
    assert all(abs(r - 0.5) > 0.1 for r in w["ratios"]) and w["largest bar error"] > 0.1


def test_the_photographs_are_of_the_cornell_box_with_their_white_shares(written):
    """Each photograph's white share recomputed from the Cornell box's path-traced radiance (the EXR of the
    bleeding figure: the same reference)."""
    out, page, sections = written
    s = sections["global-illumination"]
    reference = read_exr(out / "global-illumination" / "cb-path.exr")
    fig = figure_of(s, "photographs")
    assert "cornell-box" in fig["title"] and len(fig["panels"]) == 6
    shares = s["values"]["photo_white"]
    for (curve, ev), share in zip([(c, e) for c in gi_phenomena.PHOTO_CURVES for e in gi_phenomena.PHOTO_EXPOSURES],
                                  shares.values()):
        assert share == pytest.approx(gi_phenomena.white_share(reference, ev, curve), abs=1e-12)
    shown = read_exr(out / "global-illumination" / "cb-path.exr")
    assert np.ptp(metrics.luminance(shown)) > 10            # a range of radiances, not one grey
    c = claim_of(s, "Under a plain clip the median pixel")
    from compare.image import display
    median = {e: float(np.median(display.encode(reference, display.Display(e, "clip"))))
              for e in gi_phenomena.PHOTO_EXPOSURES}
    assert median[0.0] < median[2.0] < median[4.0]
    assert c["holds"] and f"turns {100 * shares['clip +4 EV']:.1f} % of the pixels white" in c["sentence"]
    assert f"median pixel shows at {median[0.0]:.2f}, {median[2.0]:.2f} and {median[4.0]:.2f}" in c["sentence"]


def test_every_white_share_is_the_written_pngs_pixels_at_255(written):
    """REVIEW3 B3 #1: a white pixel is 255 in all three channels of the PNG the page shows. Each tone-curve
    panel and each photograph states that share of its own PNG; ACES at 0 EV is the same picture in both
    figures, so the same share (the old panel counted the unencoded value ≥ 0.999 and said 0.0 %)."""
    from PIL import Image
    out, page, sections = written
    s = sections["global-illumination"]
    stated = {}
    for fig_id in ("tone-applied", "photographs"):
        for p in figure_of(s, fig_id)["panels"]:
            png = np.asarray(Image.open(out / p["src"]).convert("RGB"))
            share = float(np.all(png == 255, axis=2).mean())
            assert f"{100 * share:.1f} % of the pixels white" in p["detail"], (p["src"], share)
            stated[(fig_id, p["label"].split(",")[0].strip(), p["label"])] = share
    tone_aces = next(v for (f, c, _), v in stated.items() if f == "tone-applied" and c == "aces")
    photo_aces = next(v for (f, _, lab), v in stated.items() if f == "photographs" and "aces" in lab and "+0 EV" in lab)
    assert tone_aces == pytest.approx(photo_aces, abs=1e-12) and tone_aces > 0   # the lamp shows white
    assert s["values"]["tone_white"]["aces"] == pytest.approx(tone_aces, abs=1e-12)


def test_the_light_traced_room_states_its_grain_against_the_reference(written, ctx):
    """REVIEW3 B3 #2a: the slider's caption no longer says "smooth"; it states the floor grain of the written
    light-traced room and of the path-traced reference, recomputed here, and the light-traced one is the grainier."""
    from compare.lecture.common import plane
    out, page, sections = written
    s = sections["global-illumination"]
    c = claim_of(s, "The global row is light tracing")
    assert "smooth picture." not in c["sentence"] or "not a smooth picture" in c["sentence"]
    p, n = ctx.positions("indirect-room")
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    albedo = next(float(q["default"]) for q in mitsuba_scenes.describe("indirect-room")["parameters"]
                  if q["name"] == "wall_albedo")
    light = gi_phenomena.grain(read_exr(out / "global-illumination" / f"room-ptracer-{albedo:g}.exr"), floor)
    reference = gi_phenomena.grain(ctx.reference("indirect-room")[0].image, floor)
    assert c["values"]["grain light tracing"] == pytest.approx(light, rel=1e-6)
    assert c["values"]["grain reference"] == pytest.approx(reference, rel=1e-6)
    assert light > reference and f"{100 * light:.0f} % against " in c["sentence"]     # either wording: the numbers
    assert f"{100 * reference:.0f} %)." in c["sentence"] or f"reference's {100 * reference:.0f} %." in c["sentence"]


def test_grain_is_zero_on_a_gradient_and_the_noise_on_white_noise():
    """A linear ramp has no grain; independent noise of std σ about 1 has grain ≈ σ·√(8/9)."""
    ramp = np.repeat(np.linspace(1.0, 2.0, 64)[None, :, None], 64, axis=0).repeat(3, axis=2)
    inner = np.zeros((64, 64), bool)
    inner[2:-2, 2:-2] = True
    assert gi_phenomena.grain(ramp, inner) == pytest.approx(0.0, abs=1e-9)
    noisy = 1.0 + 0.2 * np.random.default_rng(1).standard_normal((64, 64, 1)).repeat(3, axis=2)
    assert gi_phenomena.grain(noisy, inner) == pytest.approx(0.2 * np.sqrt(8 / 9), rel=0.05)


def test_white_of_encoded_counts_the_8_bit_maximum_in_every_channel():
    """0.9985 rounds to 255 of 255 (white), 0.997 to 254 (not); one channel below makes the pixel not white."""
    e = np.array([[[0.9985, 0.9985, 0.9985], [0.997, 0.997, 0.997]], [[1.0, 1.0, 0.997], [1.0, 1.0, 1.0]]])
    assert gi_phenomena.white_of_encoded(e) == pytest.approx(0.5)


def test_speckle_share_counts_what_the_screen_shows():
    """Ten pixels planted at twice a flat 0.2 stand out on the 8-bit picture (10 / 1600 of the mask); planted at
    1.02 × 0.2 they are one level brighter and do not; nor does a smooth ramp, nor does a bright speck that
    display white clips to the white around it."""
    image = np.full((40, 40, 3), 0.2, np.float32)
    rng = np.random.default_rng(3)
    spots = rng.choice(np.arange(5, 35), size=(10, 2), replace=False)
    mask = np.ones((40, 40), bool)
    faint, bright = image.copy(), image.copy()
    faint[spots[:, 0], spots[:, 1]] = 0.204
    bright[spots[:, 0], spots[:, 1]] = 0.4
    assert reflectance.speckle_share(bright, mask) == pytest.approx(10 / 1600)
    assert reflectance.speckle_share(faint, mask) == 0.0
    ramp = np.repeat(np.linspace(0.0, 1.0, 40, dtype=np.float32)[None, :, None], 40, axis=0).repeat(3, axis=2)
    assert reflectance.speckle_share(ramp, mask) == 0.0
    white = np.full((40, 40, 3), 2.0, np.float32)
    white[spots[:, 0], spots[:, 1]] = 20.0
    assert reflectance.speckle_share(white, mask) == 0.0
    assert reflectance.speckle_share(white, mask, exposure=-4.0) == pytest.approx(10 / 1600)


def test_the_mirror_finish_states_its_speckle_measured_on_the_png(written, ctx):
    """The caption's speckle share is recomputed from the written PNG (what the student sees)."""
    from PIL import Image
    out, page, sections = written
    s = sections["reflectance"]
    fig = figure_of(s, "finishes")
    mirror = next(p for p in fig["panels"] if p["label"].startswith("mirror"))
    grey = np.asarray(Image.open(out / mirror["src"]).convert("RGB"), np.float64).mean(axis=2)
    padded = np.pad(grey, 2, mode="edge")
    h, w = grey.shape
    around = np.median(np.stack([padded[i:i + h, j:j + w] for i in range(5) for j in range(5)]), axis=0)
    p, n = ctx.positions("apple")
    table = erode(plane(p, n, 1, 0.0, 1.0), 2)
    share = float((grey - around > 20)[table].mean())
    assert s["values"]["mirror_speckle"] == pytest.approx(share, abs=1e-12)
    spp = reflectance.MIRROR_SPP * (ctx.quality.ref_spp // 4)
    assert mirror["detail"].startswith(f"{spp} spp") and f"{100 * share:.2f} % of the table" in fig["caption"]
    c = claim_of(s, "The table under the mirror ball")
    assert c["holds"] == (share < 0.005) and c["sentence"] in page


def test_the_albedo_slider_is_light_traced_and_its_caustic_speckles_are_measured(written, ctx):
    """The slider's global row is ptracer's; its claim's relMSE is recomputed from the written 0.75 image.
    The caustic's speckle numbers are recomputed from the written path and ptracer images."""
    out, page, sections = written
    s = sections["global-illumination"]
    fig = figure_of(s, "albedo")
    assert "global: light tracing (ptracer)" in page
    assert all((out / "global-illumination" / f"room-ptracer-{a}.png").is_file() for a in gi_phenomena.ALBEDOS)
    c = claim_of(s, "The global row is light tracing")
    assert fig["caption"] == c["sentence"]
    ref, _ = ctx.reference("indirect-room")
    shown = read_exr(out / "global-illumination" / "room-ptracer-0.75.exr")
    assert c["values"]["relMSE"] == pytest.approx(ctx.metric("relmse", ref.image, shown), rel=1e-6)
    caustic = figure_of(s, "caustic")
    images = {m: read_exr(out / next(p for p in caustic["panels"] if p["src"].endswith(f"caustic-{m}.png"))["src"]
                          .replace(".png", ".exr")) for m in ("path", "ptracer")}
    p, n = ctx.positions("caustic")
    spot = erode(plane(p, n, 1, 0.0, 1.0), 1) & (np.hypot(p[:, :, 0], p[:, :, 2] - 1.0) < 0.15)
    sv = gi_phenomena.caustic_speckles(images["path"], images["ptracer"], spot)
    found = next(x for x in s["claims"] if "caustic" in x["sentence"] and "spot" in x["sentence"]
                 and ("median pixel" in x["sentence"] or "barely finds" in x["sentence"]))
    assert found["values"]["path spot"] == pytest.approx(sv["path spot"], rel=1e-6)
    assert found["holds"] == ("median pixel" in found["sentence"]) and found["sentence"] in caustic["caption"]


def test_the_terminator_claim_is_the_written_spheres_self_shadowed_share(written, ctx):
    """REVIEW3 B3 #4: the shares §8 states are recomputed from the written Phong/flat images and the same
    renders without shadow rays; the lighting-evaluation counts are per pixel (Gouraud three) with the
    scene's mesh faces and vertices beside them."""
    out, page, sections = written
    s = sections["shading"]
    v = s["values"]["terminator"]
    p, _ = ctx.positions(shading_modes.SCENE)
    coarse = ball(p, *shading_modes.COARSE, margin=0.08) & (p[..., 1] > 0.03)
    for m in ("flat", "phong"):
        shown = read_exr(out / "shading" / f"{m}.exr")
        free = ctx.render(shading_modes.SCENE, f"local:shading={m},shadows=false").image
        assert v[f"{m} coarse"] == pytest.approx(shading_modes.self_shadowed(shown, free, coarse), abs=1e-12)
    assert "shadow-terminator" in page and f"{100 * v['phong coarse']:.1f} %" in page
    faces, vertices = shading_modes.mesh_counts(shading_modes.SCENE)
    assert faces > vertices > 0 and f"a rasterizer would light {faces} faces" in page
    pixels = int(np.prod(read_exr(out / "shading" / "phong.exr").shape[:2]))
    assert f"3 per pixel × {pixels} pixels" in page


def test_self_shadowed_counts_pixels_the_shadow_rays_halve():
    free = np.ones((2, 2, 3))
    shadowed = np.array([[[0.2] * 3, [0.9] * 3], [[0.0] * 3, [1.0] * 3]])
    assert shading_modes.self_shadowed(shadowed, free, np.ones((2, 2), bool)) == pytest.approx(0.5)


def test_the_colour_difference_map_draws_the_lamp_grey_and_says_so(written):
    """REVIEW3 B3 #10: in cb-missing.png the lamp's own pixels are grey (128: a difference of 0), the panel's
    note states their share and mean difference; the FLIP rows name the furnace."""
    from PIL import Image
    out, page, sections = written
    s = sections["global-illumination"]
    reference = read_exr(out / "global-illumination" / "cb-path.exr")
    lamp = gi_phenomena.lamp_pixels(reference)
    assert 0 < lamp.mean() < 0.05
    png = np.asarray(Image.open(out / "global-illumination" / "cb-missing.png").convert("RGB"))
    assert np.all(png[lamp] == 128)
    local = read_exr(out / "global-illumination" / "cb-local.exr")
    v = s["values"]["lamp_masked"]
    diff = metrics.luminance(reference) - metrics.luminance(local)
    assert v["lamp mean difference"] == pytest.approx(float(diff[lamp].mean()), rel=1e-5, abs=1e-6)
    assert f"the lamp's own pixels ({100 * v['lamp pixels']:.1f} %) are drawn grey" in page
    assert "FLIP local vs path after" in page and f"({gi_phenomena.FURNACE_SCENE})" in page
