"""The radiosity page's noise split takes seed 0's image from the render store: exactly the split of two solves."""

import numpy as np

from compare.engine import methods as methods_mod
from compare.engine.render import SceneSpec, load_scene, render_loaded
from global_shading.radiosity import study

METHOD = "radiosity:patches=150,adaptive=0"     # a small mesh: three solves in a second


def test_a_given_first_render_gives_the_split_of_two_solves():
    spec = SceneSpec.of("cornell-box", resolution=16, material="mitsuba")
    reference = render_loaded(load_scene(spec), spec, "path", 64, 7).image.astype(np.float64)
    first = render_loaded(load_scene(spec), spec, METHOD, 4, 0)        # the engine's render: solve seed = seed 0
    options = {k: v for k, v in methods_mod.parse(METHOD).integrator().items() if k != "type"}
    solved = study.noise_and_discretisation(load_scene(spec), reference, options, spp=4)
    reused = study.noise_and_discretisation(load_scene(spec), reference, options, spp=4,
                                            first=(first.image, first.provenance["integrator"]))
    for key in ("patches", "relmse", "noise", "discretisation", "mean_ratio"):
        assert reused[key] == solved[key], key
    assert solved["relmse"][0] != solved["relmse"][1]      # the two seeds' solves differ: the split sees which is which
    assert reused["seconds"] > 0
