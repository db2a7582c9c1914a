"""The gap, path by path (compare/studies/light_paths.py): which classes each method renders, measured,
and the missing light split by class, the parts adding up to the whole within the stated noise."""

import json

import numpy as np
import pytest

from compare import metrics
from compare.cli import main
from compare.engine.reference import reference
from compare.engine.render import SceneSpec
from compare.studies import comparison, light_paths as lp
from global_shading.lightpaths import classes as lc

RES, SPP, REF_SPP = "32", 16, 64


@pytest.fixture(scope="module")
def cornell(store):
    spec = SceneSpec.of("cornell-box", resolution=RES)
    return spec, reference(store, spec, REF_SPP, 0), lp.class_reference(store, spec, REF_SPP, 0)


@pytest.fixture(scope="module")
def mirrors(store):
    spec = SceneSpec.of("mirror-and-glass", resolution=RES)
    return spec, reference(store, spec, REF_SPP, 0), lp.class_reference(store, spec, REF_SPP, 0)


def _verdicts(store, scene, method, spp=SPP):
    spec, _, cref = scene
    return lp.explained(cref, store.render(spec, method, spp, 0).image).verdict


def test_fit_recovers_known_fractions_of_synthetic_classes():
    """An image made of 1 × A + 0 × B + 0.5 × C (plus noise): e = 1, 0, 0.5 within 3 standard errors,
    and the verdicts renders / misses / partly."""
    rng = np.random.default_rng(1)
    truth = {n: rng.uniform(0.0, 1.0, (24, 24, 3)).astype(np.float32) for n in ("a", "b", "c")}
    noisy = lambda: {n: (v * rng.uniform(0.5, 1.5, v.shape)).astype(np.float32) for n, v in truth.items()}
    half_a, half_b = noisy(), noisy()
    mean = {n: (half_a[n] + half_b[n]) / 2 for n in truth}
    chosen = tuple(lc.LightClass(n, n, "LE") for n in truth)
    ref = lp.ClassReference(chosen, sum(mean.values()), mean, half_a, half_b, 2, 0.0)
    image = truth["a"] + 0.5 * truth["c"] + rng.normal(0.0, 0.05, truth["a"].shape)
    fit = lp.explained(ref, image)
    for name, e in (("a", 1.0), ("b", 0.0), ("c", 0.5)):
        assert abs(fit.fraction[name] - e) < 3 * fit.error[name], (name, fit.fraction[name], fit.error[name])
    assert fit.verdict == {"a": "renders", "b": "misses", "c": "partly"}


def test_cornell_box_local_renders_emitters_and_direct_only_path_all(store, cornell):
    local = _verdicts(store, cornell, "local")
    assert local == {"emitters": "renders", "direct": "renders", "indirect": "misses",
                     "caustics": "not in the scene", "mirrors": "not in the scene", "rest": "not in the scene"}
    path = _verdicts(store, cornell, "path")
    assert [path[n] for n in ("emitters", "direct", "indirect")] == ["renders"] * 3
    radiosity = _verdicts(store, cornell, "radiosity")     # radiosity is L D* E
    assert radiosity["direct"] == radiosity["indirect"] == "renders"


def test_mirror_and_glass_local_misses_mirrors_and_caustics_whitted_sees_mirrors_path_all(store, mirrors):
    local = _verdicts(store, mirrors, "local")
    assert local["direct"] == "renders"
    assert local["mirrors"] == local["caustics"] == "misses"
    # at 32 px the indirect light of this scene is a sliver, nearly collinear with 'rest': its e (0.008 ± 0.37,
    # standard errors clustered by pixel) rules out neither 0 nor 1
    assert local["indirect"] in ("misses", "too little to tell")
    whitted = _verdicts(store, mirrors, "whitted")       # L[DG]S*E: some of L.*SE, no caustics
    assert whitted["direct"] == "renders" and whitted["caustics"] == "misses"
    assert whitted["mirrors"] in ("partly", "renders")
    path = _verdicts(store, mirrors, "path")
    assert path["direct"] == path["mirrors"] == path["caustics"] == "renders"
    assert not {"misses", "partly"} & set(path.values()), path


@pytest.mark.parametrize("scene", ["cornell", "mirrors"])
def test_local_missing_light_is_the_classes_it_misses_within_the_stated_noise(store, scene, request):
    spec, ref, cref = request.getfixturevalue(scene)
    split = lp.split_missing("local", cref, ref, store.render(spec, "local", SPP, 0).image)
    missed = [n for n, v in split.explained.verdict.items() if v == "misses"]
    assert missed and sum(split.parts[n] for n in missed) == pytest.approx(sum(split.shares[n] for n in missed))
    assert split.adds_up, (split.missing, split.parts, split.other, split.sigma)
    assert split.sigma < 0.05
    # light the classes cannot hold (a third more direct light than there is) shows up as "other"
    bright = lp.split_missing("bright", cref, ref, 1.3 * store.render(spec, "local", SPP, 0).image)
    assert bright.explained.verdict["direct"] == "partly" and bright.other < 0 and not bright.adds_up


def test_compare_classes_json_and_table(tmp_path, capsys, cache_dir):
    code = main(["compare", "cornell-box", "--res", RES, "--spp", str(SPP), "--ref-spp", str(REF_SPP),
                 "--classes", "--json", "--out", str(tmp_path), "-q", "--cache", str(cache_dir)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    split = data["light_paths"]
    assert [c["name"] for c in split["classes"]] == lc.names()
    assert sum(c["share"] for c in split["classes"]) == pytest.approx(1.0, abs=0.02)
    local = next(m for m in split["methods"] if m["method"] == "local")
    row = next(r for r in data["rows"] if r["method"] == "local")
    assert local["missing"] == pytest.approx(row["missing_energy"], rel=1e-9)
    assert sum(local["parts"].values()) + local["other"] == pytest.approx(local["missing"], abs=1e-12)
    assert local["sentence"].startswith(f"local misses {100 * local['missing']:.1f} % = ")
    code = main(["compare", "cornell-box", "--res", RES, "--spp", str(SPP), "--ref-spp", str(REF_SPP),
                 "--classes", "--out", str(tmp_path), "-q", "--cache", str(cache_dir)])
    assert code == 0 and "indirect" in capsys.readouterr().out


def test_classes_that_do_not_partition_are_refused_before_rendering():
    with pytest.raises(lp.InputError, match="partition all light"):
        comparison.plan("lit-plane", ["local"], 1, 2, 0, ["mse"], 0.01, {"resolution": "8"}, classes="LE; L.*E")


@pytest.fixture(scope="module")
def section(store, tmp_path_factory):
    from compare import lecture
    from compare.lecture import path_by_path
    out = tmp_path_factory.mktemp("report")
    patch = pytest.MonkeyPatch()
    patch.setattr(path_by_path, "SCENES", ("cornell-box",))
    patch.setattr(path_by_path, "METHODS", ("local", "path"))
    try:
        built, _ = lecture.build(out, "draft", ["path-by-path"], store, progress=False)
    finally:
        patch.undo()
    return out, built[0]


def test_path_by_path_section_comes_after_global_vs_local():
    from compare import lecture
    ids = list(lecture.SECTIONS)
    assert ids.index("path-by-path") == ids.index("global-vs-local") + 1


def test_path_by_path_section_measures_and_its_captions_hold(section, store):
    from compare.image.io import read_exr
    from compare.lecture import quality
    out, s = section
    scene = s.values["scenes"]["cornell-box"]
    assert scene["rendered"]["local"]["verdict"]["indirect"] == "misses"
    assert scene["rendered"]["path"]["verdict"]["indirect"] == "renders"
    assert all(c.holds for c in s.claims), [(c.text, c.values) for c in s.claims]
    decomposed = next(c for c in s.claims if c.text.startswith("local misses"))
    v = decomposed.values
    assert v["sum of the parts"] + v["other"] == pytest.approx(v["missing"], abs=1e-12)
    assert v["sum of the parts"] == pytest.approx(scene["shares"]["indirect"])      # local misses the indirect class
    # the class images on the page add up to the path-traced reference (path's draws, sorted by class)
    q = quality.get("draft")
    res = "x".join(map(str, q.resolution("cornell-box")))
    ref = reference(store, SceneSpec.of("cornell-box", resolution=res), q.ref_spp, 0)
    total = sum(read_exr(out / "path-by-path" / f"cornell-box-{n}.exr").astype(np.float64) for n in lc.names())
    assert np.allclose(total, ref.image, rtol=1e-4, atol=1e-5)
    assert (out / "path-by-path" / "class-shares.png").is_file()
    assert s.values["headline"] == f"cornell-box: {decomposed.text[:-1]}"
    assert ("cornell-box: local (ray casting) renders", "emitters ✓  direct ✓  indirect ✗") == s.numbers[0][:2]


def test_the_lamp_share_is_said_to_be_the_lamps_own_pixels(section, store):
    """The bar's first share ('lamp seen directly', LE) is the lamp's own pixels: recomputed from the page's LE
    image and the emitter mask (depth:1), its light lies on the pixels that see the lamp and their neighbours;
    the sentence's arithmetic (share of all the light → share of the reflected light) is the section's numbers;
    it is said under the bar chart, whose legend names it so."""
    from compare.image.io import read_exr
    from compare.lecture import path_by_path, quality
    from compare.lecture.context import Context
    out, s = section
    c = next(c for c in s.claims if c.rule.startswith(path_by_path.LAMP_RULE))
    ctx = Context(out, quality.get("draft"), store)
    lamp = ctx.emitters(ctx.spec("cornell-box"))
    y = metrics.luminance(read_exr(out / "path-by-path" / "cornell-box-emitters.exr").astype(np.float64))
    near = path_by_path._grown(lamp)
    assert c.values["its light on the lamp's pixels"] == pytest.approx(y[near].sum() / y.sum(), rel=1e-5)
    assert c.holds == (y[near].sum() / y.sum() >= path_by_path.ON_LAMP
                       and s.values["scenes"]["cornell-box"]["rendered"]["local"]["verdict"]["emitters"] == "renders")
    share, missing = c.values["lamp seen directly (share of the light)"], c.values["local misses (of all the light)"]
    assert share == pytest.approx(s.values["scenes"]["cornell-box"]["shares"]["emitters"])
    assert missing == pytest.approx(s.values["scenes"]["cornell-box"]["split"]["missing"])
    assert f"{100 * missing / (1 - share):.0f} % of the {100 * (1 - share):.0f} % that surfaces reflect" in c.sentence
    bar = next(f for f in s.figures if f.id == "class-shares")
    assert c.sentence in bar.caption and path_by_path.LEGEND["emitters"] == "lamp seen directly (LE)"


def test_research_report_has_a_column_per_class_as_tidy_metric_rows(tmp_path, cache_dir, capsys):
    import csv
    out = tmp_path / "research"
    code = main(["research", "--scenes", "cornell-box", "--methods", "local,path", "--res", RES, "--spp", str(SPP),
                 "--ref-spp", str(REF_SPP), "--classes", "--out", str(out), "--cache", str(cache_dir), "-q"])
    capsys.readouterr()
    assert code == 0
    with open(out / "tables.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    value = {(r["method"], r["metric"]): float(r["value"]) for r in rows}
    for method in ("local", "path"):
        shares = [value[(method, f"share_{n}")] for n in lc.names()]
        assert sum(shares) == pytest.approx(1.0, abs=0.02)
    # the same numbers as compare --classes: local misses exactly the indirect class
    assert value[("local", "missing_indirect")] == pytest.approx(value[("local", "share_indirect")])
    assert value[("local", "missing_direct")] == 0.0
    assert set(rows[0]) == {"scene", "method", "metric", "value", "plus_minus", "spp", "seconds", "note"}


def test_lightpaths_show_one_class_or_all_but_one(store):
    """The explorer's class picker: show=NAME is that class's AOV, show=-NAME the image minus it."""
    from compare.engine.methods import parse
    spec = SceneSpec.of("cornell-box", resolution="16")
    full = store.render(spec, "lightpaths", 4, 3)
    one = store.render(spec, parse({"name": "lightpaths", "show": "indirect"}), 4, 3)
    others = store.render(spec, parse({"name": "lightpaths", "show": "-indirect"}), 4, 3)
    indirect = lc.class_images(full.aovs)["indirect"]
    assert indirect.sum() > 0.1 * full.image.sum()
    assert np.allclose(one.image, indirect, rtol=1e-5, atol=1e-6)
    assert np.allclose(others.image, full.image - indirect, rtol=1e-4, atol=1e-5)
    assert np.array_equal(one.aovs["indirect.R"], full.aovs["indirect.R"])       # the AOVs hold every class
    with pytest.raises(lp.InputError, match="no class 'bleeding'"):
        parse({"name": "lightpaths", "show": "bleeding"})


def test_explorer_offers_a_class_picker_whose_every_choice_is_a_valid_method():
    from compare.engine.methods import parse
    from compare.explore.http import scenes_payload
    choices = scenes_payload()["methods"]["lightpaths"]["options"]["show"]["choices"]
    assert choices[0] == "all" and set(lc.names()) < set(choices) and "-indirect" in choices
    for choice in choices:
        parse({"name": "lightpaths", "show": choice})


def test_explorer_pane_shows_all_light_but_one_class(tmp_path):
    """A pane with `lightpaths:show=-indirect` shows the image without the indirect class: its pixels are
    those of an independent render (the explorer changes only what it is given)."""
    import base64
    import io
    from PIL import Image
    from starlette.testclient import TestClient
    import mitsuba_scenes
    from compare.engine.render import render_loaded
    from compare.explore.app import create_app
    from compare.image.io import PNG_LEVELS
    from compare.image import display
    view = {"scene": "cornell-box", "params": {"resolution": 16}, "methods": ["lightpaths:show=-indirect", "path"],
            "spp": 4, "max_spp": 8}
    with TestClient(create_app(tmp_path)) as client:
        r = client.post("/api/render", json={**view, "pane": "a", "seed": 0})
    assert r.status_code == 200, r.text
    shown = np.array(Image.open(io.BytesIO(base64.b64decode(r.json()["png"]))).convert("RGB"))
    spec = SceneSpec.of("cornell-box", resolution=16)
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", **dict(spec.params)))
    full = render_loaded(scene, spec, "lightpaths", 4, 0)
    without = full.image - lc.class_images(full.aovs)["indirect"]
    expected = (display.encode(without, display.Display()) * PNG_LEVELS + 0.5).astype(np.uint8)
    assert np.abs(shown.astype(int) - expected).max() <= 1
    assert not np.array_equal(shown, (display.encode(full.image, display.Display()) * PNG_LEVELS + 0.5).astype(np.uint8))
