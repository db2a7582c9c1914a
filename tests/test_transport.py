"""The lecture's forward / backward / bidirectional page (compare/lecture/transport.py).

Each sentence is recomputed here from the images the page shows (their EXRs) and checked against
what the page says; the equal-time calibration is checked on a synthetic cost model (no timing
assertion on this machine's clock: measured times only decide which sentence is shown, and that is
checked); the section builds inside the report and through ``lightgap figure``."""

import html
import json
import math
import types
from html.parser import HTMLParser

import numpy as np
import pytest

from compare import lecture, metrics
from compare.cli import main
from compare.engine.render import Render, SceneSpec
from compare.image.io import read_exr
from compare.lecture import equal_time, report, transport, transport_claims
from compare.lecture.claims import fmt
from compare.lecture.context import Context


# -- the calibration, on a cost model we know ---------------------------------------------------------

def test_cost_separates_the_fixed_cost_and_one_stalled_render_moves_it_little():
    a, b = 1.1, 0.03                                   # bdpt-like: a large fixed cost, a small cost per sample
    points = [(spp, a + b * spp) for spp in (1, 4, 16, 64)]
    assert equal_time.cost(points) == pytest.approx((a, b), rel=1e-9)
    stalled = points[:2] + [(16, 2.0 * (a + b * 16))] + points[3:]      # the machine stalled one render
    fa, fb = equal_time.cost(stalled)
    assert fb == pytest.approx(b, rel=0.35) and fa == pytest.approx(a, rel=0.35)
    # the fitted line's b (least squares) is pulled much further by the same stall
    assert abs(np.polyfit([p[0] for p in stalled], [p[1] for p in stalled], 1)[0] - b) > abs(fb - b)
    # no positive slope: the fixed cost cannot be told apart, b = t/N of the largest render
    assert equal_time.cost([(1, 0.3), (4, 0.2)]) == pytest.approx((0.0, 0.05))


def test_equal_time_counts_samples_and_scales_by_relmse_times_t():
    assert equal_time.spp_for(0.03, 0.6) == 20 and equal_time.spp_for(1.0, 0.6) == 1
    assert equal_time.spp_for(1e-9, 1.0, 64) == 64
    # an unbiased estimator: relMSE = c / N -> relMSE · (b N) is the same at every N
    c, per = 0.8, 0.01
    assert equal_time.error_at(c / 4, per * 4, 0.6) == pytest.approx(equal_time.error_at(c / 64, per * 64, 0.6))
    assert equal_time.within(0.66, 0.6, 1.2) and not equal_time.within(0.8, 0.6, 1.2)


class CostModel:
    """A stand-in for the lecture Context: seconds = fixed + per_spp · spp (× a deterministic jitter), plus
    a compile cost the first time a method renders at an spp (what ptracer does), for the warm-up to absorb."""

    def __init__(self, costs, compile_s=0.5, jitter=0.0):
        self.costs, self.compile_s, self.jitter = costs, compile_s, jitter
        self.dry, self.compiled, self.calls = False, set(), 0
        self.store = types.SimpleNamespace(metrics_root=None)      # no render store: metrics are not remembered

    measured = Context.measured        # the real pass's: compute what is asked

    def render(self, spec, method, spp, seed=0):
        self.calls += 1
        name = method.split(":")[0]
        fixed, per_spp = self.costs[name]
        seconds = fixed + per_spp * spp
        seconds *= 1.0 + self.jitter * math.sin(7.0 * self.calls)      # deterministic +-jitter
        if (name, spp) not in self.compiled:
            self.compiled.add((name, spp))
            seconds += self.compile_s
        return Render(np.zeros((1, 1, 3), np.float32), {}, seconds, spp, seed, {})


COSTS = {"path": (0.01, 0.003), "ptracer": (0.02, 0.004), "bdpt": (0.15, 0.03)}


@pytest.mark.parametrize("jitter", [0.0, 0.15])
def test_equal_time_spp_gives_each_method_the_budget_of_samples(jitter):
    budget = transport.BUDGETS["standard"]
    ctx = CostModel(COSTS, jitter=jitter)
    for method, (fixed, per_spp) in COSTS.items():
        rows = transport._ladder(ctx, None, method, budget)
        assert [r["spp"] for r in rows][:3] == [1, 4, 16]
        render, (a, b), _ = transport._equal_time(ctx, None, method, rows, budget)
        # the warm-ups took every 0.5 s compile: none of it entered the cost model
        assert b == pytest.approx(per_spp, rel=0.35) and a == pytest.approx(fixed, abs=0.05)
        # the samples fill the budget; the fixed cost is apart (bdpt's 0.15 s would eat a quarter of it)
        assert equal_time.within(per_spp * render.spp, budget.seconds, 1.35), (method, render.spp)


# -- the section at draft quality ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def built(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("transport")
    sections, _ = lecture.build(out, "draft", ["transport"], store, progress=False)
    return out, sections[0]


def _claim(section, start):
    found = [c for c in section.claims if c.text.startswith(start) or (c.otherwise or "").startswith(start)]
    assert len(found) == 1, (start, [c.text for c in section.claims])
    return found[0]


def _images(out, entry):
    reference = read_exr((out / entry["reference"]["image"]).with_suffix(".exr"))
    tests = {m: read_exr((out / v["image"]).with_suffix(".exr")) for m, v in entry["equal_time"].items()}
    return reference, tests


def test_images_on_the_page_are_the_ones_measured(built, store):
    out, s = built
    budget = transport.BUDGETS["draft"]
    for case in transport.CASES:
        entry = s.values["scenes"][case.scene]
        reference, tests = _images(out, entry)
        spec = SceneSpec.of(case.scene, resolution="x".join(
            map(str, lecture.quality.get("draft").resolution(case.scene))), **dict(case.params))
        for method, image in tests.items():
            v = entry["equal_time"][method]
            assert metrics.relmse(reference, image) == pytest.approx(v["relmse"], rel=1e-5)
            again = store.render(spec, transport.method_text(method), v["spp"], 0)   # the store's copy
            assert np.array_equal(again.image, image)
            assert again.seconds == v["seconds"]
            panel = next(p for f in s.figures for p in f.panels if p.src == v["image"])
            assert f"{v['spp']} spp" in panel.detail
            # one number per image: its relMSE scaled to the budget, ± its standard error
            assert panel.detail.endswith(
                f"relMSE {transport_claims.relmse_text(v['relmse_at_budget'], v['relmse_at_budget_se'])}")
            assert v["relmse_at_budget"] == pytest.approx(v["relmse"] * v["sampling_s"] / budget.seconds, rel=1e-9)
            assert (out / v["image"]).is_file()
        assert entry["reference"]["method"] == case.reference
        # doubled from the budget's spp until its noise is 1 % of the smallest equal-time relMSE, or the cap
        doublings = entry["reference"]["spp"] // budget.ref_spp[case.reference]
        assert doublings >= 1 and doublings & (doublings - 1) == 0
        assert entry["reference"]["spp"] <= max(budget.ref_spp[case.reference], lecture.quality.get("draft").ref_cap)
    # path cannot converge on the caustic from a point light: glass-caustic's reference is bdpt
    assert s.values["scenes"]["glass-caustic"]["reference"]["method"] == "bdpt"


def test_each_scenes_sentence_is_the_one_its_numbers_support(built):
    out, s = built
    budget = transport.BUDGETS["draft"].seconds
    for case in transport.CASES:
        entry = s.values["scenes"][case.scene]
        reference, tests = _images(out, entry)
        sampled = {m: entry["time_model"][m]["per_spp_s"] * v["spp"] for m, v in entry["equal_time"].items()}
        # recomputed from the images, at the budget's sampling time (relMSE · t = const)
        errors = {m: metrics.relmse(reference, image) * sampled[m] / budget for m, image in tests.items()}
        pairs = {tuple(k.split("−")): v for k, v in entry["difference_se"].items()}
        tied, order = equal_time.ranked(errors, pairs)
        c = _claim(s, f"On {case.scene} (")
        assert c.holds == bool(set(tied) & set(case.winner))
        sentence = c.sentence
        if len(tied) > 1:
            assert f"{' and '.join(transport.SHORT[m] for m in tied)} tie at equal time" in sentence
            assert "wins at equal time" not in sentence
        else:
            assert f"{transport.SHORT[order[0]]} wins at equal time" in sentence
        if not c.holds:
            assert "does not win on whole-image relMSE" in sentence
            runner = min(case.winner, key=errors.get)
            assert f"{errors[runner] / errors[order[0]]:.1f}× worse" in sentence
        for m, e in errors.items():
            assert f"{m} {transport_claims.relmse_text(e, entry['equal_time'][m]['relmse_at_budget_se'])}" in sentence
        # the equal-time sentence follows the sampling times b·N, never a contradicting "same time"
        t = _claim(s, f"On {case.scene} the")
        within = all(equal_time.within(x, budget, transport.EQUAL_TIME_FACTOR) for x in sampled.values())
        assert t.holds == within and t.sentence.startswith(f"On {case.scene} the three images had") == within
        for m, model in entry["time_model"].items():
            assert f"{m} {fmt(1e3 * model['per_spp_s'])} ms per sample + {fmt(model['fixed_s'])} s fixed" in t.sentence
        # the convergence plot's time axis: b·N from one measured cost per method, so it grows with the spp
        for m, rows in entry["ladder"].items():
            times = [r["sampling_s"] for r in rows]
            assert times == sorted(times) and len(set(times)) == len(times)
            assert times[-1] == pytest.approx(entry["time_model"][m]["per_spp_s"] * rows[-1]["spp"])


def _spot(out, s):
    """The caustic spot, recomputed: floor pixels near the caustic's centre (first-hit positions)."""
    from compare.lecture.context import Context
    from compare.lecture.quality import get
    from compare.engine.store import Store
    ctx = Context(out, get("draft"), Store(out / "unused-store"))
    p, n = ctx.positions(ctx.spec("glass-caustic"))
    with np.errstate(invalid="ignore"):
        floor = (np.abs(p[:, :, 1]) < 0.01) & (n[:, :, 1] > 0.9)
        cx, _, cz = transport.CAUSTIC_CENTRE
        return floor & (np.hypot(p[:, :, 0] - cx, p[:, :, 2] - cz) < transport.CAUSTIC_RADIUS)


def test_the_caustic_sentences_follow_the_spots_numbers(built):
    out, s = built
    entry = s.values["scenes"]["glass-caustic"]
    spot = _spot(out, s)
    assert spot.sum() == entry["caustic_spot"]["pixels"] > 0
    reference, tests = _images(out, entry)
    y = lambda image: float(metrics.luminance(image)[spot].mean())
    ref, forward, backward = y(reference), y(tests["ptracer"]), y(tests["path"])
    c = _claim(s, "Forward tracing reaches the caustic")
    assert c.values["reference"] == pytest.approx(ref, rel=1e-5)
    assert c.holds == (abs(forward - ref) < 0.25 * ref and backward < 0.1 * ref)
    assert c.sentence.startswith("Forward tracing reaches the caustic" if c.holds else "The caustic spot does not")
    # the physics, independently of the sentence: backward tracing from a pinhole never ends on a point light
    # through glass, so path's spot has no caustic (far below the bdpt reference), at any spp
    assert backward < 0.1 * ref
    at_budget = lambda m: entry["equal_time"][m]["sampling_s"] / transport.BUDGETS["draft"].seconds
    errors = {m: metrics.relmse(reference, image, mask=spot) * at_budget(m) for m, image in tests.items()}
    best = min(errors, key=errors.get)
    r = _claim(s, "In the caustic spot")
    assert r.holds == (best in ("ptracer", "bdpt"))
    assert f"{transport.SHORT[best]} wins" in r.sentence or f"{transport.SHORT[best]} has the lowest" in r.sentence


def test_the_page_says_why_forward_tracing_is_fast_here(built):
    _, s = built
    text = " ".join(s.concept)
    assert "next event estimation toward the eye" in text and "pinhole" in text
    wins, ties = s.values["wins"], s.values["ties"]
    assert sorted([scene for w in wins.values() for scene in w] + list(ties)) == sorted(c.scene for c in transport.CASES)
    for case in transport.CASES:
        entry = s.values["scenes"][case.scene]["equal_time"]
        # the verdict is at the budget: each image's relMSE scaled by its sampling time (relMSE · t = const)
        errors = {m: v["relmse"] * v["sampling_s"] / transport.BUDGETS["draft"].seconds for m, v in entry.items()}
        assert errors == pytest.approx({m: v["relmse_at_budget"] for m, v in entry.items()})
        best = min(errors, key=errors.get)
        assert case.scene in wins[best] or best in ties[case.scene]


def test_a_converge_plot_per_scene(built):
    out, s = built
    plots = [f for f in s.figures if f.id.endswith("-converge")]
    assert [f.id for f in plots] == [f"{c.scene}-converge" for c in transport.CASES]
    for f in plots:
        assert (out / f.plot).stat().st_size > 5000 and (out / f.plot_svg).is_file()
    for case in transport.CASES:
        ladder = s.values["scenes"][case.scene]["ladder"]
        for rows in ladder.values():
            assert [r["spp"] for r in rows][:2] == [1, 4]
            assert all(r["relmse"] > 0 for r in rows)


def test_the_ray_diagrams_and_the_strategy_pyramid_are_on_the_page(built):
    """The diagrams of the three directions and the pyramid (weighted and unweighted) are drawn; the weighted
    (s, t) images' luminance the page measured sums to its bdpt image's (the weights sum to one), and its claim says so."""
    out, s = built
    drawn = {f.id: f for f in s.figures if f.plot}
    for name in ("directions", "pyramid-unweighted", "pyramid-weighted"):
        assert (out / drawn[name].plot).stat().st_size > 5000 and (out / drawn[name].plot_svg).is_file()
    assert any("w_{s,t}" in f.caption for f in s.figures) and any("power heuristic" in c for c, _ in s.formulas)
    p = s.values["pyramid"]
    assert p["max_depth"] == transport.PYRAMID_DEPTH and p["image"] > 0
    assert abs(p["weighted_sum"] - p["image"]) < 1e-3 * p["image"]
    assert any(c.values.get("Σ weighted") == p["weighted_sum"] for c in s.claims if c.holds)


def test_door_ajar_is_one_of_the_equal_time_scenes(built):
    """Veach's door scene is measured at equal time with the others, against a bdpt reference."""
    _, s = built
    entry = s.values["scenes"]["door-ajar"]
    assert entry["reference"]["method"] == "bdpt" and set(entry["equal_time"]) == set(transport.METHODS)
    assert all(v["relmse"] > 0 for v in entry["equal_time"].values())


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.sections = [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img" and "src" in attrs:
            self.images.append(attrs["src"])
        if tag == "section":
            self.sections.append(attrs.get("id"))


def test_the_section_builds_within_the_report_and_as_slides(built, store, tmp_path):
    _, s = built
    path = report.write([], tmp_path / "r", quality="draft", sections=["transport"], store=store)
    page = _Page()
    text = path.read_text()
    page.feed(text)
    assert page.sections == ["transport"]
    assert len(page.images) >= 15
    for src in page.images:
        assert (tmp_path / "r" / src).is_file(), src
    data = json.loads((tmp_path / "r" / "sections.json").read_text())["sections"][0]
    assert data["id"] == "transport"
    # the same store, the same measured seconds: the same renders and sentences
    assert [c["sentence"] for c in data["claims"]] == [c.sentence for c in s.claims]
    for c in data["claims"]:
        assert c["sentence"] in html.unescape(text)
    assert main(["figure", "transport", "--quality", "draft", "--out", str(tmp_path / "slides"),
                 "--cache", str(store.root), "-q"]) == 0
    names = {p.name for p in (tmp_path / "slides").iterdir()}
    for case in transport.CASES:
        assert {f"transport-{case.scene}-equal-time.{x}" for x in ("png", "pdf", "svg", "txt")} <= names
        assert f"transport-{case.scene}-converge.png" in names


# -- the naive light tracer ----------------------------------------------------------------------------

def test_naive_light_paths_reach_a_pinhole_never_and_a_lens_rarely():
    from compare.lecture.naive_tracer import lens_hits
    from compare.engine.render import load_scene
    scene = load_scene(SceneSpec.of("cornell-box", resolution=16))
    pinhole, small, large = (lens_hits(scene, r, 1 << 15) for r in (0.0, 0.05, 0.2))
    everything = lens_hits(scene, 10.0, 1 << 15)          # a "lens" holding the whole room: every path
    assert pinhole.hits == 0
    assert 0 < small.hits <= large.hits < everything.hits == everything.paths == 1 << 15
    # the same paths whatever the radius (a path stops at its hit: fewer vertices only after a hit)
    assert pinhole.vertices >= small.vertices >= large.vertices
    assert lens_hits(scene, 0.05, 1 << 15) == small                                   # deterministic


def test_the_naive_sentence_follows_its_counts(built):
    _, s = built
    n = s.values["naive"]
    c = _claim(s, "The lecture's naive light tracer is blind here")
    assert c.holds == (n["pinhole_hits"] == 0 and n["lens_hits"] < 1e-3 * n["paths"])
    if c.holds:
        assert f"{n['lens_hits']} through a lens" in c.sentence and f"all {n['vertices']} vertices" in c.sentence


def test_forward_tracing_sees_no_glass(built):
    """ptracer's ball in glass-caustic, recomputed from the page's EXR: black where the reference shows glass."""
    from compare.lecture.common import ball, erode
    from compare.lecture.context import Context
    from compare.lecture.quality import get
    from compare.engine.store import Store
    out, s = built
    entry = s.values["scenes"]["glass-caustic"]
    ctx = Context(out, get("draft"), Store(out / "unused-store"))
    p, _ = ctx.positions(ctx.spec("glass-caustic"))
    glass = erode(ball(p, *transport.BALL), 1)
    reference, tests = _images(out, entry)
    y = lambda image: float(metrics.luminance(image)[glass].mean())
    assert glass.sum() == entry["ball"]["ball pixels"] > 0
    assert y(tests["ptracer"]) == pytest.approx(entry["ball"]["ptracer"], rel=1e-5, abs=1e-9)
    c = _claim(s, "Forward tracing cannot see the glass ball")
    assert c.holds == (y(tests["ptracer"]) < 0.02 * y(reference))
    assert y(tests["ptracer"]) < 0.02 * y(reference)          # the physics: no specular vertex joins the eye


# -- one number per image, and its uncertainty ---------------------------------------------------------

def _number(text, before):
    """The number after ``before`` in ``text`` (the page's formatting: fmt)."""
    import re
    found = re.search(re.escape(before) + r"\s*([0-9.]+(?:e[-+]?[0-9]+)?) ± ([0-9.]+(?:e[-+]?[0-9]+)?)", text)
    assert found, (before, text)
    return found.group(1), found.group(2)


def test_the_captions_and_the_claims_use_the_same_numbers(built):
    """Under each image, in the scene's sentence and in the numbers table: the same relMSE ± SE, the one
    recomputed from the image's EXR (scaled to the budget by its sampling time)."""
    out, s = built
    budget = transport.BUDGETS["draft"].seconds
    for case in transport.CASES:
        entry = s.values["scenes"][case.scene]
        reference, tests = _images(out, entry)
        sentence = _claim(s, f"On {case.scene} (").sentence
        for m, v in entry["equal_time"].items():
            panel = next(p for f in s.figures for p in f.panels if p.src == v["image"])
            shown = _number(panel.detail, "relMSE")
            assert _number(sentence, f"{m}") == shown
            row = next(r for r in s.numbers if r[0] == f"{case.scene}: {m}, equal time")
            assert _number(row[1], "relMSE") == shown
            assert shown[0] == fmt(metrics.relmse(reference, tests[m]) * v["sampling_s"] / budget)
            assert shown[1] == fmt(v["relmse_at_budget_se"], 2)
        # the figure says which number it is, once
        figure = next(f for f in s.figures if f.id == f"{case.scene}-equal-time")
        assert transport.RELMSE_NOTE in figure.caption


def test_the_standard_error_covers_another_seed(store):
    """relmse_error from one render (its pixels, and a second render at the same spp) against 12 seeds of a path
    tracer and a light tracer: two renders' relMSE differ by less than 2 of their standard errors (in quadrature)
    in at least 2/3 of the pairs (95 % if the errors were normal; a firefly makes the tail heavier), and the
    stated error is not inflated: below 3× the seeds' robust spread (1.4826 × their median absolute deviation)."""
    spec = SceneSpec.of("cornell-box", resolution="32x24")
    reference = store.render(spec, "path:max_depth=5", 512, 99).image
    for method in ("path:max_depth=5", "ptracer:max_depth=5"):
        maps = [equal_time.relmse_map(reference, store.render(spec, method, 4, seed).image) for seed in range(12)]
        values = np.array([t.mean() for t in maps])
        se = np.array([equal_time.relmse_error(maps[i], maps[(i + 1) % 12]) for i in range(12)])
        other = [(i + 6) % 12 for i in range(12)]          # a render neither error was estimated from
        covered = np.abs(values - values[other]) <= equal_time.TIE_Z * np.hypot(se, se[other])
        assert covered.mean() >= 2 / 3, (method, values, se)
        spread = 1.4826 * np.median(np.abs(values - np.median(values)))
        assert np.median(se) < 3 * spread, (method, se, spread)
        assert maps[0].mean() == pytest.approx(metrics.relmse(reference, store.render(spec, method, 4, 0).image),
                                               rel=1e-9)


def test_the_cost_per_samples_error_is_the_spread_of_its_fits():
    """cost_error (the jackknife of Theil–Sen's b) against the spread of b over 1000 draws of a timing noise
    we know (5 % per render): the median stated error within 0.7×–1.4× of the true spread."""
    rng = np.random.default_rng(3)
    fits, stated = [], []
    for _ in range(1000):
        points = [(n, (0.05 + 0.07 * n) * (1 + 0.05 * rng.standard_normal())) for n in (1, 4, 16, 9)]
        fits.append(equal_time.cost(points)[1])
        stated.append(equal_time.cost_error(points))
    assert 0.7 < np.median(stated) / np.std(fits) < 1.4


def test_a_tiles_mean_error_counts_neighbouring_pixels_as_one():
    """tile_mean on 400 draws of white noise (σ = 1, 64²) and of the same noise in 2 × 2 blocks (a splat's
    neighbours): its stated error matches the spread of the mean in both, where σ/√n would be half the second."""
    rng = np.random.default_rng(5)
    for block in (1, 2):
        means, stated = [], []
        for _ in range(400):
            x = np.kron(rng.standard_normal((64 // block, 64 // block)), np.ones((block, block)))
            m, se = equal_time.tile_mean(x)
            means.append(m)
            stated.append(se)
        assert 0.85 < np.mean(stated) / np.std(means) < 1.15, block
    mask = np.zeros((64, 64), bool)
    mask[10:30, 5:40] = True
    x = rng.standard_normal((64, 64))
    assert equal_time.tile_mean(x, mask)[0] == pytest.approx(x[mask].mean())


def test_a_regions_mean_error_from_a_second_seed_ignores_the_images_pattern():
    """paired_error on 400 draws of a region whose light varies strongly across it (a caustic's bright core) plus
    noise of σ = 0.1, the second seed drawn alike: its stated error matches the spread of the region's mean
    (0.85×–1.15×), where tile_mean, which takes the pattern for noise, states several times more."""
    rng = np.random.default_rng(9)
    yy, xx = np.mgrid[0:32, 0:32]
    pattern = 20.0 * np.exp(-((xx - 16) ** 2 + (yy - 16) ** 2) / 40.0)
    mask = np.hypot(xx - 16, yy - 16) < 10
    means, stated = [], []
    for _ in range(400):
        a, b = (pattern + 0.1 * rng.standard_normal(pattern.shape) for _ in range(2))
        means.append(a[mask].mean())
        stated.append(equal_time.paired_error(a, b, mask))
    assert 0.85 < np.mean(stated) / np.std(means) < 1.15
    assert equal_time.tile_mean(a, mask)[1] > 5 * np.std(means)


def test_two_methods_within_two_standard_errors_tie():
    errors = {"path": 0.0256, "bdpt": 0.0268, "ptracer": 0.0391}
    close = {("bdpt", "path"): 0.0015, ("path", "ptracer"): 0.002, ("bdpt", "ptracer"): 0.002}
    assert equal_time.ranked(errors, close)[0] == ["path", "bdpt"]
    apart = {k: v / 10 for k, v in close.items()}
    assert equal_time.ranked(errors, apart) == (["path"], ["path", "bdpt", "ptracer"])
    c = transport_claims.winner_claim("cornell-box", "a room", ("path",), errors, {m: 0.001 for m in errors},
                                      close, "path", 4, {"path": 9, "bdpt": 3, "ptracer": 7})
    assert c.holds and "backward (path) and bidirectional (bdpt) tie at equal time" in c.sentence
    c = transport_claims.winner_claim("cornell-box", "a room", ("bdpt",), errors, {m: 0.0001 for m in errors},
                                      apart, "path", 4, {"path": 9, "bdpt": 3, "ptracer": 7})
    assert not c.holds and "backward (path) wins at equal time" in c.sentence and "does not win" in c.sentence


def test_the_caustic_spot_says_what_relmse_rewards(built):
    """The spot's mean against the reference's, recomputed from the EXRs, is the one the sentence states; the
    sentence 'relMSE rewards missing the caustic' holds exactly when a method with < 10 % of the light has a
    lower spot relMSE than one that has the reference's light within its noise; it is said at the figure."""
    out, s = built
    entry = s.values["scenes"]["glass-caustic"]
    spot = _spot(out, s)
    reference, tests = _images(out, entry)
    y = lambda image: float(metrics.luminance(image)[spot].mean())
    means = entry["caustic_spot"]["mean_over_reference"]
    for m, image in tests.items():
        assert means[m]["value"] == pytest.approx(y(image) / y(reference), rel=1e-6)
        assert means[m]["se"] >= 0
    assert means["path"]["value"] < 0.1          # the physics: path never ends on the point light through glass
    c = _claim(s, "relMSE rewards missing the caustic")
    spot_error = entry["caustic_spot"]["relmse"]
    found = [m for m in means if abs(means[m]["value"] - 1) <= equal_time.TIE_Z * means[m]["se"] + 0.1]
    missed = [m for m in means if means[m]["value"] < 0.1]
    assert c.holds == any(spot_error[a] < spot_error[b] for a in missed for b in found)
    for m in means:
        assert f"{m} {fmt(means[m]['value'])} ± {fmt(means[m]['se'], 2)}" in c.sentence
    figure = next(f for f in s.figures if f.id == "glass-caustic-equal-time")
    assert c.sentence in figure.caption


def test_door_ajars_relmse_is_explained_by_its_fireflies(built):
    """door-ajar's sentence on its relMSE magnitudes: the share of each relMSE held by the worst 1 % of the
    pixels, recomputed from the EXRs; the sentence holds exactly when that share is > 50 % for every relMSE > 1."""
    out, s = built
    entry = s.values["scenes"]["door-ajar"]
    reference, tests = _images(out, entry)
    c = _claim(s, "What a relMSE of")
    shares = {}
    for m, image in tests.items():
        t = np.sort(equal_time.relmse_map(reference, image).ravel())[::-1]
        shares[m] = t[:max(1, round(0.01 * t.size))].sum() / t.sum()
        assert c.values[f"{m} worst-pixel share"] == pytest.approx(shares[m], rel=1e-6)
    assert c.values["dark pixels"] == pytest.approx(float((metrics.luminance(reference) < 0.1).mean()))
    large = [m for m, v in entry["equal_time"].items() if v["relmse_at_budget"] > 1]
    assert c.holds == (bool(large) and all(shares[m] > 0.5 for m in large))
    figure = next(f for f in s.figures if f.id == "door-ajar-equal-time")
    assert c.sentence in figure.caption


def test_the_summary_says_first_who_finds_the_caustic():
    """REVIEW3 B3 #5: the summary's first line names who finds the caustic (spot means), relMSE comes second."""
    spot = {"ptracer": {"value": 0.988, "se": 0.01}, "path": {"value": 0.003, "se": 0.001},
            "bdpt": {"value": 0.967, "se": 0.02}}
    line = transport._who_finds_the_caustic({"glass-caustic": {"caustic_spot": {"mean_over_reference": spot}}})
    assert line.endswith("forward (ptracer) and bidirectional (bdpt) find it; backward (path) misses it.")
    assert "ptracer 0.988" in line.replace("forward (ptracer) 0.988", "ptracer 0.988")
    assert transport._who_finds_the_caustic({}) == ""


def test_the_summary_lines_of_the_built_section(built):
    _, s = built
    spot = s.values["scenes"]["glass-caustic"]["caustic_spot"]["mean_over_reference"]
    first = next(i for i, n in enumerate(s.notes) if n.startswith("Who finds the caustic"))
    second = next(i for i, n in enumerate(s.notes) if n.startswith("Lowest relMSE at equal time"))
    assert first < second
    # path, traced from a pinhole, never ends on a point light through glass: it misses the caustic at any spp
    assert spot["path"]["value"] < 0.1 and "backward (path) misses it" in s.notes[first]


def test_the_caustic_scenes_relmse_sentence_names_who_finds_the_caustic(built):
    """When glass-caustic's whole-image relMSE does not favour the expected winners, its sentence says so and names
    each method's share of the spot's light, the numbers the spot's claim measured."""
    from compare.lecture.claims import fmt
    _, s = built
    c = _claim(s, "On glass-caustic (")
    means = s.values["scenes"]["glass-caustic"]["caustic_spot"]["mean_over_reference"]
    if c.holds:
        assert "Who finds the caustic" not in c.sentence
        return
    assert "does not win on whole-image relMSE" in c.sentence and "Who finds the caustic" in c.sentence
    for m, entry in means.items():
        assert f"{transport.SHORT[m]} {fmt(entry['value'])}" in c.sentence


def test_the_dim_rooms_are_shown_bright_enough_and_say_what_clips(built):
    """light-gap and door-ajar: the figure's exposure is the brightest half stop at which ≤ 5 % of the reference's
    pixels clip (recomputed from its EXR: half a stop more clips more), the PNG is written at it, and the caption's
    share is the EXR's."""
    from PIL import Image
    out, s = built
    for case in (c for c in transport.CASES if c.clipped):
        entry = s.values["scenes"][case.scene]
        reference = read_exr((out / entry["reference"]["image"]).with_suffix(".exr"))
        y = metrics.luminance(reference)
        figure = next(f for f in s.figures if f.id == f"{case.scene}-equal-time")
        ev = figure.exposure
        share = float((y * 2.0 ** ev > 1.0).mean())
        assert share <= case.clipped and (ev == 8.0 or float((y * 2.0 ** (ev + 0.5) > 1.0).mean()) > case.clipped)
        c = _claim(s, f"The {case.scene} row is shown at")
        assert c.holds and c.values["EV"] == ev and c.values["clipped share"] == pytest.approx(share)
        assert f"{100 * share:.1f} %" in c.sentence and c.sentence in figure.caption
        png = np.asarray(Image.open(out / entry["reference"]["image"]).convert("L"))
        assert float((png == 255).mean()) >= 0.5 * share      # the clipped pixels are white in the picture
    assert transport.CASES[0].clipped == 0.0                 # the Cornell box keeps the bright end's exposure
