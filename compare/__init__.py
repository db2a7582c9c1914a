"""lightgap's comparison engine: where local illumination meets global illumination.

>>> from compare import render, comparison, metrics
>>> ref = render("cornell-box", "path", spp=256, resolution=64)
>>> test = render("cornell-box", "direct", spp=16, resolution=64)
>>> metrics.compute(ref.image, test.image)
"""

import local_shading  # noqa: F401  (backend first)

from . import metrics  # noqa: E402
from .render import Render, SceneSpec, render  # noqa: E402

__all__ = ["Render", "SceneSpec", "metrics", "render"]
