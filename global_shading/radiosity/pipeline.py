"""One radiosity solve of a scene: mesh, form factors, first shot, solve, and the adaptive passes.

:func:`solve` plans the patch count and checks the memory it needs before anything is built;
then, for the first mesh and for each adaptive pass (:mod:`.adaptive`), it estimates F
(:mod:`.analytic` or :mod:`.form_factors`), shoots the delta lights (:mod:`.lights`) and
solves (:mod:`.solve`). The last pass is the solution.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from local_shading.errors import InputError

from . import adaptive as adaptive_mod, analytic, form_factors, lights, options as options_mod
from . import patches as patches_mod, solve as solve_mod, vertex_gather

ENVIRONMENT_RAYS = 256          # rays per patch that gather an environment emitter (analytic F has no sky)
GREEN_ROOM = 0.8                # share of the patch budget a pass marks red (the closure adds the rest)


@dataclasses.dataclass
class Solution:
    """A solved scene: its patches, B, and how it was reached."""
    patches: patches_mod.Patches
    result: solve_mod.Result
    tracer: form_factors.Tracer
    direct: np.ndarray            # H_0, the first shot's irradiance (delta lights and environment)
    environment: np.ndarray | None  # the environment's share of H_0 (None without an environment)
    rays: int
    form_factors: str
    stored_entries: int           # entries of F (0 for shooting)
    seconds: dict
    passes: list                  # one dict per mesh solved: patches, iterations, seconds
    vertex_radiance: tuple | None = None   # (front, back) L at the vertices, gathered (vertices=gather)

    @property
    def radiosity(self) -> np.ndarray:
        return self.result.radiosity

    @property
    def radiance(self) -> np.ndarray:
        """L = B / π per patch (what the display shows)."""
        return self.result.radiosity / math.pi

    def info(self) -> dict:
        return {"patches": self.patches.count, "patch_size": self.patches.patch_size, "rays": self.rays,
                "form_factors": self.form_factors, "solver": self.result.solver,
                "iterations": self.result.iterations, "residual": self.result.residual,
                "form_factor_entries": self.stored_entries, "passes": self.passes,
                "non_diffuse_as_diffuse": list(self.patches.converted), "materials": self.patches.materials,
                "seconds": {k: round(v, 4) for k, v in self.seconds.items()}}


def memory_needed(patch_count: int, rays: int, method: str, solver: str) -> int:
    """Bytes a solve of ``patch_count`` patches needs (dense F for analytic, one entry per ray else)."""
    if method == "analytic" and solver != "shooting":
        return (patch_count * patches_mod.BYTES_PER_PATCH + patch_count ** 2 * analytic.BYTES_PER_PAIR
                + analytic.MAX_LANES * 96)
    return form_factors.memory_needed(patch_count, rays, solver != "shooting")


def check_memory(patch_count, rays, method, solver, limit=None) -> None:
    """Refuse (InputError) a solve whose memory would not fit, before anything is allocated."""
    need = memory_needed(patch_count, rays, method, solver)
    limit = form_factors.available_memory() if limit is None else limit
    if need > limit:
        per = "per pair" if method == "analytic" and solver != "shooting" else "per patch"
        raise InputError(f"radiosity: {patch_count:,} patches × {rays} rays {per} needs {need / 2**30:.3g} GiB, "
                         f"more than the {limit / 2**30:.3g} GiB available; use fewer patches (each triangle of "
                         f"the scene's meshes is at least one)"
                         + (", form_factors=rays (memory grows as patches × rays, not patches²)"
                            if method == "analytic" and solver != "shooting" else "")
                         + (" or solver=shooting" if solver != "shooting" else ""))


def _one_pass(scene, mesh, o, seed, seconds):
    """F, H_0 and the solve on one mesh: (tracer, H_0, H_env, result, entries)."""
    start = time.perf_counter()
    tracer = form_factors.Tracer(mesh, scene.environment())
    H0 = lights.first_shot(scene, mesh, tracer.scene)
    rho, emission, areas = mesh.reflectance, mesh.emission, mesh.patch_areas
    seconds["first_shot"] = seconds.get("first_shot", 0.0) + time.perf_counter() - start
    start = time.perf_counter()
    if o["solver"] == "shooting":
        h_env = None if tracer.environment is None else \
            tracer.shoot(np.arange(mesh.count), o["rays"], seed * 1_000_003 + 1)[1]
        H0 = H0 if h_env is None else H0 + h_env
        result = solve_mod.shooting(tracer, rho, emission + rho * H0, areas, o["rays"], seed, o["tolerance"],
                                    o["iterations"])
        seconds["solve"] = seconds.get("solve", 0.0) + time.perf_counter() - start
        return tracer, H0, h_env, result, 0
    if o["form_factors"] == "analytic":
        F = analytic.matrix(mesh, tracer.scene, o["rays"], seed)
        h_env = None if tracer.environment is None else \
            tracer.shoot(np.arange(mesh.count), ENVIRONMENT_RAYS, seed * 1_000_003 + 1)[1]
        entries = F.size
    else:
        F, h_env = form_factors.estimate(tracer, o["rays"], seed)
        entries = F.nnz
    H0 = H0 if h_env is None else H0 + h_env
    seconds["form_factors"] = seconds.get("form_factors", 0.0) + time.perf_counter() - start
    start = time.perf_counter()
    method = solve_mod.jacobi if o["solver"] == "jacobi" else solve_mod.gauss_seidel
    result = method(F, rho, emission + rho * H0, emission, areas, o["tolerance"], o["iterations"])
    seconds["solve"] = seconds.get("solve", 0.0) + time.perf_counter() - start
    return tracer, H0, h_env, result, entries


def _gather(solution, scene, rays, seed):
    """The vertex radiosities (front, back) of ``solution``: the display's values, and the next pass's
    criterion (where they differ across a triangle — a shadow's edge, a box's foot — interpolation is
    least sure)."""
    start = time.perf_counter()
    rays = rays if rays in analytic.RAYS else analytic.RAYS[1]
    solution.vertex_radiance = vertex_gather.vertex_radiance(solution, scene, rays, seed)
    solution.seconds["vertex_gather"] = solution.seconds.get("vertex_gather", 0.0) + time.perf_counter() - start
    return solution.vertex_radiance


def solve(scene, seed=0, memory_limit=None, **options):
    """Cut ``scene`` into patches, estimate F, shoot the delta lights, solve; refine and solve again.

    Parameters
    ----------
    scene : mi.Scene
    seed : int
        Seeds the shadow rays (analytic) or form-factor rays: same seed, same B, bit for bit.
    memory_limit : int, optional
        Bytes; default half of the memory available. Larger solves are refused before allocation.
    **options
        Any of :data:`global_shading.radiosity.options.DEFAULTS` (``patch_size`` or ``patches``,
        ``rays``, ``form_factors``, ``solver``, ``tolerance``, ``iterations``, ``adaptive``,
        ``threshold``, ``max_patches``).

    Returns
    -------
    Solution

    Examples
    --------
    >>> import mitsuba as mi                                  # below: Mitsuba's Cornell box, to the default tolerance
    >>> bool(solve(mi.load_dict(mi.cornell_box()), patches=200, adaptive=0).result.residual <= 1e-4)
    True
    """
    o = {**options_mod.DEFAULTS, "rays": None, **options}
    if o.get("patch_size") is not None and "patches" not in options:
        o["patches"] = None
    o["rays"] = o["rays"] or options_mod.default_rays(o["form_factors"], o["solver"])
    if o["solver"] == "shooting" and "adaptive" not in options:
        o["adaptive"] = 0                       # shooting stores no F: one pass unless asked
    vertices = o.pop("vertices", "gather") if o.pop("display", "gouraud") == "gouraud" else "average"
    o.pop("specular", None)
    options_mod.check_options(**o)
    start = time.perf_counter()
    h, count = patches_mod.plan(scene, o["patch_size"], o["patches"])
    ceiling = max(count, o["max_patches"]) if o["adaptive"] else count
    check_memory(ceiling, o["rays"], o["form_factors"], o["solver"], memory_limit)
    mesh = patches_mod.build(scene, patch_size=h)
    seconds = {"patches": time.perf_counter() - start}
    passes, gathered = [], None
    for k in range(o["adaptive"] + 1):
        if k:
            start = time.perf_counter()
            per_triangle = len(mesh.triangles) / mesh.count
            # at most doubling per pass, so that each pass marks from a solution of the mesh before it
            room = int(GREEN_ROOM * min(o["max_patches"] - mesh.count, mesh.count) * per_triangle)
            criterion = gathered if gathered is not None else mesh.vertex_values(result.radiosity / math.pi)
            finer = adaptive_mod.refine(mesh, result.radiosity, o["threshold"], room, criterion)
            seconds["refine"] = seconds.get("refine", 0.0) + time.perf_counter() - start
            if finer is mesh or finer.count > ceiling:
                break
            mesh = finer
        tracer, H0, h_env, result, entries = _one_pass(scene, mesh, o, seed, seconds)
        passes.append({"patches": mesh.count, "iterations": result.iterations})
        solution = Solution(mesh, result, tracer, H0, h_env, o["rays"], o["form_factors"], entries, seconds,
                            passes)
        if vertices == "gather":
            gathered = _gather(solution, scene, o["rays"], seed)
    return solution
