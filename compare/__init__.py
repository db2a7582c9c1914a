"""lightgap's comparison engine: where local illumination meets global illumination.

A path-traced reference and direct lighting alone, on a tiny Cornell box (a doctest: it
runs with the test suite, so it is kept small; the README shows real sizes):

>>> from compare import render, metrics
>>> ref = render("cornell-box", "path", spp=16, resolution=16)
>>> test = render("cornell-box", "direct", spp=4, resolution=16)
>>> values = metrics.compute(ref.image, test.image, ["relmse", "missing_energy"])
>>> 0 < values["missing_energy"] < 1        # direct light misses what bounces
True
"""

import local_shading  # noqa: F401  (backend first)

from . import metrics  # noqa: E402
from .engine.render import Render, SceneSpec, render  # noqa: E402
from .studies import comparison  # noqa: E402

__all__ = ["Render", "SceneSpec", "comparison", "metrics", "render"]
