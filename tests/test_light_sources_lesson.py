"""§7 light sources and §3's glass shadow: each claim checked against numbers computed here independently of the
code that makes it (geometry of the scenes, the plugins' closed forms), on small renders."""

import math

import numpy as np
import pytest

import mitsuba_scenes
import mitsuba_scenes.fog as fog_scene
from compare.image.pixels import luminance
from compare.lecture import figures, fog_figure, light_mixing, light_sources, quality, ray_casting
from compare.lecture.common import erode
from compare.lecture.context import Context
from compare.lecture.light_matter import GLASS, MIRROR
from compare.lecture.model import Section

SMALL = quality.Quality("test", 64, 2, 16, 16, 4, (1,))     # 64 px: the shadows are big enough to measure


@pytest.fixture(scope="module")
def ctx(tmp_path_factory, store):
    c = Context(tmp_path_factory.mktemp("lesson"), SMALL, store)
    c.section = "light-sources"
    return c


def _claim(section, start):
    return next(c for c in section.claims if c.text.startswith(start))


def _segment_hits_sphere(p, target, centre, radius, samples=400):
    """Brute force: any of ``samples`` points on the segment p → target lies inside the sphere."""
    s = (np.arange(samples) + 0.5) / samples
    x = p[..., None, :] + s[:, None] * (np.asarray(target) - p)[..., None, :]
    return np.any(np.linalg.norm(x - np.asarray(centre), axis=-1) < radius, axis=-1)


# -- several lights -----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mixing(ctx):
    s = Section("light-sources", 7, "t", [])
    light_mixing.add(ctx, s)
    lo = ctx.render(light_mixing.SCENE, "local")
    return s, lo.image, ctx.positions(light_mixing.SCENE)[0]


def test_hue_names_follow_the_colour_wheel():
    assert [light_mixing.hue_name(c) for c in ([1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1], [1, 0, 1])] == \
        list(light_mixing.HUES)
    assert light_mixing.hue([0.2, 0.2, 0.0]) == pytest.approx(60.0)


def test_the_blue_lights_shadow_is_red_plus_green_yellow(mixing):
    """Floor points that the ball hides from the blue light only (drawn from the scene's geometry, left of the
    box) receive red and green and no blue: the claim's colour and hue are those of these pixels."""
    s, image, p = mixing
    scene = mitsuba_scenes.build(light_mixing.SCENE)
    ball = (scene["ball"]["center"], scene["ball"]["radius"])
    pos = {c: scene[c]["position"] for c in ("red", "green", "blue")}
    floor = np.abs(np.nan_to_num(p[..., 1], nan=1.0)) < 1e-3
    left = np.nan_to_num(p[..., 0], nan=9.0) < -0.2                 # the box stands at x > 0.3
    q = np.nan_to_num(p)
    hidden = {c: _segment_hits_sphere(q, pos[c], *ball) for c in pos}
    region = erode(floor & left & hidden["blue"] & ~hidden["red"] & ~hidden["green"], 1)
    assert region.sum() >= 20
    r, g, b = image[region].astype(np.float64).mean(axis=0)
    assert b < 1e-6 and r > 0.01 and g > 0.01
    c = _claim(s, "Red + green light is yellow")
    assert c.holds and light_mixing.hue_name((r, g, b)) == "yellow"
    assert c.values["R"] == pytest.approx(r, rel=0.1) and c.values["G"] == pytest.approx(g, rel=0.1)


def test_each_single_shadow_is_the_complement_and_the_sum_clips(mixing, ctx):
    s, image, _ = mixing
    c = _claim(s, "Each coloured shadow is the complement")
    assert c.holds and "blue light's is yellow" in c.text and "red light's is cyan" in c.text
    # the bright panel is the same render with every light 16× as strong: light adds linearly
    bright = ctx.render(light_mixing.SCENE, "local", intensity=light_mixing.BRIGHT * 8.0).image
    assert np.allclose(bright, light_mixing.BRIGHT * image, rtol=1e-4, atol=1e-6)
    clip = _claim(s, "When lights add up past 1")
    assert clip.holds
    assert clip.values["all channels > 1"] > 0.2 and min(clip.values[k] for k in "RGB") > 1.0


def test_regions_pick_the_pixels_one_light_misses():
    """A synthetic image: channel c is light c; in the left half the blue light is blocked."""
    free = np.full((4, 4, 3), 0.5, np.float32)
    lit = free.copy()
    lit[:, :2, 2] = 0.0
    masks = light_mixing.regions(lit, free, np.ones((4, 4), bool))
    assert masks["shadow of blue"][:, :2].all() and not masks["shadow of blue"][:, 2:].any()
    assert masks["all three"][:, 2:].all() and not masks["shadow of red"].any()


# -- the spotlights -----------------------------------------------------------------------------------------
def test_spot_is_flat_in_its_beam_and_cosine_spot_is_cos_e(ctx):
    """spot / point on the floor against the angle from the axis, computed from the light's position:
    1 inside beam_width for Mitsuba's spot, cos^e φ for cosine_spot (local_shading/lights.py's definition)."""
    p, n = ctx.positions("light-types")
    point = luminance(ctx.render("light-types", "local", light="point").image)
    spot = luminance(ctx.render("light-types", "local", light="spot").image)
    cosine = luminance(ctx.render("light-types", "local", light="cosine_spot").image)
    light = np.array([2.0, 4.0, 3.0])                      # mitsuba_scenes.objects.light_by_type's position
    d = np.nan_to_num(p) - light
    phi = np.degrees(np.arccos(np.clip((d @ -light) / (np.linalg.norm(d, axis=2) * np.linalg.norm(light)), -1, 1)))
    lit = (point > 1e-3) & np.isfinite(p[..., 0]) & (np.abs(np.nan_to_num(p[..., 1], nan=1)) < 1e-3)
    e = mitsuba_scenes.build("light-types", light="cosine_spot")["light"]["exponent"]
    # a pixel's render averages its footprint, its position is one sample in it: compare robustly
    error = np.abs((cosine / np.where(lit, point, 1))[lit] - np.cos(np.radians(phi[lit])) ** e)
    assert np.median(error) < 1e-2 and np.percentile(error, 95) < 5e-2     # cos^15 φ is 0.1 off at 21°
    inner = lit & (phi < 23.0)
    assert inner.sum() > 50 and np.median(np.abs(spot[inner] / point[inner] - 1)) < 1e-4
    floor = lit
    v = {k: light_sources.falloff_shares(img[..., None].repeat(3, 2), point[..., None].repeat(3, 2), floor)
         for k, img in (("spot", spot), ("cosine_spot", cosine))}
    assert v["spot"]["full"] > 0.3 > 0.05 > v["cosine_spot"]["full"]


# -- the fog figure -----------------------------------------------------------------------------------------
def test_cone_mask_is_the_spotlights_cone():
    """A ray ending on the axis crosses the cone; one ending far off it, whose segment stays outside, does not."""
    lamp, target = np.array(fog_scene.LAMP), np.array(fog_scene.TARGET)
    camera = np.array(fog_scene.CAMERA)
    p = np.array([[target, [1.9, 0.0, 1.9]]], np.float64)
    mask = fog_figure.cone_mask(p)
    assert mask.tolist() == [[True, False]]
    # the half-intensity angle is φ½ = arccos(0.5^(1/e)) of the scene's exponent
    assert fog_figure.cone_angle() == pytest.approx(math.degrees(math.acos(0.5 ** (1 / fog_scene.CONE["exponent"]))))
    assert np.linalg.norm(camera - lamp) > 0


def test_the_missing_light_share_is_the_pixels_share_for_an_even_haze():
    """The claim's rule must fail where a constant is all that is missing: equal shares."""
    mask = np.zeros((10, 10), bool)
    mask[:3] = True
    v = fog_figure.shares(np.full((10, 10, 3), 0.2, np.float32), mask)
    assert v["missing light in the cone"] == pytest.approx(v["pixels in the cone"]) == pytest.approx(0.3)


def test_the_fog_figures_scale_and_claim(ctx, monkeypatch):
    """One outlier 1000× the rest no longer sets the colour bar; on the draft render the light still missing
    after the fit is in the lit cone (the claim holds), volpath's noise is measured from its halves."""
    missing = np.full((20, 20, 3), 0.1, np.float32)
    missing[3, 4] = 100.0
    top = fog_figure._draw(ctx.path("fog-test.png"), {"a": missing, "b": missing, "c": missing}, missing)
    assert top == pytest.approx(0.1, rel=1e-3)
    s = Section("light-sources", 7, "t", [])
    fog_figure.add(ctx, s)
    c = _claim(s, "A constant fog colour cannot draw the beam")
    assert c.holds, c.values
    v = s.values["fog"]
    assert 0 < v["after fit"] < v["missing"] and 0 < v["noise"] < 1.0
    assert f"{100 * v['noise']:.1f} % of its mean brightness" in s.figures[-1].caption


# -- the irradiance plot ------------------------------------------------------------------------------------
def test_irradiance_plot_has_plain_ticks(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(figures, "save", lambda fig, png, formats: seen.setdefault("fig", fig) and [png])
    d = np.array([0.5, 1.0, 2.0, 4.0])
    figures.irradiance(tmp_path / "i.png", (d, (0.5 / d) ** 2), (np.array([0.0, 10.0]), np.array([1.0, 0.98])))
    ax = seen["fig"].axes[0]
    ax.figure.canvas.draw()
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.5", "1", "2", "4"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["1", "1/4", "1/16", "1/64"]


# -- §3: the glass ball's shadow ----------------------------------------------------------------------------
def test_behind_sphere_is_the_segments_crossing():
    p = np.array([[[1.0, 0.0, 0.4], [4.0, 0.0, 4.0], [1.0, 2.0, 0.4]]])
    got = ray_casting.behind_sphere(p, (1.0, 4.0, 0.4), *GLASS)
    assert got.tolist() == [[True, False, False]]        # below the ball; far aside; above it (light side)
    assert got.tolist() == _segment_hits_sphere(p, (1.0, 4.0, 0.4), *GLASS).tolist()


def test_whitteds_glass_shadow_is_black_and_paths_is_not(store, tmp_path):
    ctx = Context(tmp_path, SMALL, store)
    ctx.section = "ray-casting"
    scene = "mirror-and-glass"
    p, _ = ctx.positions(scene)
    whitted, reference = ctx.render(scene, "whitted"), ctx.reference(scene)[0]
    s = Section("ray-casting", 3, "t", [])
    ray_casting._glass_shadow(ctx, s, scene, whitted, reference, p)
    c = s.claims[-1]
    assert c.holds, c.values
    light = mitsuba_scenes.build(scene)["light"]["position"]
    q = np.nan_to_num(p)
    shade = erode((np.abs(np.nan_to_num(p[..., 1], nan=1)) < 1e-3) & _segment_hits_sphere(q, light, *GLASS) \
        & ~_segment_hits_sphere(q, light, *MIRROR), 1)
    assert shade.sum() > 20
    assert luminance(whitted.image)[shade].max() == 0.0                 # no light at all through the glass
    assert luminance(reference.image)[shade].mean() > 0.01               # the path tracer's bounced light


# -- extinction ---------------------------------------------------------------------------------------------
def test_haze_path_is_lamp_to_surface_to_camera_less_the_housing():
    lamp, camera = np.array(fog_scene.LAMP), np.array(fog_scene.CAMERA)
    on_housing = lamp + [fog_scene.HOUSING, 0, 0]
    p = np.array([[[0.3, 0.0, -0.4], on_housing]])
    d = fog_figure.haze_path(p)
    expected = np.linalg.norm(p[0, 0] - camera) + np.linalg.norm(p[0, 0] - lamp) - fog_scene.HOUSING
    assert d[0, 0] == pytest.approx(expected) and np.isnan(d[0, 1])


def test_transmittance_bins_recover_sigma_t_from_an_exact_exponential():
    rng = np.random.default_rng(1)
    d = rng.uniform(2, 6, (30, 30))
    clear = np.repeat(rng.uniform(0.2, 1.0, (30, 30, 1)), 3, axis=2)
    hazy = clear * np.exp(-0.3 * d)[..., None]
    assert fog_figure.transmittance_bins(hazy, clear, d)["sigma_t"] == pytest.approx(0.3, rel=2e-3)   # bins: Jensen


def test_volpaths_absorbing_haze_fades_as_beer_lambert(ctx):
    """Mitsuba's volpath (not our code) with an absorbing haze: the fitted σ_t is the scene's density."""
    s = Section("light-sources", 7, "t", [])
    fog_figure.add_extinction(ctx, s)
    c = _claim(s, "An object seen through a haze fades")
    assert c.holds, c.values
    assert c.values["scene"] == 0.25
