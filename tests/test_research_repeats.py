"""`research --repeats 2`: each value is the mean over seeds 0 and 1 against the one reference, and its ±
adds the standard error over the repeats (|a − b| / 2 for two) to the reference's ± in quadrature."""

import csv
import math

import pytest
from test_research import SCENE_XML, run_main

from compare import comparison
from compare.engine.reference import reference
from compare.engine.render import SceneSpec
from compare.engine.store import Store

METRICS = ("mse", "missing_energy")


def test_two_repeats_are_averaged_with_their_spread(tmp_path):
    scene = tmp_path / "sphere.xml"
    scene.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>'))
    out, cache = tmp_path / "out", tmp_path / "cache"
    code, _, stderr = run_main(["research", "--scenes", str(scene), "--methods", "local,path", "--spp", "2",
                                "--ref-spp", "16", "--repeats", "2", "--metrics", ",".join(METRICS),
                                "--out", str(out), "--cache", str(cache)])
    assert code == 0, stderr
    with open(out / "tables.csv", newline="") as f:
        rows = {(r["method"], r["metric"]): r for r in csv.DictReader(f)}
    store, spec = Store(cache), SceneSpec.of(str(scene))
    ref = reference(store, spec, 16, 0, "path")
    for method in ("local", "path"):
        per_seed = [comparison.measure_pair(ref, store.render(spec, method, 2, seed).image, METRICS, 0.01)
                    for seed in (0, 1)]
        for metric in METRICS:
            (a, pm_a), (b, pm_b) = [(values[metric], spread[metric]) for values, spread, _, _ in per_seed]
            row = rows[(method, metric)]
            assert float(row["value"]) == pytest.approx((a + b) / 2, rel=1e-12)
            assert a != b      # two seeds: two different images
            assert float(row["plus_minus"]) == pytest.approx(math.hypot((pm_a + pm_b) / 2, abs(a - b) / 2), rel=1e-9)
