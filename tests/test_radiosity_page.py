"""The report's radiosity section (compare/lecture/radiosity_method.py), built once at draft quality:
every caption is the sentence its numbers support, and the numbers are the renders' own."""

import numpy as np
import pytest

from compare import metrics
from compare.engine.store import Store
from compare.lecture import global_local, patch_mesh, quality, radiosity_method as rm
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
                                   "The form factors' noise is below", "The two ladders agree rung by rung"])
def test_each_claim_holds_at_draft_and_its_caption_says_so(built, start):
    """The predicate holds on the measured values, and the page shows the claim's own sentence."""
    _, s = built
    c = _claim(s, start)
    assert c.holds, (c.rule, c.values)
    assert c.sentence == c.text
    if not start.startswith("The form factors"):     # that one is a number of the section, not a figure's caption
        assert any(c.text in f.caption for f in s.figures), start


def test_bleeding_is_red_over_green_on_the_face_and_local_stays_neutral(built):
    """The red wall's light: radiosity's and path's red excess (R − G, in path's luminance) on the box's side
    agree, and local's is a small fraction of it (at draft size a few lit edge pixels join the face)."""
    _, s = built
    excess = s.values["bleeding"]
    assert 0 <= excess["local"] < 0.15 * excess["path"]
    assert excess["path"] > 1.0 and abs(excess["radiosity"] / excess["path"] - 1) < 0.15


def test_bleeding_on_a_face_local_leaves_black_is_measured_without_a_runtime_warning(store):
    """At 96 px the eroded face is seen whole: local leaves it exactly black (it faces away from the light),
    where R/G was 0/0 ("invalid value encountered in scalar divide"). Under warnings as errors the default
    radiosity render and the claim run through; local's red excess is 0 and the claim holds."""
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
    (c,) = s.claims
    assert c.values["pixels"] >= 8 and c.values["local red excess"] == 0.0
    assert c.holds, c.values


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
