"""Parameter sweeps: in place through mi.traverse, no recompilation, the same table on every executor."""

import json

import drjit as dr
import numpy as np
import pytest

from compare import sweep
from compare.cli import main
from compare.render import render
from local_shading.errors import InputError

SPEC = {"scene": "cornell-box", "params": {"resolution": 16, "box_specular": 0.1},
        "methods": ["local", "depth:3"], "spp": 2, "ref_spp": 16, "metrics": ["relmse", "missing_energy"],
        "grid": {"box.exponent": [10, 1000], "white.diffuse_reflectance.value": [0.5, [0.8, 0.7, 0.6]]}}


def without_time(rows):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


@pytest.fixture(scope="module")
def inprocess_rows():
    return sweep.run(sweep.parse(SPEC))


def test_a_grid_point_equals_a_scene_built_with_that_value(inprocess_rows):
    # the sweep changes box.exponent in place; building the scene with box_exponent=1000 must agree
    row = next(r for r in inprocess_rows if r["box.exponent"] == 1000 and r["white.diffuse_reflectance.value"] == 0.5
               and r["method"] == "local")
    params = dict(resolution=16, box_specular=0.1, box_exponent=1000)
    plan = sweep.parse({**SPEC, "grid": {"white.diffuse_reflectance.value": [0.5]}, "params": params})
    expected = sweep.run(plan)[0]
    assert expected["relmse"] == row["relmse"] and expected["missing_energy"] == row["missing_energy"]
    # and the rows do respond to the grid
    values = {(r["box.exponent"], str(r["white.diffuse_reflectance.value"])): r["missing_energy"]
              for r in inprocess_rows if r["method"] == "local"}
    assert len(set(values.values())) == 4


def test_the_cached_scene_is_left_as_it_was(inprocess_rows):
    # after a sweep, an ordinary render of the same scene sees its own parameters again
    a = render("cornell-box", "local", spp=2, resolution=16, box_specular=0.1).image
    b = render("cornell-box", "local", spp=2, resolution=16, box_specular=0.1, box_exponent=30.0).image
    assert np.array_equal(a, b)


def test_grid_points_after_the_first_compile_nothing():
    plan = sweep.parse({**SPEC, "grid": {"box.exponent": [5, 50, 500, 5000]}})
    tasks = list(enumerate(plan.points()))
    sweep.run_points(plan.as_dict(), tasks[:1])
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        rows = sweep.run_points(plan.as_dict(), tasks[1:])
        history = dr.kernel_history()
    assert len(rows) == 6
    assert not [k for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit")]


@pytest.mark.parametrize("executor", ["process", "dask"])
def test_every_executor_gives_the_same_table(inprocess_rows, executor):
    rows = sweep.run(sweep.parse(SPEC), executor, workers=2)
    assert without_time(rows) == without_time(inprocess_rows)


def test_sweep_command_writes_the_table(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({**SPEC, "grid": {"box.exponent": [10, 100]}}))
    assert main(["sweep", str(path), "--out", str(tmp_path / "t.csv"), "--plot", str(tmp_path / "p.png"), "-q"]) == 0
    assert (tmp_path / "p.png").stat().st_size > 1000
    out = capsys.readouterr().out
    assert "box.exponent" in out and "depth:3" in out
    lines = (tmp_path / "t.csv").read_text().strip().splitlines()
    assert lines[0].startswith("task,box.exponent,method") and len(lines) == 1 + 4


@pytest.mark.parametrize("content, message", [
    ("{not json", "malformed JSON at line 1"),
    ('{"scene": "cornell-box"}', "needs at least 'scene' and 'grid'"),
    ('{"scene": "nope", "grid": {"a": [1]}}', "unknown scene 'nope'"),
    ('{"scene": "cornell-box", "grid": {}}', "non-empty object"),
    ('{"scene": "cornell-box", "grid": {"box.exponent": "lots"}}', "non-empty list"),
    ('{"scene": "cornell-box", "grid": {"box.exponent": [true]}}', "values are numbers"),
    ('{"scene": "cornell-box", "grid": {"box.exponent": [1]}, "colour": 1}', "unknown field colour"),
    ('{"scene": "cornell-box", "grid": {"box.exponent": [1]}, "spp": -4}', "spp must"),
    ('{"scene": "cornell-box", "params": {"resolution": 8}, "grid": {"box.shininess": [1]}}',
     "no parameter 'box.shininess'"),
])
def test_bad_sweep_files_are_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["sweep", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lightgap: error:") and message in err[0], err


def test_bad_executor():
    with pytest.raises(InputError, match="unknown executor 'gpu'"):
        sweep.run(sweep.parse(SPEC), "gpu")


def test_the_shipped_example_is_a_valid_sweep():
    from pathlib import Path
    plan = sweep.load(Path(__file__).parents[1] / "examples" / "sweep-exponents.json")
    assert len(plan.points()) == 9
    sweep.check_keys(plan)
