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

import dataclasses
import hashlib
import math
import time

import drjit as dr
import mitsuba as mi
import numpy as np

from local_shading.errors import InputError
from local_shading.local import direct_light

from . import form_factors, patches as patches_mod, lights, solve as solve_mod

DISPLAYS = ("flat", "gouraud")
DEFAULT_PATCHES = 2000
MAX_PATCHES = 1 << 26            # beyond this even the patch arrays alone are gigabytes


def check_options(patch_size=None, patches=None, rays=256, solver="jacobi", tolerance=1e-4,
                  display="flat", iterations=None, specular=False) -> None:
    """Raise InputError (one line) for option values a solve cannot use."""
    if patch_size is not None and not (math.isfinite(patch_size) and patch_size > 0):
        raise InputError(f"radiosity: patch_size must be > 0, got {patch_size}")
    if patches is not None and not 1 <= patches:
        raise InputError(f"radiosity: patches must be >= 1, got {patches}")
    if patches is not None and patches > MAX_PATCHES:
        raise InputError(f"radiosity: patches={patches:,} is more than the {MAX_PATCHES:,} supported "
                         f"(it would need {patches * patches_mod.BYTES_PER_PATCH / 2**30:.3g} GiB before "
                         f"any form factor)")
    if not 1 <= rays <= 1 << 24:
        raise InputError(f"radiosity: rays must lie in 1..{1 << 24}, got {rays}")
    if solver not in solve_mod.SOLVERS:
        raise InputError(f"radiosity: unknown solver '{solver}' (valid: {', '.join(solve_mod.SOLVERS)})")
    if not (math.isfinite(tolerance) and 0 <= tolerance < 1):
        raise InputError(f"radiosity: tolerance must lie in [0, 1), got {tolerance}")
    if display not in DISPLAYS:
        raise InputError(f"radiosity: unknown display '{display}' (valid: {', '.join(DISPLAYS)})")
    if iterations is not None and iterations < 0:
        raise InputError(f"radiosity: iterations must be >= 0, got {iterations}")


@dataclasses.dataclass
class Solution:
    """A solved scene: its patches, B, and how it was reached."""
    patches: patches_mod.Patches
    result: solve_mod.Result
    tracer: form_factors.Tracer
    direct: np.ndarray            # H_0, the first shot's irradiance
    rays: int
    stored_entries: int           # nonzeros of F (0 for shooting)
    seconds: dict

    @property
    def radiosity(self) -> np.ndarray:
        return self.result.radiosity

    @property
    def radiance(self) -> np.ndarray:
        """L = B / π per patch (what the display shows)."""
        return self.result.radiosity / math.pi

    def info(self) -> dict:
        return {"patches": self.patches.count, "patch_size": self.patches.patch_size, "rays": self.rays,
                "solver": self.result.solver, "iterations": self.result.iterations,
                "residual": self.result.residual, "form_factor_entries": self.stored_entries,
                "non_diffuse_as_diffuse": list(self.patches.converted),
                "seconds": {k: round(v, 4) for k, v in self.seconds.items()}}


def solve(scene, patch_size=None, patches=None, rays=256, solver="jacobi", tolerance=1e-4, iterations=None,
          seed=0, memory_limit=None) -> Solution:
    """Cut ``scene`` into patches, estimate F, shoot the delta lights, solve.

    Parameters
    ----------
    scene : mi.Scene
    patch_size : float, optional
        Longest patch edge; else ``patches`` (default 2000) sets about how many.
    rays : int
        Form-factor rays per patch.
    solver : {"jacobi", "gauss-seidel", "shooting"}
    tolerance : float
        Relative residual to stop at.
    iterations : int, optional
        Iteration cap (Jacobi: bounce count).
    seed : int
        Seeds the form-factor rays.
    memory_limit : int, optional
        Bytes; default half of the memory available. Larger solves are refused before allocation.

    Returns
    -------
    Solution

    Examples
    --------
    >>> solution = solve(mi.load_dict(mitsuba_scenes.build("cornell-box")), patches=500)
    >>> solution.result.iterations, solution.result.residual
    """
    if patch_size is None and patches is None:
        patches = DEFAULT_PATCHES
    check_options(patch_size, patches, rays, solver, tolerance, "flat", iterations)
    start = time.perf_counter()
    h, count = patches_mod.plan(scene, patch_size, patches)
    form_factors.check_memory(count, rays, stored=solver != "shooting", limit=memory_limit)
    mesh = patches_mod.build(scene, patch_size=h)
    tracer = form_factors.Tracer(mesh, scene.environment())
    seconds = {"patches": time.perf_counter() - start}
    start = time.perf_counter()
    H0 = lights.first_shot(scene, mesh, tracer.scene)
    rho, emission, areas = mesh.reflectance, mesh.emission, mesh.patch_areas
    entries = 0
    if solver == "shooting":
        if tracer.environment is not None:
            _, h_env = tracer.shoot(np.arange(mesh.count), rays, seed * 1_000_003 + 1)
            H0 = H0 + h_env
        seconds["first_shot"] = time.perf_counter() - start
        start = time.perf_counter()
        result = solve_mod.shooting(tracer, rho, emission + rho * H0, areas, rays, seed, tolerance, iterations)
        seconds["solve"] = time.perf_counter() - start
    else:
        seconds["first_shot"] = time.perf_counter() - start
        start = time.perf_counter()
        F, h_env = form_factors.estimate(tracer, rays, seed)
        if h_env is not None:
            H0 = H0 + h_env
        entries = F.nnz
        seconds["form_factors"] = time.perf_counter() - start
        start = time.perf_counter()
        method = solve_mod.jacobi if solver == "jacobi" else solve_mod.gauss_seidel
        result = method(F, rho, emission + rho * H0, emission, areas, tolerance, iterations)
        seconds["solve"] = time.perf_counter() - start
    return Solution(mesh, result, tracer, H0, rays, entries, seconds)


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
        self.patch_size = float(props.get("patch_size", 0.0)) or None
        self.patches = int(props.get("patches", 0)) or None
        self.rays = int(props.get("rays", 256))
        self.solver = str(props.get("solver", "jacobi"))
        self.tolerance = float(props.get("tolerance", 1e-4))
        self.display = str(props.get("display", "flat"))
        self.specular = bool(props.get("specular", False))
        iterations = int(props.get("iterations", -1))
        self.iterations = None if iterations < 0 else iterations
        if "patch_size" in props and self.patch_size is None:
            raise InputError("radiosity: patch_size must be > 0, got 0")
        check_options(self.patch_size, self.patches, self.rays, self.solver, self.tolerance, self.display,
                      self.iterations)
        self._solutions: dict = {}
        self._current = None
        self.last_info: dict | None = None

    # -- the solve, once per scene state and seed ----------------------------------------------

    def solution(self, scene, seed: int = 0) -> Solution:
        """The (cached) solution of ``scene`` with the form factors seeded by ``seed``."""
        return self._solved(scene, seed)[0]

    def _solved(self, scene, seed):
        seed = int(seed[0]) if dr.is_array_v(seed) else int(seed)
        key = (_fingerprint(scene), seed)
        if key not in self._solutions:
            solution = solve(scene, self.patch_size, self.patches, self.rays, self.solver, self.tolerance,
                             self.iterations, seed)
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
        self._current = self._solved(scene, seed)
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
        return (f"RadiosityIntegrator[patch_size={self.patch_size}, patches={self.patches}, rays={self.rays}, "
                f"solver={self.solver}, tolerance={self.tolerance}, iterations={self.iterations}, "
                f"display={self.display}, specular={self.specular}]")


def register() -> None:
    mi.register_integrator("radiosity", lambda props: RadiosityIntegrator(props))
