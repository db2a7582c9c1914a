"""door-ajar (Veach's door scene, issue 25 §4): what its caption claims, and bdpt unbiased on it.

The equal-time ranking of path, ptracer and bdpt on it is a benchmark (bench/bench_door.py), not a test.
"""

import mitsuba as mi
import numpy as np
import pytest

import global_shading  # noqa: F401  (registers bdpt)
import mitsuba_scenes

from stats import mean_and_stderr

DEPTH = 5


def load(**params):
    return mi.load_dict(mitsuba_scenes.build("door-ajar", **params))


@pytest.mark.parametrize("method", ["path", "ptracer", "bdpt", "local"])
def test_with_the_door_shut_the_room_is_black(method):
    """The room is lit only through the door: shut (door_angle=0), every pixel is exactly 0 under every method,
    while the same renders with the door ajar are not black (so the zero is the door's, not the method's)."""
    options = {"type": method} if method == "local" else {"type": method, "max_depth": DEPTH}
    integrator = mi.load_dict(options)
    shut = np.array(mi.render(load(resolution=16, door_angle=0.0), integrator=integrator, spp=16, seed=1))
    assert np.count_nonzero(shut) == 0, f"{method}: {np.count_nonzero(shut)} channels lit, max {shut.max():g}"
    if method != "local":          # local shading has no indirect light: the room it sees is black either way
        ajar = np.array(mi.render(load(resolution=16), integrator=integrator, spp=16, seed=1))
        assert ajar.mean() > 0.01, f"{method}: the room with the door ajar is black too ({ajar.mean():g})"


@pytest.fixture(scope="module")
def means():
    """Image means of 8 independent renders (24², max_depth 5) of bdpt (128 spp) and path (1024 spp: it rarely finds the gap)."""
    scene = load(resolution=24)
    out = {}
    for method, spp, offset in (("bdpt", 128, 0), ("path", 1024, 100)):
        integrator = mi.load_dict({"type": method, "max_depth": DEPTH})
        out[method] = np.array([np.array(mi.render(scene, integrator=integrator, spp=spp, seed=offset + i)).mean()
                                for i in range(8)])
    return out


def test_bdpt_mean_equals_path_mean(means):
    """bdpt's image mean equals path's within 3 combined standard errors, and those 3 SE are under 8 % of
    the mean (the test would see an 8 % bias)."""
    (b, se_b), (p, se_p) = (mean_and_stderr(means[m]) for m in ("bdpt", "path"))
    se = float(np.hypot(se_b, se_p))
    assert abs(b - p) <= 3 * se, f"bdpt {b:.5g} ± {se_b:.2g} vs path {p:.5g} ± {se_p:.2g}"
    assert 3 * se < 0.08 * p, f"no power: 3 SE = {3 * se:.3g} against a mean of {p:.4g}"
