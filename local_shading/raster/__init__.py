"""Method ``raster``: the lecture's rasterizer — the same scene drawn by OpenGL (Mesa llvmpipe, headless EGL).

``compare.engine.methods`` registers the integrator (:mod:`local_shading.raster.integrator`) on first use; the
OpenGL work runs in :mod:`local_shading.raster.worker`, a separate process.
"""

from .integrator import LAST, RasterIntegrator, register, run_worker

__all__ = ["LAST", "RasterIntegrator", "register", "run_worker"]
