"""§7's directional light against the point light on light-types (64 px local renders): the claims' numbers,
and the shadow geometry checked by brute force from the scene's own light and ball."""

import numpy as np
import pytest

import mitsuba_scenes
from compare.lecture import directional, light_sources, quality
from compare.lecture.common import erode, plane
from compare.lecture.context import Context
from compare.lecture.model import Section

SMALL = quality.Quality("test", 64, 2, 16, 16, 4, (1,))


@pytest.fixture(scope="module")
def section(tmp_path_factory, store):
    ctx = Context(tmp_path_factory.mktemp("directional"), SMALL, store)
    ctx.section = "light-sources"
    p, n = ctx.positions("light-types")
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    s = Section("light-sources", 7, "t", [])
    directional.add(ctx, s, floor, light_sources.BALL)
    return s, p, floor


def test_directional_irradiance_is_flat_and_point_follows_cos_over_d2(section):
    s, _, _ = section
    v = s.values["directional"]
    assert v["directional spread"] < 0.01 < 0.1 < v["point spread"]
    assert v["point E d²/cos spread"] < 0.05 < v["point spread"] / 2
    assert s.claims[0].holds


def test_shadows_parallel_under_directional_widening_under_point(section):
    s, p, floor = section
    v = s.values["directional"]
    assert v["directional shadow reach"] == pytest.approx(1.0, abs=0.1)
    # a cone from the light through the ball: at the floor's farthest shadow point it is wider than the ball
    light = np.array(mitsuba_scenes.build("light-types", light="point")["light"]["position"], float)
    centre, r = np.array(light_sources.BALL[0]), light_sources.BALL[1]
    assert v["point shadow reach"] > 1.15
    # the widest the cone can be on this floor: r × (farthest floor distance from light along the axis) / |c − light|
    q = p[floor]
    axis = (centre - light) / np.linalg.norm(centre - light)
    t = (q - light) @ axis
    assert v["point shadow reach"] < 1.02 * t.max() / np.linalg.norm(centre - light) / np.sqrt(1 - (r / np.linalg.norm(centre - light)) ** 2)
    assert s.claims[1].holds
    assert not s.claims[1].predicate({**v, "directional shadow reach": 1.2})
