"""`report --equal-time S`: each method's spp comes from a calibration, and its render takes about S.

Render times on two shared cores scatter (other jobs, the timer, a kernel launch): a method's
measured time must lie within a factor FACTOR of S, both ways. The calibration's line fit is
checked exactly on made-up points."""

import csv
import json

import pytest

from compare.research import calibrate
from test_research import SCENE_XML, run_main

EQUAL_TIME_S = 1.0
FACTOR = 3.0


@pytest.fixture(scope="module")
def equal_time(tmp_path_factory):
    folder = tmp_path_factory.mktemp("equal-time")
    scene = folder / "sphere.xml"
    scene.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>'))
    out = folder / "out"
    argv = ["report", "--scenes", str(scene), "--methods", "local,path", "--ref-spp", "16",
            "--metrics", "mse,missing_energy", "--equal-time", str(EQUAL_TIME_S),
            "--out", str(out), "--cache", str(folder / "cache")]
    code, _, stderr = run_main(argv)
    assert code == 0, stderr
    with open(out / "tables.csv", newline="") as f:
        return {"rows": list(csv.DictReader(f)), "out": out, "argv": argv,
                "calibration": json.loads((out / "tables.json").read_text())["equal_time"]["sphere"]}


def test_each_method_renders_for_about_the_equal_time(equal_time):
    by_method = {r["method"]: r for r in equal_time["rows"] if r["metric"] == "mse"}
    assert set(by_method) == {"local", "path"}
    for method, row in by_method.items():
        seconds = float(row["seconds"])
        assert EQUAL_TIME_S / FACTOR <= seconds <= EQUAL_TIME_S * FACTOR, (method, seconds, row["spp"],
                                                                           equal_time["calibration"][method])
    # local is the cheaper method per sample: at equal time it gets more samples
    assert int(by_method["local"]["spp"]) > int(by_method["path"]["spp"]) > 1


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
