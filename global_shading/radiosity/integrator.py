r"""Integrator ``radiosity``: the classic finite-element global illumination of diffuse scenes.

    B_i = B_e,i + ρ_i Σ_j F_ij B_j ,        L = B / π

B_i is the radiosity of patch i (W/m², what leaves it), B_e,i what it emits, ρ_i its diffuse
albedo and F_ij the form factor: the share of the light leaving i that arrives at j. Every
surface is cut into patches (:mod:`.patches`); F is the analytic unoccluded point-to-triangle
factor times a ray-cast visibility (:mod:`.analytic`; or random rays, :mod:`.form_factors`);
delta lights shoot first (:mod:`.lights`); the system is solved (:mod:`.solve`); the patches
where neighbouring values differ are split and the scene solved again (:mod:`.adaptive`); and the
solution is displayed by casting the camera's rays into the patches: Gouraud interpolation of
vertex radiosities (gathered at each vertex, :mod:`.vertex_gather`, or averaged over the patches
around it), never across a crease between two surfaces, or one value per patch (``flat``).
Non-diffuse materials get a diffuse stand-in (:mod:`.albedo`): glossy highlights and mirror or
glass transport are what radiosity cannot show.

.. pluginparameters::

 * - patch_size
   - |float|
   - Longest patch edge of the first mesh, in scene units, > 0 (default: unset, ``patches`` decides).
 * - patches
   - |int|
   - About this many patches in the first mesh, 1 … 2^26 (default: 600).
 * - rays
   - |int|
   - Shadow rays per pair of patches (analytic: 1, 4, 16 or 64; default 4), or rays per patch
     (``form_factors=rays`` and ``solver=shooting``: 1 … 2^24; default 256).
 * - form_factors
   - |string|
   - ``analytic`` (default: contour integral × visibility, dense F, N² × 4 bytes) or ``rays``
     (random cosine rays, F̂_ij = n_ij / n).
 * - solver
   - |string|
   - ``jacobi`` (default), ``gauss-seidel`` or ``shooting`` (progressive, random rays, no stored F).
 * - tolerance
   - |float|
   - Stop at this relative residual, in [0, 1) (default: 1e-4; 0 runs to ``iterations``).
 * - iterations
   - |int|
   - At most this many iterations, 0 … 10,000; for Jacobi, K iterations = light of at most K
     bounces (default: -1, until ``tolerance``).
 * - adaptive
   - |int|
   - Refinement passes after the first solve, 0 … 6 (default: 2; 0 for ``solver=shooting``).
 * - threshold
   - |float|
   - Split a triangle whose vertex radiosities (or, averaged, its neighbours') differ by more than
     this share of their mean, > 0 (default: 0.2).
 * - max_patches
   - |int|
   - The adaptive passes stop before the mesh exceeds this many patches, 1 … 2^26 (default: 3000);
     its memory is checked before the first mesh is built.
 * - display
   - |string|
   - ``gouraud`` (default) or ``flat``.
 * - vertices
   - |string|
   - Gouraud's vertex radiosities: ``gather`` (default: each vertex gathers the solved patches
     through point-to-patch factors) or ``average`` (area-weighted mean of the patches around it).
 * - specular
   - |bool|
   - Add the Phong specular term of the delta lights at the visible point (default: false).

RGB variants only: under a spectral variant the plugin refuses to load (one line, InputError).
The render's seed seeds the shadow rays: same seed, same image, bit for bit. After a render,
:attr:`RadiosityIntegrator.last_info` holds the solve's patches per pass, iterations, residual,
timings and, per material, how its diffuse albedo was found (``materials``).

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
        self.vertices = options.pop("vertices")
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
            solution = solve(scene, seed, display=self.display, vertices=self.vertices, **self.options)
            self._solutions = {key: (solution, self._display(solution))}   # keep one: they are large
        return self._solutions[key]

    def _display(self, solution: Solution):
        """The display scene: the patch mesh with L at its vertices (front, back) and per patch."""
        mesh = patches_mod.mesh(solution.patches, "display")
        if solution.vertex_radiance is not None:
            front, back = solution.vertex_radiance
        else:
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
        return (f"RadiosityIntegrator[{options}, display={self.display}, vertices={self.vertices}, "
                f"specular={self.specular}]")


def register() -> None:
    mi.register_integrator("radiosity", lambda props: RadiosityIntegrator(props))
