r"""Integrator ``radiosity``: the classic finite-element global illumination of diffuse scenes.

    B_i = B_e,i + ρ_i Σ_j F_ij B_j ,        L = B / π

Every diffuse surface is cut into patches (:mod:`~global_shading.patches`), the
form factors F_ij are estimated by casting rays through Mitsuba
(:mod:`~global_shading.form_factors`), delta lights shoot their light onto the
patches first (:mod:`~global_shading.radiosity.lights`), the system is solved
(:mod:`~global_shading.solve`), and the solution is displayed by casting the
camera's rays into the patches: one value per patch (``flat``) or values at the
vertices interpolated across each triangle (``gouraud``), optionally with the
local Phong specular term of the delta lights added (``specular``). Every
material is treated as diffuse with its diffuse albedo: glossy highlights and
mirror or glass transport are what radiosity cannot show.

.. pluginparameters::

 * - patch_size
   - |float|
   - Longest patch edge in scene units (default: unset, ``patches`` decides).
 * - patches
   - |int|
   - About this many patches in all, when ``patch_size`` is unset (default: 2000).
 * - rays
   - |int|
   - Form-factor rays per patch (default: 256).
 * - solver
   - |string|
   - ``jacobi`` (default), ``gauss-seidel`` or ``shooting`` (progressive, no stored F).
 * - tolerance
   - |float|
   - Stop at this relative residual (default: 1e-4; 0 runs to ``iterations``).
 * - iterations
   - |int|
   - At most this many iterations; for Jacobi, K iterations = light of at most K bounces
     (default: -1, until ``tolerance``).
 * - display
   - |string|
   - ``flat`` (default) or ``gouraud``.
 * - specular
   - |bool|
   - Add the Phong specular term of the delta lights at the visible point (default: false).

The render's seed seeds the form factors: same seed, same image, bit for bit.
After a render, :attr:`RadiosityIntegrator.last_info` holds the solve's patches,
iterations, residual and timings.

References
----------
C. M. Goral, K. E. Torrance, D. P. Greenberg, B. Battaile, "Modeling the interaction
of light between diffuse surfaces", SIGGRAPH 1984.
M. F. Cohen, J. R. Wallace, *Radiosity and Realistic Image Synthesis*, 1993.
"""

from __future__ import annotations

import hashlib

import drjit as dr
import mitsuba as mi
import numpy as np

from local_shading.local import direct_light

from . import lights, options as options_mod, patches as patches_mod
from .options import DISPLAYS, check_options  # noqa: F401  (the names compare.methods checks with)
from .pipeline import Solution, solve  # noqa: F401


def _fingerprint(scene) -> str:
    """A digest of everything ``mi.traverse`` can change in the scene (a sweep edits scenes in place)."""
    digest = hashlib.sha1(str(id(scene)).encode())
    for key, value in sorted(mi.traverse(scene).items(), key=lambda kv: kv[0]):
        digest.update(key.encode())
        try:
            digest.update(np.asarray(getattr(value, "matrix", value)).tobytes())
        except Exception:
            digest.update(str(value).encode())
    return digest.hexdigest()


class RadiosityIntegrator(mi.SamplingIntegrator):
    def __init__(self, props: mi.Properties):
        mi.SamplingIntegrator.__init__(self, props)
        options = options_mod.from_properties(props)
        self.display = options.pop("display")
        self.specular = options.pop("specular")
        self.options = options
        self._solutions: dict = {}
        self._current = None
        self.last_info: dict | None = None
        # seeds the solve instead of the render's seed when set (to compare two solves under one camera)
        self.solve_seed: int | None = None

    # -- the solve, once per scene state and seed ----------------------------------------------

    def solution(self, scene, seed: int = 0) -> Solution:
        """The (cached) solution of ``scene`` with the form factors seeded by ``seed``."""
        return self._solved(scene, seed)[0]

    def _solved(self, scene, seed):
        seed = int(seed[0]) if dr.is_array_v(seed) else int(seed)
        key = (_fingerprint(scene), seed)
        if key not in self._solutions:
            solution = solve(scene, seed, **self.options)
            self._solutions = {key: (solution, self._display(solution))}   # keep one: they are large
        return self._solutions[key]

    def _display(self, solution: Solution):
        """The display scene: the patch mesh with L at its vertices (front, back) and per patch."""
        mesh = patches_mod.mesh(solution.patches, "display")
        front, back = solution.patches.vertex_values(solution.radiance)
        mesh.add_attribute("vertex_front", 3, mi.Float(front.astype(np.float32).reshape(-1)))
        mesh.add_attribute("vertex_back", 3, mi.Float(back.astype(np.float32).reshape(-1)))
        scene = mi.load_dict({"type": "scene", "display": mesh})
        per_patch = mi.Color3f(*solution.radiance.T.astype(np.float32))
        return scene, per_patch

    def render(self, scene, sensor=0, seed=0, spp=0, develop=True, evaluate=True):
        self._current = self._solved(scene, seed if self.solve_seed is None else self.solve_seed)
        self.last_info = self._current[0].info()
        return mi.SamplingIntegrator.render(self, scene, sensor, seed, spp, develop, evaluate)

    # -- one camera sample -----------------------------------------------------------------------

    def sample(self, scene, sampler, ray, medium=None, active=True):
        solution, (view, per_patch) = self._current
        tracer = solution.tracer
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        si = view.ray_intersect(ray, ray_flags=mi.RayFlags.Minimal, coherent=True, active=active)
        hit = active & si.is_valid()
        tri = dr.select(hit, si.prim_index, 0)
        front = dr.dot(ray.d, si.n) < 0
        if self.display == "gouraud":
            L = dr.select(front, si.shape.eval_attribute_3("vertex_front", si, hit),
                          si.shape.eval_attribute_3("vertex_back", si, hit))
        else:
            patch = dr.select(front, dr.gather(mi.Int32, tracer._front, tri, hit),
                              dr.gather(mi.Int32, tracer._back, tri, hit))
            valid = hit & (patch >= 0)
            L = dr.gather(mi.Color3f, per_patch, mi.UInt32(dr.maximum(patch, 0)), valid)
            L = dr.select(valid, L, 0.0)
        L = mi.Spectrum(dr.select(hit, L, 0.0))
        environment = scene.environment()
        if environment is not None:
            miss = active & ~si.is_valid()
            sky = dr.zeros(mi.SurfaceInteraction3f)
            sky.wi = -ray.d
            L += dr.select(miss, environment.eval(sky, miss), 0.0)
        if self.specular:
            L += self._specular(scene, ray, active)
        return L, hit, []

    def _specular(self, scene, ray, active):
        """The glossy part of the BSDF under each delta light at the visible point (shadowed)."""
        si = scene.ray_intersect(ray, active)
        lit = active & si.is_valid()
        glossy = mi.BSDFContext()
        glossy.type_mask = +mi.BSDFFlags.Glossy
        return direct_light(scene, si, si.bsdf(ray), [glossy], lit, lights.delta_emitters(scene))[0]

    def to_string(self):
        options = ", ".join(f"{k}={v}" for k, v in self.options.items())
        return f"RadiosityIntegrator[{options}, display={self.display}, specular={self.specular}]"


def register() -> None:
    mi.register_integrator("radiosity", lambda props: RadiosityIntegrator(props))
