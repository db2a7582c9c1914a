"""§7's uniform sky under local: the open floor's grain is Monte Carlo noise that falls as 1/√spp (64 px)."""

import numpy as np

from compare.lecture import light_sources, quality
from compare.lecture.context import Context
from compare.lecture.model import Section

SMALL = quality.Quality("test", 64, 2, 16, 16, 4, (1,))


def test_open_floor_noise_halves_for_four_times_the_samples(tmp_path, store):
    ctx = Context(tmp_path, SMALL, store)
    ctx.section = "light-sources"
    s = Section("light-sources", 7, "t", [])
    sky = ctx.render("light-types", "local", light="ambient")
    light_sources._ambient(ctx, s, (sky, ctx.render("light-types", "path", 8, light="ambient")))
    v = s.values["sky_noise"]
    assert v["spp"] == SMALL.spp and v["noise"] > 0.05
    assert 0.35 < v["noise at 4× spp"] / v["noise"] < 0.65
    c = next(c for c in s.claims if c.text.startswith("The grain of the uniform-sky"))
    assert c.holds and f"{100 * v['noise']:.0f} %" in c.text
    # a noiseless floor (a constant image) would have no grain: the measure is the noise, not the shading
    assert light_sources.open_floor_noise(np.ones((4, 4, 3)), np.ones((4, 4), bool)) == 0.0
