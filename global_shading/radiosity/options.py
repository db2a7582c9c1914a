"""The options of a radiosity solve: their defaults, their ranges, and reading them from a plugin's properties.

Every numeric option has a stated range (:data:`RANGES`); :func:`check_options` refuses a value
outside it with one line (InputError) before anything is allocated. Memory, which grows with the
patch count, is checked against the plan in :func:`global_shading.radiosity.pipeline.solve`.
"""

from __future__ import annotations

import math

import mitsuba as mi

from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_number

from . import analytic, solve as solve_mod

DISPLAYS = ("gouraud", "flat")
VERTICES = ("gather", "average")
FORM_FACTORS = ("analytic", "rays")
MAX_PATCHES = 1 << 26            # beyond this even the patch arrays alone are gigabytes
MAX_RANDOM_RAYS = 1 << 24
MAX_ADAPTIVE = 6

DEFAULTS = {"patch_size": None, "patches": 600, "rays": 4, "form_factors": "analytic", "solver": "jacobi",
            "tolerance": 1e-4, "iterations": None, "display": "gouraud", "vertices": "gather", "specular": False,
            "adaptive": 2,
            "threshold": 0.2, "max_patches": 3000}
# (kind, low, high) of each numeric option; None: unbounded on that side
RANGES = {"patch_size": ("float", 0.0, None), "patches": ("int", 1, MAX_PATCHES),
          "rays": ("int", 1, MAX_RANDOM_RAYS), "tolerance": ("float", 0.0, 1.0),
          "iterations": ("int", 0, solve_mod.MAX_ITERATIONS), "adaptive": ("int", 0, MAX_ADAPTIVE),
          "threshold": ("float", 0.0, None), "max_patches": ("int", 1, MAX_PATCHES)}
NAMES = tuple(DEFAULTS)


def _check_spectral() -> None:
    if "spectral" in mi.variant():
        raise InputError(f"radiosity renders RGB variants only (the active variant is {mi.variant()}); "
                         f"use an RGB variant or another method for spectral renders")


def check_options(patch_size=None, patches=None, rays=None, form_factors="analytic", solver="jacobi",
                  tolerance=1e-4, display="gouraud", iterations=None, specular=False, adaptive=0,
                  threshold=0.2, max_patches=None, vertices="gather") -> None:
    """Raise InputError (one line) for option values a solve cannot use, or a variant it cannot render."""
    _check_spectral()
    if patch_size is not None and not (math.isfinite(patch_size) and patch_size > 0):
        raise InputError(f"radiosity: patch_size must be > 0, got {patch_size}")
    if patches is not None and not 1 <= patches:
        raise InputError(f"radiosity: patches must be >= 1, got {patches}")
    if patches is not None and patches > MAX_PATCHES:
        raise InputError(f"radiosity: patches={patches:,} is more than the {MAX_PATCHES:,} supported")
    if form_factors not in FORM_FACTORS:
        raise InputError(f"radiosity: unknown form_factors '{form_factors}' (valid: {', '.join(FORM_FACTORS)})")
    if rays is not None and not 1 <= rays <= MAX_RANDOM_RAYS:
        raise InputError(f"radiosity: rays must lie in 1..{MAX_RANDOM_RAYS}, got {rays}")
    if rays is not None and form_factors == "analytic" and solver != "shooting" and rays not in analytic.RAYS:
        raise InputError(f"radiosity: rays (shadow rays per pair of patches) must be one of "
                         f"{', '.join(map(str, analytic.RAYS))} with form_factors=analytic, got {rays}")
    if solver not in solve_mod.SOLVERS:
        raise InputError(f"radiosity: unknown solver '{solver}' (valid: {', '.join(solve_mod.SOLVERS)})")
    if not (math.isfinite(tolerance) and 0 <= tolerance < 1):
        raise InputError(f"radiosity: tolerance must lie in [0, 1), got {tolerance}")
    if display not in DISPLAYS:
        raise InputError(f"radiosity: unknown display '{display}' (valid: {', '.join(DISPLAYS)})")
    if vertices not in VERTICES:
        raise InputError(f"radiosity: unknown vertices '{vertices}' (valid: {', '.join(VERTICES)})")
    if iterations is not None and not 0 <= iterations <= solve_mod.MAX_ITERATIONS:
        raise InputError(f"radiosity: iterations must be >= 0, got {iterations}" if iterations < 0 else
                         f"radiosity: iterations must be <= {solve_mod.MAX_ITERATIONS}, got {iterations}")
    if not 0 <= adaptive <= MAX_ADAPTIVE:
        raise InputError(f"radiosity: adaptive (refinement passes) must lie in 0..{MAX_ADAPTIVE}, got {adaptive}")
    if adaptive and solver == "shooting":
        raise InputError("radiosity: adaptive refinement needs stored form factors (solver jacobi or gauss-seidel)")
    if not (math.isfinite(threshold) and threshold > 0):
        raise InputError(f"radiosity: threshold must be > 0, got {threshold}")
    if max_patches is not None and not 1 <= max_patches <= MAX_PATCHES:
        raise InputError(f"radiosity: max_patches must lie in 1..{MAX_PATCHES:,}, got {max_patches}")


def default_rays(form_factors: str, solver: str) -> int:
    """Shadow rays per pair (analytic) or rays per patch (random rays, shooting)."""
    return DEFAULTS["rays"] if form_factors == "analytic" and solver != "shooting" else 256


def from_properties(props) -> dict:
    """The options in a Mitsuba ``Properties`` (an XML's strings included: "false" is false, "banana"
    is refused by name), completed with :data:`DEFAULTS` and checked."""
    options = dict(DEFAULTS)
    options["rays"] = None
    for name in NAMES:
        if name not in props:
            continue
        value, where = props.get(name), f"radiosity: {name}"
        if name == "specular":
            options[name] = parse_bool(value, where)
        elif name in RANGES:
            options[name] = parse_number(value, where, RANGES[name][0])
        else:
            options[name] = str(value)
    if "patch_size" in props and options["patch_size"] is not None and options["patch_size"] <= 0:
        raise InputError(f"radiosity: patch_size must be > 0, got {options['patch_size']}")
    if options["iterations"] == -1:
        options["iterations"] = None           # -1: until the tolerance (the documented default)
    if options["rays"] is None:
        options["rays"] = default_rays(options["form_factors"], options["solver"])
    if options["solver"] == "shooting" and "adaptive" not in props:
        options["adaptive"] = 0                 # shooting stores no F: one pass unless asked
    if "patch_size" in props:
        options["patches"] = None if "patches" not in props else options["patches"]
    check_options(**options)
    return options
