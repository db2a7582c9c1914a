"""Sweeps: rows equal single comparisons, in place without recompiling, the same table on every executor."""

import json

import pytest

from compare import comparison, sweep
from compare.cli import main
from compare.engine import live_scene as sweep_worker
from compare.engine.store import Store
from compare.sweep.results import read_table

SMALL = {"scene": "cornell-box", "params": {"resolution": 24, "box_specular": 0.1},
         "methods": ["local", "depth:3"], "metrics": ["relmse", "missing_energy"], "spp": 2, "ref_spp": 8,
         "grid": {"wall_albedo": [0.5, 0.8], "box_exponent": [10, 1000]}}


def numbers(rows):
    """The table without its timing column (the one thing that differs between runs)."""
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def assert_same_table(rows, other, rel=1e-6):
    """Two tables equal in every column, the metric values to ``rel`` (renders equal to ~1e-7 only)."""
    assert [{k: v for k, v in r.items() if k != "value"} for r in numbers(rows)] == \
           [{k: v for k, v in r.items() if k != "value"} for r in numbers(other)]
    assert [float(r["value"]) for r in rows] == pytest.approx([float(r["value"]) for r in other], rel=rel)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    sweep_worker.release()            # this process's worker may hold a scene of an earlier test
    return sweep.run(sweep.spec_from(SMALL), root / "out", store=root / "cache")


@pytest.fixture
def cold_worker():
    """The in-process worker without a loaded scene, for tests that count scene loads."""
    sweep_worker.release()


def test_a_2x2_sweep_has_one_row_per_point_method_and_metric(small):
    rows = small.rows
    assert len(rows) == 4 * 2 * 2
    assert list(rows[0])[:8] == ["scene", "point", "repeat", "seed", "wall_albedo", "box_exponent", "method",
                                 "metric"]
    assert {(r["wall_albedo"], r["box_exponent"]) for r in rows} == {("0.5", "10.0"), ("0.5", "1000.0"),
                                                                     ("0.8", "10.0"), ("0.8", "1000.0")}
    assert len({(r["point"], r["method"], r["metric"]) for r in rows}) == len(rows)
    assert all(r["variant"] == "llvm_ad_rgb" and len(r["render_key"]) == 64 for r in rows)
    # the numbers respond to both parameters
    local = {(r["wall_albedo"], r["box_exponent"]): r["value"] for r in rows
             if r["method"] == "local" and r["metric"] == "missing_energy"}
    assert len(set(local.values())) == 4
    assert read_table(small.out / "results.csv") == rows


def test_sweep_rows_equal_single_compare_calls(small, tmp_path):
    # a fresh store: compare builds each scene from scratch, the sweep changed one scene in place
    store = Store(tmp_path / "fresh")
    for albedo in (0.5, 0.8):
        for exponent in (10, 1000):
            result = comparison.run("cornell-box", methods=["local", "depth:3"], spp=2, ref_spp=8, seed=0,
                                    metrics=["relmse", "missing_energy"], store=store, fit_ambient=False,
                                    resolution=24, box_specular=0.1, wall_albedo=albedo, box_exponent=exponent)
            for row in result.rows:
                for metric in ("relmse", "missing_energy"):
                    swept = next(r for r in small.rows if r["wall_albedo"] == repr(float(albedo))
                                 and r["box_exponent"] == repr(float(exponent)) and r["method"] == row.method
                                 and r["metric"] == metric)
                    assert float(swept["value"]) == row.values[metric], (albedo, exponent, row.method, metric)


def test_a_flip_row_equals_compares_with_the_references_exposures(tmp_path):
    # the worker hands FLIP the reference's exposures only when a metric takes them: the values stay compare's
    spec = sweep.spec_from({**SMALL, "grid": {"box_exponent": [10]}, "methods": ["local"], "metrics": ["flip", "mse"]})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    result = comparison.run("cornell-box", methods=["local"], spp=2, ref_spp=8, seed=0, metrics=["flip", "mse"],
                            store=Store(tmp_path / "cache"), fit_ambient=False, resolution=24, box_specular=0.1,
                            wall_albedo=1.0, box_exponent=10)
    swept = {r["metric"]: float(r["value"]) for r in outcome.rows}
    assert swept == {m: result.rows[0].values[m] for m in ("flip", "mse")}


def test_a_material_sweep_loads_the_scene_once(small):
    info = json.loads((small.out / "sweep.json").read_text())
    assert info["kinds"] == {"wall_albedo": "traversable (in place)", "box_exponent": "traversable (in place)"}
    assert info["rebuilds"] == 1 and info["status"] == "complete"
    assert info["spec"]["axes"] == [{"wall_albedo": [0.5, 0.8]}, {"box_exponent": [10.0, 1000.0]}]


def test_structural_parameters_rebuild_and_identical_materials_do_not():
    from compare.sweep.plan import classify, tasks
    # at wall_albedo = 1 the walls' material dict equals the boxes'; loaded without Mitsuba's merge they
    # are still two objects, so 1.0 moves in place like any other value (the next test checks the pixels)
    spec = sweep.spec_from({**SMALL, "params": {"resolution": 24},
                            "grid": {"wall_albedo": [0.5, 0.8, 1.0], "light_size": [1, 2]}})
    planned = tasks(spec)
    kinds = classify(planned)
    assert kinds == {"wall_albedo": "traversable (in place)", "light_size": "structural (rebuilds the scene)"}
    structures = {(t.columns["wall_albedo"], t.columns["light_size"]): t.structure for t in planned}
    assert structures[(0.5, 1.0)] == structures[(0.8, 1.0)] == structures[(1.0, 1.0)]
    assert structures[(0.5, 1.0)] != structures[(0.5, 2.0)]


def test_moving_in_place_from_identical_materials_repaints_only_the_walls(tmp_path, cold_worker):
    import mitsuba_scenes
    import numpy as np
    from compare.engine.render import render
    # first the point where the walls' and the boxes' dicts are equal, then in place to darker walls: had
    # Mitsuba loaded the two as one BSDF, the boxes would darken with the walls, unlike a fresh load's
    equal = mitsuba_scenes.build("cornell-box", resolution=16, wall_albedo=1.0)
    assert equal["white"] == equal["box"]
    bsdfs = {shape.id(): shape.bsdf().id() for shape in mitsuba_scenes.load_dict(equal).shapes()}
    assert bsdfs["floor"] == "white" and bsdfs["large-box"] == "box"        # two objects, not one merged
    spec = sweep.spec_from({"scene": "cornell-box", "params": {"resolution": 16}, "grid": {"wall_albedo": [1.0, 0.5]},
                            "methods": ["local"], "metrics": ["mse"], "spp": 1, "ref_spp": 2})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    assert outcome.info["rebuilds"] == 1 and outcome.info["kinds"] == {"wall_albedo": "traversable (in place)"}
    store = Store(tmp_path / "cache")
    for r in outcome.rows:
        swept = store.get(r["render_key"])
        fresh = render("cornell-box", "local", spp=1, seed=0, resolution=16, wall_albedo=float(r["wall_albedo"]))
        assert np.array_equal(swept.image, fresh.image), r["wall_albedo"]
    dark = store.get(outcome.rows[1]["render_key"]).image
    assert not np.array_equal(store.get(outcome.rows[0]["render_key"]).image, dark)


def test_a_six_value_exponent_sweep_compiles_nothing_after_the_first(tmp_path, run_cli):
    # a fresh process, so the first value really meets new kernels
    code, _, err = run_cli("sweep", "cornell-box", "--set", "box_specular=0.3", "--param", "box_exponent=1:1000:6:log",
                           "--methods", "local,path", "--metrics", "relmse", "--res", "24", "--spp", "2",
                           "--ref-spp", "8", "--out", tmp_path / "out", "--cache", tmp_path / "cache", "-q")
    assert code == 0, err
    info = json.loads((tmp_path / "out" / "sweep.json").read_text())
    kernels = [t["kernels"] for t in sorted(info["tasks_run"], key=lambda t: t["id"])]
    assert len(kernels) == 6 and kernels[0] > 0 and kernels[1:] == [0] * 5, kernels
    assert info["rebuilds"] == 1


def test_a_tasks_renders_are_in_the_store_when_its_rows_are_written(tmp_path, monkeypatch):
    # a task's rows are handed over only once its renders are stored, however slow the writes (0.1 s here)
    import time
    put = Store.put
    monkeypatch.setattr(Store, "put", lambda self, key, result: time.sleep(0.1) or put(self, key, result))
    spec = sweep.spec_from({**SMALL, "grid": {"box_exponent": [10, 20, 30]}, "methods": ["local"]})
    cache, seen = tmp_path / "cache", []

    def check(result):
        store = Store(cache)
        for r in result["rows"]:
            assert store.get(r["render_key"]) is not None, (result["id"], r["method"])
        seen.append(result["id"])

    sweep.run(spec, tmp_path / "out", store=cache, plots=False, on_result=check)
    assert len(seen) == 3
    assert len(Store(cache).keys()) == 3 * 3          # per task both reference halves and local


def test_repeats_use_distinct_seeds_and_give_a_summary(tmp_path):
    spec = sweep.spec_from({**SMALL, "grid": {"box_exponent": [10]}, "methods": ["local"], "repeats": 3})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    rows = [r for r in outcome.rows if r["metric"] == "relmse"]
    assert [r["seed"] for r in rows] == ["0", "1", "2"] and len({r["value"] for r in rows}) == 3
    assert len({r["render_key"] for r in rows}) == 3
    summary = {r["metric"]: r for r in read_table(tmp_path / "out" / "summary.csv")}
    values = [float(r["value"]) for r in rows]
    mean = sum(values) / 3
    s = (sum((v - mean) ** 2 for v in values) / 2) ** 0.5
    assert summary["relmse"]["n"] == "3" and float(summary["relmse"]["mean"]) == pytest.approx(mean, rel=1e-12)
    # t_{0.975, 2} = 4.302653 (tables): the interval is mean ± 4.302653 s / sqrt(3)
    assert float(summary["relmse"]["ci95_high"]) - mean == pytest.approx(4.302653 * s / 3 ** 0.5, rel=1e-6)


def test_method_options_are_swept_and_unchanged_renders_come_from_the_store(tmp_path):
    spec = sweep.spec_from({**SMALL, "grid": {"local.ambient": [0.0, 0.2]}, "methods": ["local", "path"],
                            "metrics": ["missing_energy"]})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    by = {(r["local.ambient"], r["method"]): r for r in outcome.rows}
    assert by[("0.0", "local")]["value"] != by[("0.2", "local")]["value"]
    # path does not read local's ambient: one render, the second point's a store hit
    assert by[("0.0", "path")]["render_key"] == by[("0.2", "path")]["render_key"]
    assert by[("0.0", "path")]["value"] == by[("0.2", "path")]["value"]


def test_a_finished_sweep_rerun_renders_nothing_and_keeps_the_table(small):
    before = (small.out / "results.csv").read_text()
    again = sweep.run(sweep.spec_from(SMALL), small.out, store=small.out.parent / "cache", plots=False)
    assert again.info["done_before"] == 4 and again.info["tasks_run"] == []
    assert (small.out / "results.csv").read_text() == before


def test_a_folder_of_another_sweep_is_refused(small):
    from local_shading.errors import InputError
    with pytest.raises(InputError, match="holds another sweep .*spp"):
        sweep.run(sweep.spec_from({**SMALL, "spp": 4}), small.out)


def test_a_torn_line_and_a_partial_task_are_dropped_on_resume(tmp_path):
    from compare.sweep.results import Results
    results = Results(tmp_path / "results.csv", ["x"], [("local", "mse"), ("local", "psnr")])
    results.open()
    row = {"scene": "s", "repeat": 0, "seed": 0, "x": 1.0, "method": "local", "value": 0.5, "spp": 1,
           "ref_spp": 2, "seconds": 0.1, "render_key": "k", "variant": "v", "lightgap": "0", "mitsuba": "3",
           "drjit": "1"}
    results.append([{**row, "point": 0, "metric": "mse"}, {**row, "point": 0, "metric": "psnr"}])
    results.append([{**row, "point": 1, "metric": "mse"}])                 # a task cut after one row
    with open(tmp_path / "results.csv", "a") as f:
        f.write("s,2,0,0,1.0,local,ps")                                   # a line cut by SIGKILL
    assert results.open() == {("s", 0, 0)}
    assert len(read_table(tmp_path / "results.csv")) == 2


@pytest.mark.parametrize("executor", ["process", "dask"])
def test_every_executor_gives_the_same_table(small, tmp_path, executor):
    outcome = sweep.run(sweep.spec_from(SMALL), tmp_path / "out", executor, workers=2,
                        store=tmp_path / "cache", plots=False)
    assert numbers(outcome.rows) == numbers(small.rows)


def test_a_dask_worker_killed_mid_sweep_is_retried_and_the_table_is_exact(small, tmp_path):
    import os
    import signal
    from distributed import Client, LocalCluster
    spec = sweep.spec_from({**SMALL, "grid": {"wall_albedo": [0.5, 0.8], "box_exponent": [10, 1000],
                                              "fov": [39.3, 30.0]}})
    reference = sweep.run(spec, tmp_path / "inprocess", store=tmp_path / "cache-a", plots=False)
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        pids = list(client.run(os.getpid).values())

        def kill_one(result):
            if not killed:
                victim = result["pid"] if result["pid"] in pids else pids[0]
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

        outcome = sweep.run(spec, tmp_path / "dask", "dask", store=tmp_path / "cache-b", client=client,
                            on_result=kill_one, plots=False)
    assert killed
    assert numbers(outcome.rows) == numbers(reference.rows)
    keys = [(r["point"], r["repeat"], r["method"], r["metric"]) for r in outcome.rows]
    assert len(keys) == len(set(keys)) == 8 * 2 * 2


def test_a_malformed_spec_lists_every_error_and_renders_nothing(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('scene = "cornell-box"\nmetrics = ["relmse", "sharpness"]\nref_spp = 5\n'
                    '[grid]\nshininess = [1, 2]\nwall_albedo = "0.1:0.9:zero"\nbox_exponent = [10, 1e9]\n')
    assert main(["sweep", "--spec", str(path), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lightgap: error:"), err
    for part in ("5 errors", "metrics: unknown metric sharpness", "ref_spp: the reference's spp must be even", "shininess: scene 'cornell-box' has no parameter",
                 "grid.wall_albedo: bad range '0.1:0.9:zero'", "box_exponent: scene 'cornell-box': parameter "
                 "'box_exponent' = 1e+09 is outside its range"):
        assert part in err[0], part
    assert not (tmp_path / "out").exists() and not (tmp_path / "c").exists()
    path.write_text('scene = "cornell-box"\n[grid]\n')
    assert main(["sweep", str(path)]) == 2
    assert "empty grid" in capsys.readouterr().err


def test_a_grid_above_the_cap_is_refused_with_its_size():
    from local_shading.errors import InputError
    with pytest.raises(InputError, match=r"200 x 100 points x 1 repeats = 20000 tasks, more than the cap of 10000"):
        sweep.spec_from({"scene": "cornell-box", "grid": {"wall_albedo": "0:1:200", "box_exponent": "1:10:100"}})


def test_ranges_lists_and_zipped_parameters_from_a_toml_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('scenes = ["cornell-box", "cornell-box-point"]\nmethods = ["local", "path"]\nrepeats = 2\n'
                    '[params]\nresolution = 16\n[grid]\nwall_albedo = "0.2:0.8:4"\n'
                    '[[zip]]\nbox_specular = [0.0, 0.1, 0.2]\nbox_exponent = "10:1000:3:log"\n'
                    'local.ambient = [0.0, 0.05, 0.1]\n')
    spec = sweep.load(path)
    assert spec.axes[0].values == ((0.2, 0.4, 0.6, 0.8),)
    assert spec.axes[1].keys == ("box_specular", "box_exponent", "local.ambient")
    assert spec.axes[1].values[1] == (10.0, 100.0, 1000.0)
    assert len(spec.points()) == 12 and spec.task_count() == 2 * 12 * 2
    assert spec.points()[4] == {"wall_albedo": 0.4, "box_specular": 0.1, "box_exponent": 100.0,
                                "local.ambient": 0.05}


def test_the_command_line_takes_the_question_and_raw_keys(tmp_path, capsys):
    code = main(["sweep", "cornell-box", "--param", "white.diffuse_reflectance.value=0.3,0.6", "--set",
                 "box_specular=0.1", "--res", "16", "--spp", "2", "--ref-spp", "4", "--methods", "local",
                 "--metrics", "relmse", "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "c"), "-q"])
    assert code == 0
    out = capsys.readouterr().out
    assert "white.diffuse_reflectance.value" in out and "relmse" in out
    assert sorted(p.name for p in (tmp_path / "out" / "plots").iterdir()) == [
        "cornell-box-white.diffuse_reflectance.value.png"]


def test_the_shipped_examples_are_valid_sweeps():
    from pathlib import Path
    from compare.sweep.plan import classify, tasks
    for path in sorted((Path(__file__).parents[1] / "examples").glob("sweep-*")):
        spec = sweep.load(path)
        classify(tasks(spec)[:1])


def test_report_sweep_writes_a_page_with_the_plots_and_the_summary(small, tmp_path, capsys):
    assert main(["sweep-page", str(small.out), "--out", str(tmp_path / "report")]) == 0
    page = tmp_path / "report" / "sweep-out.html"
    assert capsys.readouterr().out.strip() == str(page)
    text = page.read_text()
    for png in ("cornell-box-wall_albedo.png", "cornell-box-box_exponent.png", "cornell-box-heatmap-relmse.png"):
        assert f'src="sweep-out/{png}"' in text and (tmp_path / "report" / "sweep-out" / png).stat().st_size > 1000
    # the table shows the summary's numbers
    first = read_table(small.out / "summary.csv")[0]
    assert f"{float(first['mean']):.4g}" in text and "traversable (in place)" in text


def test_report_sweep_of_an_unfinished_folder_is_one_line(tmp_path, capsys):
    assert main(["sweep-page", str(tmp_path), "--out", str(tmp_path / "r")]) == 2
    assert "not a finished sweep" in capsys.readouterr().err


XML = """<scene version="3.0.0">
    <default name="albedo" value="0.6"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film>
    </sensor>
    <bsdf type="diffuse" id="ball"><rgb name="reflectance" value="$albedo, 0.3, 0.2"/></bsdf>
    <shape type="sphere"><float name="radius" value="0.5"/><ref id="ball"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><translate y="-0.5"/><scale value="3"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <emitter type="point"><point name="position" x="1" y="2" z="1"/><rgb name="intensity" value="5"/></emitter>
</scene>
"""


def test_a_users_xml_is_swept_by_raw_traverse_keys_and_equals_compare(tmp_path, cold_worker):
    scene = tmp_path / "ball.xml"
    scene.write_text(XML)
    spec = sweep.spec_from({"scene": str(scene), "methods": ["direct"], "metrics": ["relmse", "missing_energy"],
                            "spp": 2, "ref_spp": 8, "grid": {"ball.reflectance.value": [[0.2, 0.3, 0.2],
                                                                                        [0.9, 0.3, 0.2]]}})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    assert outcome.info["rebuilds"] == 1 and len(outcome.rows) == 4
    # the in-place value equals the file's own $albedo parameter set to it
    result = comparison.run(str(scene), methods=["direct"], spp=2, ref_spp=8, metrics=["relmse", "missing_energy"],
                            store=Store(tmp_path / "fresh"), fit_ambient=False, albedo=0.9)
    swept = {r["metric"]: float(r["value"]) for r in outcome.rows if r["point"] == "1"}
    # to 1e-6, not bit for bit: this XML names no rfilter, so Mitsuba's gaussian spreads each sample over
    # neighbouring pixels, added with atomics in the threads' order; on a busy machine one render of one seed
    # differs from another by ~1 ulp in a few pixels (beside two busy loops: 2-3 images in 30; box filter: 1)
    assert swept == pytest.approx({"relmse": result.rows[0].values["relmse"],
                                   "missing_energy": result.rows[0].values["missing_energy"]}, rel=1e-6)


def test_a_point_light_moved_in_place_equals_a_scene_built_there(tmp_path, cold_worker):
    spec = sweep.spec_from({"scene": "cornell-box-point", "params": {"resolution": 16}, "methods": ["local"],
                            "metrics": ["relmse", "missing_energy"], "spp": 2, "ref_spp": 8,
                            "grid": {"light_height": [0.2, 0.7]}})
    outcome = sweep.run(spec, tmp_path / "out", store=tmp_path / "cache", plots=False)
    assert outcome.info["kinds"] == {"light_height": "traversable (in place)"} and outcome.info["rebuilds"] == 1
    result = comparison.run("cornell-box-point", methods=["local"], spp=2, ref_spp=8, store=Store(tmp_path / "f"),
                            metrics=["relmse", "missing_energy"], fit_ambient=False, resolution=16, light_height=0.7)
    swept = {r["metric"]: float(r["value"]) for r in outcome.rows if r["light_height"] == "0.7"}
    assert swept == {m: result.rows[0].values[m] for m in ("relmse", "missing_energy")}


def test_a_second_sweep_of_one_scene_in_a_process_loads_nothing_and_meets_no_new_kernel(tmp_path, cold_worker):
    def spec(exponents):
        return sweep.spec_from({**SMALL, "grid": {"box_exponent": exponents}, "methods": ["local"]})
    first = sweep.run(spec([10, 20]), tmp_path / "a", store=tmp_path / "ca", plots=False)
    second = sweep.run(spec([30, 40, 50]), tmp_path / "b", store=tmp_path / "cb", plots=False)
    assert first.info["rebuilds"] == 1 and second.info["rebuilds"] == 0
    assert [t["kernels"] for t in second.info["tasks_run"]] == [0, 0, 0]
    # the scene the first sweep left behind gives the numbers a freshly loaded one gives
    sweep_worker.release()
    fresh = sweep.run(spec([30, 40, 50]), tmp_path / "c", store=tmp_path / "cc", plots=False)
    assert fresh.info["rebuilds"] == 1 and numbers(fresh.rows) == numbers(second.rows)


def test_a_raw_key_one_sweep_set_never_leaks_into_the_next(tmp_path, cold_worker):
    scene = tmp_path / "ball.xml"
    scene.write_text(XML.replace('<emitter type="point">', '<emitter type="point" id="lamp">'))
    base = {"scene": str(scene), "methods": ["direct"], "metrics": ["relmse", "missing_energy"], "spp": 2,
            "ref_spp": 8}
    lamp = sweep.spec_from({**base, "grid": {"lamp.intensity.value": [[5, 5, 5], [8, 8, 8]]}})
    sweep.run(sweep.spec_from({**base, "grid": {"ball.reflectance.value": [[0.9, 0.3, 0.2]]}}), tmp_path / "a",
              store=tmp_path / "cache", plots=False)
    after = sweep.run(lamp, tmp_path / "b", store=tmp_path / "cache", plots=False)
    assert after.info["rebuilds"] == 1           # the ball's reflectance was left at 0.9: reloaded
    sweep_worker.release()
    fresh = sweep.run(lamp, tmp_path / "c", store=tmp_path / "fresh", plots=False)
    # to 1e-6, not bit for bit: the XML's default gaussian film filter sums neighbours' samples with atomics
    # (see above); a leaked reflectance (0.9 instead of the file's 0.7) moves these numbers by far more
    assert_same_table(after.rows, fresh.rows)


def test_describe_says_which_parameters_sweep_in_place(capsys):
    assert main(["sweep", "cornell-box", "--describe"]) == 0
    lines = {line.split()[1]: line.split()[0] for line in capsys.readouterr().out.splitlines()[:-1]}
    assert lines == {"resolution": "structural", "fov": "structural", "material": "structural",
                     "wall_albedo": "traversable", "box_specular": "traversable", "box_exponent": "traversable",
                     "light_size": "structural"}
