"""The comparison engine: methods, the store, the analyses, maps and the CLI around them."""

import json

import drjit as dr
import numpy as np
import pytest
from stats import pixel_welch_test

from compare import comparison, metrics, render
from compare.cli import main
from compare.engine import methods
from compare.engine.render import SceneSpec
from compare.engine.store import Store, render_key
from compare.image.io import read_exr, write_exr
from compare.metrics import maps
from compare.studies import analysis
from local_shading.errors import InputError


# -- methods ----------------------------------------------------------------------------------

@pytest.mark.parametrize("text, integrator", [
    ("local", {"type": "local"}),
    ("local:shading=gouraud,ambient=0.1", {"type": "local", "shading": "gouraud", "ambient": 0.1}),
    ("whitted", {"type": "local", "specular_depth": 8}),
    ("direct", {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1}),
    ("path", {"type": "path", "max_depth": -1}),
    ("ptracer", {"type": "ptracer", "max_depth": -1}),
    ("depth:3", {"type": "path", "max_depth": 3}),
])
def test_method_specs_map_to_integrators(text, integrator):
    method = methods.parse(text)
    assert method.integrator() == integrator
    assert methods.parse(method.label) == method                  # the label round-trips
    assert methods.parse(method.as_dict()) == method              # and so does the dict form


def test_method_lists_and_sides():
    parsed = methods.parse_list("local:shading=flat,shadows=false,path,depth:2")
    assert [m.label for m in parsed] == ["local:shading=flat,shadows=false", "path", "depth:2"]
    assert [m.side for m in parsed] == ["local", "global", "global"]


@pytest.mark.parametrize("text, message", [
    ("magic", "unknown method 'magic'"), ("local:colour=red", "unknown option colour"),
    ("depth:0", "K must be >= 1"), ("depth", "needs a depth"), ("local:ambient=lots", "must be float"),
    ("path:max_depth=2.5", "whole number"), ("local:shadows=maybe", "true or false"),
])
def test_bad_methods(text, message):
    with pytest.raises(InputError, match=message):
        methods.parse(text)


# -- rendering and the store -------------------------------------------------------------------

def test_render_is_deterministic_and_carries_provenance():
    a = render("cornell-box", "path", spp=4, seed=5, resolution=24)
    b = render("cornell-box", "path", spp=4, seed=5, resolution=24)
    c = render("cornell-box", "path", spp=4, seed=6, resolution=24)
    assert a.image.dtype == np.float32 and a.image.shape == (24, 24, 3) and a.image.flags["C_CONTIGUOUS"]
    assert np.array_equal(a.image.view(np.uint32), b.image.view(np.uint32))
    assert not np.array_equal(a.image, c.image)
    p = a.provenance
    assert p["scene"]["name"] == "cornell-box" and p["method"] == {"name": "path"}
    assert p["spp"] == 4 and p["seed"] == 5 and p["variant"] == "llvm_ad_rgb"
    assert p["libllvm"] and p["versions"]["mitsuba"] and a.seconds > 0
    # lightgap's scenes put each sample in one pixel: the filter the bit-for-bit repeat above needs
    assert (p["film_filter"], p["film_filter_radius"]) == ("BoxFilter", 0.5)


def test_provenance_names_a_users_film_filter(tmp_path):
    """An XML that names no rfilter gets Mitsuba's gaussian (radius 2 px): the provenance says so,
    because such renders repeat a seed to ~1 ulp, not bit for bit (docs/DESIGN.md, determinism)."""
    scene = tmp_path / "plain.xml"
    scene.write_text("""<scene version="3.0.0">
        <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/>
            <integer name="height" value="8"/></film></sensor>
        <shape type="sphere"><transform name="to_world"><translate z="4"/></transform></shape>
        <emitter type="constant"/>
    </scene>""")
    p = render(str(scene), "path", spp=1, seed=0).provenance
    assert (p["film_filter"], p["film_filter_radius"]) == ("GaussianFilter", 2.0)


def test_store_hits_render_nothing(tmp_path):
    store = Store(tmp_path)
    first = store.render("cornell-box", "local", spp=2, seed=1, resolution=16)
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        again = store.render("cornell-box", "local", spp=2, seed=1, resolution=16)
        history = dr.kernel_history()
    assert store.hits == 1 and store.misses == 1
    assert not [k for k in history if k["type"] == dr.KernelType.JIT]
    assert np.array_equal(first.image, again.image) and again.provenance == first.provenance


def test_the_key_changes_with_everything_that_changes_pixels():
    spec = SceneSpec.of("cornell-box", resolution=16)
    base = render_key(spec, "path", 4, 0)
    assert base == render_key(SceneSpec.of("cornell-box", resolution=16), "path", 4, 0)
    others = {render_key(SceneSpec.of("cornell-box", resolution=17), "path", 4, 0),
              render_key(SceneSpec.of("cornell-box", resolution=16, wall_albedo=0.9), "path", 4, 0),
              render_key(spec, "depth:3", 4, 0), render_key(spec, "path", 5, 0), render_key(spec, "path", 4, 1)}
    assert base not in others and len(others) == 5


def test_store_never_reads_back_a_partial_entry(tmp_path, monkeypatch):
    store = Store(tmp_path)
    spec = SceneSpec.of("lit-plane", resolution=8)
    key = render_key(spec, "local", 1, 0)
    result = render(spec, "local", 1, 0)

    import compare.engine.store as store_mod
    real_dump = store_mod.json.dump

    def killed(*args, **kwargs):
        raise KeyboardInterrupt("killed between the EXR and its sidecar")
    monkeypatch.setattr(store_mod.json, "dump", killed)
    with pytest.raises(KeyboardInterrupt):
        store.put(key, result)
    monkeypatch.setattr(store_mod.json, "dump", real_dump)
    assert store.get(key) is None                  # the EXR alone is not trusted

    store.put(key, result)
    assert store.get(key) is not None
    exr = next(tmp_path.rglob(f"{key}.exr"))
    data = bytearray(exr.read_bytes())
    data[-10] ^= 0xFF                               # a torn or corrupted image
    exr.write_bytes(bytes(data))
    assert store.get(key) is None


def test_converge_command_writes_the_plot_and_slopes(tmp_path, capsys):
    assert main(["converge", "cornell-box", "--methods", "path,local", "--res", "16", "--spps", "1,4,16",
                 "--seeds", "2", "--ref-spp", "64", "--out", str(tmp_path), "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in results] == ["path", "local"]
    assert results[0]["slope_spp"] < -0.3                 # path's error keeps falling with spp
    assert (tmp_path / "convergence.png").is_file()


def test_cache_command(tmp_path, capsys):
    store = Store(tmp_path)
    store.render("lit-plane", "local", spp=1, resolution=8)
    assert main(["cache", "info", "--cache", str(tmp_path)]) == 0
    assert "1 renders" in capsys.readouterr().out
    assert main(["cache", "clear", "--cache", str(tmp_path)]) == 0
    assert Store(tmp_path).info()["renders"] == 0


# -- the analyses -----------------------------------------------------------------------------

def test_missing_energy_of_one_bounce_on_the_furnace_is_rho_squared():
    rho = 0.5
    reference = render("furnace", "path", spp=256, albedo=rho).image
    # local illumination on the furnace is exactly emission + one bounce: L_e (1 + ρ); GI: L_e/(1 − ρ)
    local = render("furnace", "local", spp=4, albedo=rho).image
    assert metrics.missing_energy(reference, local) == pytest.approx(rho ** 2, abs=3e-3)
    depth2 = render("furnace", "depth:2", spp=64, albedo=rho).image
    assert metrics.missing_energy(reference, depth2) == pytest.approx(rho ** 2, abs=5e-3)


def test_bounce_ladder_adds_rho_to_the_k_each_bounce(store):
    rho = 0.5
    rows = analysis.bounce_ladder(store, SceneSpec.of("furnace", albedo=rho, resolution=16), spp=32)
    # the k-th bounce adds ρ^(k−1) L_e: relative to the total so far, ρ^(k−1) (1−ρ)/(1−ρ^(k−1))
    for row in rows[1:]:
        k = row["depth"]
        expected = rho ** (k - 1) * (1 - rho) / (1 - rho ** (k - 1))
        assert row["added"] == pytest.approx(expected, abs=0.01)
    assert rows[-1]["added"] < 0.01 and len(rows) < 11


def test_ambient_fit_recovers_a_planted_ambient_exactly():
    spec = SceneSpec.of("cornell-box-point", resolution=24)
    planted = render(spec, "local:ambient=0.37", spp=4, seed=3).image
    base = render(spec, "local:aovs=ambient", spp=4, seed=3)
    aov = np.stack([base.aovs[f"ambient.{c}"] for c in "RGB"], axis=2)
    fit = analysis.fit_ambient(planted, base.image, aov)
    assert fit["ambient"] == pytest.approx(0.37, rel=1e-5)
    assert np.allclose(fit["image"], planted, rtol=1e-5, atol=1e-6)


def test_path_tracing_converges_as_one_over_root_spp(store):
    spec = SceneSpec.of("cornell-box", resolution=24)
    reference = comparison.reference(store, spec, 2048, 0).image
    result = analysis.convergence(spec, "path", reference, spps=(1, 2, 4, 8, 16, 32))
    assert result["slope_spp"] == pytest.approx(-0.5, abs=0.1)
    assert len(result["rows"]) == 6


def test_reference_noise_estimate_matches_the_truth():
    # two independent noisy halves of a known image: the estimate is the mean's true MSE
    rng = np.random.default_rng(0)
    truth = np.full((64, 64, 3), 0.5, np.float32)
    a = (truth + rng.normal(0, 0.1, truth.shape)).astype(np.float32).clip(0)
    b = (truth + rng.normal(0, 0.1, truth.shape)).astype(np.float32).clip(0)
    estimate = analysis.reference_noise(a, b)["mse"]
    actual = metrics.mse(truth, (a + b) / 2)
    assert estimate == pytest.approx(actual, rel=0.05)


# -- maps ----------------------------------------------------------------------------------------

def test_maps_by_hand(tmp_path):
    r = np.full((8, 8, 3), 0.5, np.float32)
    t = r.copy()
    t[:4] = 0.7
    assert np.allclose(maps.signed_error(r, t)[:4], 0.2, atol=1e-6)
    assert np.allclose(maps.signed_error(r, t)[4:], 0.0)
    assert np.allclose(maps.relative_error(r, t)[:4], 0.2 / 0.51, rtol=1e-6)
    g = np.full((8, 8, 3), 1.0, np.float32)
    assert np.allclose(maps.indirect_light(g, r), 0.5)
    assert np.all(maps.indirect_light(r, g) == 0)            # never negative
    files = maps.write_maps(tmp_path, r, t, "x")
    names = {f.name for f in files}
    assert {"x.signed.png", "x.abs.png", "x.rel.png", "x.flip.png", "x.signed.exr"} <= names
    assert np.allclose(read_exr(tmp_path / "x.signed.exr")[:4, :, 0], 0.2, atol=1e-6)


# -- the comparison and the CLI -----------------------------------------------------------------

def test_comparison_of_local_and_path_on_the_cornell_box(store, tmp_path):
    result = comparison.run("cornell-box", ["local", "path"], spp=8, ref_spp=128, resolution=24,
                            store=store, out_dir=tmp_path)
    local, path = result.rows
    # local misses the interreflections; path at low spp is only noisy, not darker
    assert local.values["missing_energy"] > 0.15 and abs(path.values["missing_energy"]) < 0.05
    assert local.values["mse"] > path.values["mse"] and not local.within_reference_noise
    assert set(local.uncertainty) == set(comparison.COMPARE_METRICS) - {"flip"}
    assert result.ambient_fit["ambient"] > 0 and result.ambient_fit["mse"] < local.values["mse"]
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["relmse_epsilon"] == 0.01 and saved["rows"][0]["method"] == "local"
    assert saved["rows"][0]["mse"] == local.values["mse"] and "±" not in saved["rows"][0]
    indirect = read_exr(tmp_path / "indirect.exr")
    reference = read_exr(tmp_path / "reference.exr")
    assert np.allclose(indirect, np.maximum(reference - read_exr(tmp_path / "local.exr"), 0))


def test_local_equals_a_path_traced_ground_truth_where_only_direct_light_exists():
    # the lit plane has no second bounce: local and path agree up to path's noise
    images = {m: [render("lit-plane", m, spp=8, seed=s, resolution=16).image for s in range(6)]
              for m in ("local", "path")}
    fraction, _ = pixel_welch_test(images["local"], images["path"])
    assert fraction >= 0.995


def test_render_and_diff_commands(tmp_path, capsys):
    ref, test = tmp_path / "ref.exr", tmp_path / "test.exr"
    assert main(["render", "cornell-box", "--method", "path", "--spp", "16", "--res", "24", "-o", str(ref)]) == 0
    assert main(["render", "cornell-box", "--method", "local:shading=flat", "--res", "24", "-o", str(test)]) == 0
    assert (tmp_path / "ref.png").is_file()
    capsys.readouterr()
    assert main(["diff", str(ref), str(test), "--json", "--metrics", "all", "--map", str(tmp_path / "err.png")]) == 0
    values = json.loads(capsys.readouterr().out)
    expected = metrics.compute(read_exr(ref), read_exr(test), "all")
    for name, value in expected.items():
        if isinstance(value, metrics.Undefined):      # missing_reflected: two image files carry no emitter mask
            assert values[name] == "nan", name
            continue
        assert values[name] == pytest.approx(value, rel=1e-6), name
    assert (tmp_path / "err.png").is_file() and (tmp_path / "err.flip.png").is_file()


@pytest.mark.parametrize("make, message", [
    (lambda d: (np.ones((8, 8, 3)), np.ones((8, 9, 3))), "image sizes differ"),
    (lambda d: (np.ones((8, 8, 3)), np.where(np.arange(192).reshape(8, 8, 3) == 7, np.nan, 1.0)), "NaN"),
])
def test_diff_bad_inputs_are_one_line(tmp_path, capsys, make, message):
    a, b = make(tmp_path)
    write_exr(tmp_path / "a.exr", a)
    # write the bad image raw, bypassing our own checks, as another tool might have
    import OpenEXR
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION}, {"RGB": np.ascontiguousarray(b, np.float32)}).write(
        str(tmp_path / "b.exr"))
    assert main(["diff", str(tmp_path / "a.exr"), str(tmp_path / "b.exr")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_diff_unknown_metric_and_corrupt_file(tmp_path, capsys):
    write_exr(tmp_path / "a.exr", np.ones((8, 8, 3), np.float32))
    (tmp_path / "bad.exr").write_bytes(b"\x76\x2f\x31\x01garbage")
    assert main(["diff", str(tmp_path / "a.exr"), str(tmp_path / "a.exr"), "--metrics", "psnr,vibes"]) == 2
    assert main(["diff", str(tmp_path / "a.exr"), str(tmp_path / "bad.exr")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "unknown metric vibes" in err[0] and "not a readable OpenEXR" in err[1]


def test_convergence_against_another_reference_method(store):
    """The furnace: local computes exactly what path with max_depth 2 computes (L_e(1+ρ)), so against a
    depth:2 reference its error is only that reference's noise, far below its error against path."""
    common = dict(methods="local", spps=(1, 2), seeds=1, ref_spp=64, metric="rmse", store=store)
    spec = SceneSpec.of("furnace", resolution=16)
    against_path = analysis.convergence_study(spec, **common)[0]["rows"][-1]["error"]
    against_depth2 = analysis.convergence_study(spec, ref_method="depth:2", **common)[0]["rows"][-1]["error"]
    assert against_depth2 < 0.1 * against_path


def test_the_glossarys_reference_noise_states_the_factor_the_comparison_uses():
    """"within the reference's noise" means MSE ≤ NOISE_FACTOR × the reference's own MSE: the page says that number."""
    from compare.lecture.glossary import ENTRIES
    entry = dict(ENTRIES)["reference's own noise"]
    assert f"within {comparison.NOISE_FACTOR:g}× that" in entry


def test_the_glossarys_reference_noise_is_the_number_the_tables_print(tmp_path, monkeypatch):
    """The page's "reference's own noise" is MSE(half a, half b) / 4 (the error of their mean); the glossary's
    definition says that very formula. Halves of 1 and 3 everywhere: MSE(a, b) = 4, so the noise is 1."""
    from compare.engine.render import Render
    from compare.engine.store import Store
    from compare.lecture import quality
    from compare.lecture.context import Context
    from compare.lecture.glossary import ENTRIES
    ctx = Context(tmp_path, quality.get("draft"), Store(tmp_path / "store"))
    seeds = []

    def fake(scene, method="local", spp=None, seed=0, **params):
        seeds.append(seed)
        value = 1.0 if len(seeds) == 1 else 3.0
        return Render(np.full((2, 2, 3), value, np.float32), {}, 0.0, spp, seed, {})

    monkeypatch.setattr(ctx, "render", fake)
    # the gap it measures is far above that noise, so the reference is not doubled: two halves only
    far = np.full((2, 2, 3), 1000.0, np.float32)
    _, noise = ctx.reference("cornell-box", "path", 4, gap_images=[far])
    assert len(seeds) == 2
    assert noise["mse"] == pytest.approx(1.0)
    assert "MSE(a, b) / 4" in dict(ENTRIES)["reference's own noise"]
