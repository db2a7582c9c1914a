"""§5's term close-up and max(·, 0) figure, §6's emissive term: captions checked against the images' own numbers
(draft size), the computations against closed forms."""


import numpy as np
import pytest

from compare import lecture
from compare.image.io import read_exr
from compare.lecture import clamp, emission, phong_terms, quality
from compare.lecture.context import Context
from mitsuba_scenes.cornell import LIGHT_RADIANCE
from lecture_pages import claim_of, figure_of, write_draft

DRAFT = quality.get("draft")


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    return write_draft(tmp_path_factory, store, "phong-emission", ["phong", "emission"])


def _exr(out, panel):
    return read_exr(out / panel["src"].replace(".png", ".exr"))


# -- §5 the terms --------------------------------------------------------------------------------

def test_the_term_panels_are_a_close_up_that_adds_up_to_the_image(written):
    out, page, sections = written
    s = sections["phong"]
    fig = figure_of(s, "terms")
    ambient, diffuse, specular, image = (_exr(out, p) for p in fig["panels"])
    assert image.shape[:2] == (DRAFT.long_side, DRAFT.long_side)         # a square of the quality's long side
    assert np.abs(ambient + diffuse + specular - image).max() <= 1e-4 * image.max() + 1e-6
    # the sphere fills the frame: the ambient term (k_a I_a, the sphere's k_a differs from the floor's) is
    # the sphere's colour over most of the middle row
    middle = ambient[DRAFT.long_side // 2]
    assert (np.abs(middle[:, 0] / middle[:, 2] - 0.3 / 0.09) < 0.2).mean() > 0.7
    width = phong_terms.highlight_width(specular)
    assert width == s["values"]["terms"]["highlight px"] and f"{width:.0f} px wide" in fig["caption"]
    c = claim_of(s, "The highlight is drawn")
    assert c["holds"] == (width >= 10)          # 24 px at standard; at draft's 40 px it is not claimed
    assert claim_of(s, "The three terms add up")["holds"]


def test_highlight_width_is_the_widest_row_above_half_the_peak():
    y, x = np.mgrid[0:41, 0:41]
    spot = np.exp(-((x - 20) ** 2 + (y - 20) ** 2) / (2 * 4.0 ** 2))     # a Gaussian of σ = 4 px
    image = np.repeat(spot[:, :, None], 3, axis=2)
    # above half the peak where r < σ √(2 ln 2) = 4.71 px: the middle row holds x = 16…24
    assert phong_terms.highlight_width(image) == 9
    assert phong_terms.highlight_width(np.zeros((4, 4, 3))) == 0


# -- §5 max(·, 0) ---------------------------------------------------------------------------------

def test_diffuse_sum_clamps_each_light_and_falls_as_one_over_d_squared():
    point, normal = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    above, below = ((0.0, 0.0, 2.0), 4.0), ((0.0, 0.0, -2.0), 4.0)
    slanted = ((2.0, 0.0, 2.0), 8.0)                                        # d² = 8, cos θ = 1/√2
    assert clamp.diffuse_sum(point, normal, [above]) == pytest.approx(1.0)
    assert clamp.diffuse_sum(point, normal, [below]) == pytest.approx(0.0)
    assert clamp.diffuse_sum(point, normal, [below], clamp=False) == pytest.approx(-1.0)
    assert clamp.diffuse_sum(point, normal, [above, below], clamp=False) == pytest.approx(0.0)   # cancels
    assert clamp.diffuse_sum(point, normal, [slanted]) == pytest.approx(2 ** -0.5)
    assert clamp.lobe(np.array([0.0, 60.0, 120.0, 180.0]), 4, clamp=False) == pytest.approx([1, 1 / 16, 1 / 16, 1])
    assert clamp.lobe(np.array([120.0, 180.0]), 4) == pytest.approx([0, 0])


def test_the_clamp_figure_says_what_its_numbers_show(written):
    out, page, sections = written
    s = sections["phong"]
    fig = figure_of(s, "clamp")
    assert (out / fig["plot"]).is_file() and fig["caption"] in page
    v = s["values"]["clamp"]
    assert 0 < v["lit side kept"] < 0.9 and v["negative share"] > 0.05        # the light behind subtracts
    assert f"keeps {100 * v['lit side kept']:.0f} %" in fig["caption"]
    assert f"{100 * v['negative share']:.0f} % of the sphere goes below black" in fig["caption"]
    assert claim_of(s, "Without the clamp a light behind")["holds"]
    assert claim_of(s, "Unclamped, an even exponent")["holds"]
    # the picture's term is the renderer's own: local's diffuse AOV / the computed term = k_d
    assert v["ratio"] == pytest.approx(phong_terms.K_D_RED, rel=0.01)
    assert claim_of(s, "The left picture's term is the renderer's")["holds"]
    assert "max(·, 0)" in page and "L·N < 0" in page


# -- §6 the emissive term ----------------------------------------------------------------------------

def test_the_lectures_emissive_term_glows_and_lights_nothing(written):
    out, page, sections = written
    s = sections["emission"]
    fig = figure_of(s, "lamp")
    lecture_image, local_image, path_image = (_exr(out, p) for p in fig["panels"])
    lit = lecture_image.max(axis=2) > 0
    assert 0 < lit.mean() < 0.05                                              # the lamp's pixels only
    share = lecture_image[lit] / np.asarray(LIGHT_RADIANCE)                   # each a share of L_e (its coverage)
    assert np.allclose(share, share[:, :1], rtol=1e-4) and share.max() == pytest.approx(1.0, rel=1e-4)
    assert (local_image.max(axis=2) > 0).mean() > 0.5                        # the area light lights the room
    room = s["values"]["room luminance"]
    assert room["lecture"] == 0 < room["local"] < room["path"]
    for start in ("Seen directly, the lamp", "With the lecture's emissive term", "The ceiling around the lamp"):
        assert claim_of(s, start)["holds"], start
    assert fig["caption"] in page


def test_q9_is_answered_for_the_lectures_model(written):
    """Q9: what does an emissive surface contribute in the local model, and does it light other surfaces?"""
    _, page, _ = written
    assert "lights no other surface" in page
    assert "every emitter lights the scene" in page          # what GI adds
    assert emission.LECTURE in page                          # the command that renders the lecture's model


def test_the_dry_pass_plans_emission(tmp_path, store):
    ctx = Context(tmp_path, DRAFT, store, dry=True)
    ctx.section = "emission"
    built = lecture.module("emission").build(ctx)
    assert ctx.planned and built.figures and not any(tmp_path.iterdir())


# -- §5 the moving eye -----------------------------------------------------------------------------

def test_the_highlight_moves_with_the_eye_and_the_diffuse_term_does_not(written):
    out, page, sections = written
    s = sections["phong"]
    fig = figure_of(s, "moving-eye")
    diffuse_a, diffuse_b, specular_a, specular_b = (_exr(out, p) for p in fig["panels"])
    tops = [np.array(np.unravel_index(np.argmax(y.sum(axis=2)), y.shape[:2])) for y in (specular_a, specular_b)]
    assert np.abs(tops[1] - tops[0]).max() >= 2               # the peak moved across the picture
    # the camera turned to the right (away from the light at x = −3): the highlight slides towards the light,
    # to the left of the picture's sphere, while the sphere stays centred
    assert tops[1][1] < tops[0][1]
    v = s["values"]["moving_eye"]
    c = claim_of(s, "The highlight moves with the eye")
    assert c["holds"] and v["peak moved deg"] > 5 and v["diffuse median change"] < v["pixel on sphere"]
    assert f"{v['peak moved deg']:.1f}°" in fig["caption"]
