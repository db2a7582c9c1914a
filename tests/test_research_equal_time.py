"""`research --equal-time S`: each method's spp comes from a calibration of its cost, t(n) = a + b·n.

The calibration's clock is replaced here by made-up costs per method (the renders themselves are
real): the chosen spp is then exactly (S − a)/b, whatever machine runs the test. Real timings
belong in bench/ (bench_research.py), never in a test. A method whose budget exceeds the memory
cap is flagged "equal time not met" in tables.csv and on the page."""

import csv
import json
import types

import pytest

from compare.research import calibrate, tables
from test_research import SCENE_XML, run_main

EQUAL_TIME_S = 1.0
COST = {"local": (0.01, 0.001), "path": (0.02, 0.01)}     # (a seconds, b seconds per spp)
SIZE = 24 * 24
CAP_SPP = 64                                               # the memory cap the second run imposes


def fake_render(mi_scene, spec, method, spp, seed):
    a, b = COST[method.name]
    return types.SimpleNamespace(seconds=a + b * spp)


def _report(folder, name, max_samples=None):
    scene = folder / "sphere.xml"
    scene.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>'))
    out = folder / name
    argv = ["research", "--scenes", str(scene), "--methods", "local,path", "--ref-spp", "16",
            "--metrics", "mse,missing_energy", "--equal-time", str(EQUAL_TIME_S),
            "--out", str(out), "--cache", str(folder / "cache")]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(calibrate, "render_loaded", fake_render)
        if max_samples:
            patch.setattr(calibrate, "MAX_SAMPLES", max_samples)
        code, _, stderr = run_main(argv)
    assert code == 0, stderr
    with open(out / "tables.csv", newline="") as f:
        return {"rows": list(csv.DictReader(f)), "out": out, "argv": argv,
                "calibration": json.loads((out / "tables.json").read_text())["equal_time"]["sphere"]}


@pytest.fixture(scope="module")
def equal_time(tmp_path_factory):
    return _report(tmp_path_factory.mktemp("equal-time"), "out")


@pytest.fixture(scope="module")
def capped(tmp_path_factory):
    return _report(tmp_path_factory.mktemp("equal-time-capped"), "capped", max_samples=SIZE * CAP_SPP)


def test_each_method_gets_the_spp_its_cost_fits_into_the_equal_time(equal_time):
    """spp = (S − a)/b of each method's calibrated cost: local 990, path 98; the cheaper method gets more samples."""
    by_method = {r["method"]: r for r in equal_time["rows"] if r["metric"] == "mse"}
    for method, (a, b) in COST.items():
        assert int(by_method[method]["spp"]) == int((EQUAL_TIME_S - a) / b)
        cal = equal_time["calibration"][method]
        assert cal["seconds_per_spp"] == pytest.approx(b) and cal["overhead_s"] == pytest.approx(a)
        assert cal["capped"] is False
    assert int(by_method["local"]["spp"]) > int(by_method["path"]["spp"]) > 1


def test_a_method_capped_by_memory_is_flagged_in_the_table_and_on_the_page(capped):
    """path's budget (98 spp) above a 64-spp memory cap -> spp 64, 'equal time not met: capped by memory' in
    tables.csv and on the page; local is capped too (990 > 64) and says so."""
    notes = {r["method"]: (int(r["spp"]), r["note"]) for r in capped["rows"] if r["metric"] == "mse"}
    for method in COST:
        spp, note = notes[method]
        assert spp == CAP_SPP and note.startswith("equal time not met: capped by memory at 64 spp")
    assert "equal time not met: capped by memory at 64 spp" in (capped["out"] / "index.html").read_text()


def test_the_note_flags_a_render_more_than_ten_percent_off_its_budget():
    measured = types.SimpleNamespace(calibration=types.SimpleNamespace(capped=False), spp=10, seconds=1.0)
    assert tables.equal_time_note(measured, 1.09) == ""
    assert tables.equal_time_note(measured, 1.2) == "equal time not met: 1 s of 1.2 s"
    assert tables.equal_time_note(types.SimpleNamespace(calibration=None), 1.2) == ""     # not calibrated


def test_the_page_states_the_equal_time_and_the_calibration(equal_time):
    page = (equal_time["out"] / "index.html").read_text()
    assert "equal time" in page and f"fills {EQUAL_TIME_S:g} s" in page and "ms/spp" in page


def test_a_re_run_reuses_the_calibration_and_renders_nothing_to_calibrate(equal_time, monkeypatch):
    """The same command again (same folder, cache and machine): no calibration render, the same spp and
    table, and the page and tables.json say the calibration is an earlier run's."""
    before = (equal_time["out"] / "tables.csv").read_text()
    calls = []
    monkeypatch.setattr(calibrate, "render_loaded", lambda *args: calls.append(args) or pytest.fail("calibrated"))
    code, _, stderr = run_main(equal_time["argv"])
    assert code == 0, stderr
    assert calls == [] and (equal_time["out"] / "tables.csv").read_text() == before
    again = json.loads((equal_time["out"] / "tables.json").read_text())["equal_time"]["sphere"]
    for method, first in equal_time["calibration"].items():
        assert again[method] == {**first, "reused": True} and first["reused"] is False
    assert "(from memo.json: an earlier run&#39;s)" in (equal_time["out"] / "index.html").read_text()


def test_the_calibration_line_goes_through_the_last_two_points():
    assert calibrate.fit([(1, 1.0), (4, 0.3), (16, 0.9)]) == pytest.approx((0.1, 0.05))
    assert calibrate.fit([(4, 0.5), (16, 0.4)]) == pytest.approx((0.0, 0.4 / 16))   # times did not grow
