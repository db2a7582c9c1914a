"""Integrator ``raster``: the scene drawn by a real OpenGL rasterizer, in a child process.

.. pluginparameters::

 * - shading
   - |string|
   - ``phong`` (lighting per pixel, in the fragment shader) or ``gouraud`` (per vertex, in the
     vertex shader, colours interpolated). Default: ``phong``.

Mitsuba calls :meth:`RasterIntegrator.render` like any integrator's; it hands the scene's
triangles, materials, lights and camera (:mod:`local_shading.raster.scene_data`) to
:mod:`local_shading.raster.worker`, which runs in a separate Python process (Mesa's llvmpipe links
its own libLLVM, which must not meet drjit's), and returns the worker's image as the film's
tensor. spp sets supersampling: k × k samples per pixel on a regular grid, k = round(√spp)
clamped to 1..4, box-filtered. The image is deterministic (no random numbers). Rendering time
(GPU side, without the process start) is kept in :data:`LAST_SECONDS`.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import drjit as dr
import mitsuba as mi

from local_shading.errors import InputError

from . import scene_data

__all__ = ["LAST", "RasterIntegrator", "register", "run_worker", "WORKER"]

WORKER = Path(__file__).with_name("worker.py")
LAST = {"seconds": 0.0, "notes": []}


class RasterIntegrator(mi.SamplingIntegrator):
    def __init__(self, props=mi.Properties()):
        super().__init__(props)
        self.shading = str(props.get("shading", "phong"))
        if self.shading not in ("phong", "gouraud"):
            raise InputError(f"raster: unknown shading '{self.shading}' (valid: phong, gouraud)")

    def render(self, scene, sensor=0, seed=0, spp=0, develop=True, evaluate=True):
        """The whole image, drawn by OpenGL in a child process. See :meth:`mitsuba.Integrator.render`."""
        spp = int(spp) or 1
        k = max(1, min(4, round(math.sqrt(spp))))
        data, notes = scene_data.extract(scene, self.shading, k)
        image, seconds = run_worker(data)
        LAST.update(seconds=seconds, notes=notes)
        self.last_info = {"gl_seconds": seconds, "left_out": notes}   # into the render's provenance
        return mi.TensorXf(np.ascontiguousarray(image, dtype=np.float32))

    def sample(self, scene, sampler, ray, medium=None, active=True):
        """Refused: a rasterizer has no per-ray sample. See :meth:`mitsuba.SamplingIntegrator.sample`."""
        raise InputError("raster draws whole images; it has no per-ray sample()")

    def to_string(self):
        """A one-line description. See :meth:`mitsuba.Object.to_string`."""
        return f"RasterIntegrator[shading={self.shading}]"


def run_worker(data: dict, timeout: float = 600.0):
    """Run the GL worker on ``data``; (image HxWx3 float32, seconds). InputError without OpenGL."""
    with tempfile.TemporaryDirectory(prefix="lightgap-raster-") as folder:
        source, result = Path(folder) / "in.npz", Path(folder) / "out.npz"
        np.savez(source, **data)
        env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
        done = subprocess.run([sys.executable, str(WORKER), str(source), str(result)], capture_output=True,
                              text=True, env=env, timeout=timeout)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
            if "No module named 'moderngl'" in done.stderr:
                last = "moderngl is not installed (pip install 'lightgap[raster]')"
            raise InputError(f"raster: {last}")
        out = np.load(result)
        return out["image"], float(out["seconds"])


_registered: set = set()


def register() -> None:
    """Register ``raster`` for the active variant (Mitsuba keeps one registry per variant)."""
    if mi.variant() in _registered:
        return
    mi.register_integrator("raster", lambda props: RasterIntegrator(props))
    _registered.add(mi.variant())
