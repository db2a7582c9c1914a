"""The report's radiosity section (compare/lecture/radiosity_method.py), built once at draft quality:
every caption is the sentence its numbers support, and the numbers are the renders' own."""

import numpy as np
import pytest

from compare import metrics
from compare.engine.store import Store
from compare.lecture import global_local, patch_mesh, quality, radiosity_method as rm
from compare.image.io import read_exr
from compare.lecture.claims import fmt
from compare.lecture.common import ball, erode
from compare.lecture.context import Context


@pytest.fixture(scope="module")
def built(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("radiosity-page")
    ctx = Context(out, quality.get("draft"), store)
    ctx.section = "radiosity"
    return ctx, rm.build(ctx)


def _claim(section, start):
    found = [c for c in section.claims if c.text.startswith(start)]
    assert len(found) == 1, start
    return found[0]


@pytest.mark.parametrize("start", ["Radiosity shows colour bleeding", "On a diffuse scene radiosity is nearly exact",
                                   "Radiosity cannot show a mirror", "Nor a highlight", "Finer patches, smaller error",
                                   "The balls' shadows on the floor are blocky",
                                   "The form factors' noise is below", "The two ladders agree rung by rung"])
def test_each_claim_holds_at_draft_and_its_caption_says_so(built, start):
    """The predicate holds on the measured values, and the page shows the claim's own sentence."""
    _, s = built
    c = _claim(s, start)
    assert c.holds, (c.rule, c.values)
    assert c.sentence == c.text
    if not start.startswith("The form factors"):     # that one is a number of the section, not a figure's caption
        assert any(c.text in f.caption for f in s.figures), start


def _face_and_images(ctx, stems, scene):
    name, params = scene
    spec = ctx.spec(name, **params)
    images = {m: read_exr(ctx.folder() / f"{stem}.exr") for m, stem in stems.items()}
    return spec, images


def test_bleeding_and_the_local_face_follow_the_images(built):
    """Recomputed from the shown EXRs: radiosity's and path's R/G on the box's side; local's light there decides
    'black' (a 0/0 R/G is undefined, never NaN on the page) or 'lit but not tinted'."""
    ctx, s = built
    spec, images = _face_and_images(ctx, {"local": "box-local", "radiosity": "box-radiosity", "path": "box-path"},
                                    rm.SCENE)
    p, n = ctx.positions(spec)
    with np.errstate(invalid="ignore"):
        side = (n[:, :, 0] < -0.5) & (p[:, :, 0] < 0.9) & (p[:, :, 1] > -0.98)
    region = erode(side, 1) if erode(side, 1).sum() >= 8 else side
    mean = {m: im[region].astype(np.float64).mean(axis=0) for m, im in images.items()}
    y = {m: float(metrics.luminance(c[None, None, :])[0, 0]) for m, c in mean.items()}
    rg = {m: c[0] / c[1] for m, c in mean.items() if m != "local"}
    bleeding = _claim(s, "Radiosity shows colour bleeding")
    assert bleeding.holds == (rg["radiosity"] > 1.15 and abs(rg["radiosity"] / rg["path"] - 1) < 0.15)
    assert f"R/G {fmt(rg['radiosity'])}" in bleeding.sentence and "white" not in bleeding.sentence
    local = _claim(s, "Local illumination leaves that face black")
    assert local.holds == (y["local"] < 0.05 * y["path"])
    assert f"{100 * y['local'] / y['path']:.1f} % of path's light" in local.sentence
    assert all(np.isfinite(v) for c in s.claims for v in c.values.values())
    assert any(local.sentence in f.caption for f in s.figures)


def test_the_black_mirror_is_measured_on_the_ball_and_its_rim_explained(built):
    """The mirror ball under radiosity, from the shown EXR: its median pixel is black, and the pixels that are
    not lie at the rim (radiosity's ball of patches is a polygon inside the round silhouette)."""
    ctx, s = built
    spec, images = _face_and_images(ctx, {"radiosity": "mirror-radiosity", "path": "mirror-path"}, rm.MIRROR)
    p, _ = ctx.positions(spec)
    mirror = erode(ball(p, (-1.0, 0.8, 0.0), 0.8), 1)
    y = {m: metrics.luminance(im)[mirror] for m, im in images.items()}
    c = _claim(s, "Radiosity cannot show a mirror")
    assert c.values["radiosity median"] == pytest.approx(float(np.median(y["radiosity"])), abs=1e-7)
    black = y["radiosity"] < 0.01 * y["path"].mean()
    assert c.values["black share"] == pytest.approx(black.mean())
    assert f"{100 * black.mean():.0f} % of its pixels" in c.sentence
    assert np.median(y["radiosity"]) < 0.01 * y["path"].mean()       # black: the caption's word, measured
    others = ~black
    if others.any():                                                   # where the rest lie, in words
        rows, cols = np.nonzero(mirror)
        radius = np.hypot(rows - rows.mean(), cols - cols.mean()) / np.sqrt(mirror.sum() / np.pi)
        at_rim = (radius[others] > rm.RIM).mean()
        assert ("All of the others" if at_rim >= 0.995 else f"{100 * at_rim:.0f} % of the others") in c.sentence
        assert f"({100 * others.mean():.0f} % of the ball)" in c.sentence


def test_bleeding_on_a_face_local_leaves_black_is_measured_without_a_runtime_warning(store):
    """At 96 px the eroded face is seen whole: local leaves it exactly black (it faces away from the light),
    where R/G was 0/0 ("invalid value encountered in scalar divide"). Under warnings as errors the default
    radiosity render and the claims run through; local's light there is 0 and both claims hold."""
    import warnings
    from compare.lecture.model import Section
    ctx = Context(store.root.parent / "bleeding-page", quality.get("draft"), store)
    ctx.section = "radiosity"
    spec = ctx.spec(rm.SCENE[0], long_side=96, **rm.SCENE[1])
    s = Section("radiosity", "9b", "radiosity", [])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        renders = {"local": ctx.render(spec, "local"), "radiosity": ctx.render(spec, "radiosity", rm.RADIOSITY_SPP),
                   "path": ctx.render(spec, "path", 256)}
        rm._bleeding(ctx, s, spec, renders, 0.0)
    bleeding, local = s.claims
    assert bleeding.values["pixels"] >= 8 and local.values["local"] == 0.0
    assert bleeding.holds, bleeding.values
    assert local.holds, local.values


def test_ladder_numbers_are_the_stores_renders_and_rung_zero_is_the_emitter_alone(built, store):
    """Each rung's energy is the mean luminance of the very render; with 0 iterations radiosity holds only
    E (the light seen), which path with max_depth 1 shows exactly: the two agree to 1e-4."""
    ctx, s = built
    spec = ctx.spec(rm.SCENE[0], **rm.SCENE[1])
    spp = max(ctx.quality.ladder_spp, rm.RADIOSITY_SPP)
    for k in (0, rm.LADDER - 1):
        r = store.render(spec, f"radiosity:iterations={k},tolerance=0,adaptive=0", spp, 0)
        assert s.values["ladder"]["radiosity"][k] == pytest.approx(float(metrics.luminance(r.image).mean()), rel=1e-6)
    energies = s.values["ladder"]
    assert energies["radiosity"][0] == pytest.approx(energies["path"][0], rel=1e-4)
    added = np.diff(energies["radiosity"])
    assert np.all(added > 0) and np.all(added[1:] < added[:-1])     # each bounce adds less than the one before


def test_wireframe_has_more_edges_on_a_finer_mesh_and_is_kept_in_the_store(built, store):
    """The fine mesh's wireframe marks more pixels than the coarse one's; a second call reads it back equal."""
    ctx, s = built
    spec = ctx.spec(rm.SCENE[0], **rm.SCENE[1])
    scale = max(1, -(-rm.WIRE_SIDE // ctx.quality.long_side))
    coarse, fine = (patch_mesh.edges(ctx, spec, m, scale) for _, m in rm.MESHES[:2])
    assert coarse.shape == fine.shape == (40 * scale, 40 * scale)
    assert 2 * coarse.sum() < fine.sum()
    again = patch_mesh.edges(Context(ctx.out, ctx.quality, Store(store.root)), spec, rm.MESHES[0][1], scale)
    assert np.array_equal(again, coarse)
    patches = [m["patches"] for m in s.values["meshes"]]
    assert patches[0] < patches[1]


def test_tradeoff_shows_radiosity_one_point_per_mesh_in_the_order_of_time(built):
    """global-vs-local: radiosity's points are its meshes (not spp values), sorted by seconds."""
    ctx, _ = built
    spec = ctx.spec(rm.SCENE[0], **rm.SCENE[1])
    reference, _ = ctx.reference(spec)
    points = global_local._points(ctx, spec, "radiosity", reference)
    assert len(points) == len(rm.MESHES)
    assert [p[0] for p in points] == sorted(p[0] for p in points)
    errors = sorted(v["relmse"] for v in built[1].values["meshes"])
    assert sorted(p[1] for p in points) == pytest.approx(errors, rel=1e-6)


def test_the_smeared_floor_shadows_state_the_solves_patch_side(built):
    """REVIEW3 B3 #8: the patch side the caption states is the radiosity render's own record."""
    ctx, s = built
    spec = ctx.spec(rm.MIRROR[0], **rm.MIRROR[1])
    render = ctx.render(spec, "radiosity", max(ctx.quality.spp, rm.RADIOSITY_SPP))
    c = _claim(s, "The balls' shadows on the floor are blocky")
    side = render.provenance["integrator"]["patch_size"]
    assert c.values["patch side"] == pytest.approx(side) and f"edges longer than {side:.2f}" in c.sentence
    assert c.holds == (side > 0.1 * rm.BALL_RADIUS)


def test_the_adaptive_caption_names_its_first_uniform_mesh_and_passes(built):
    """REVIEW3 B3 #8: the adaptive mesh's caption states the first (uniform) mesh and the passes the render
    recorded, and that it grew."""
    ctx, s = built
    c = _claim(s, "Finer patches, smaller error")
    assert "split only where" not in c.sentence
    assert f"uniform mesh of {int(c.values['first mesh'])} patches" in c.sentence
    assert c.values["patches adaptive"] > c.values["first mesh"] > 0 and c.values["passes"] >= 1
