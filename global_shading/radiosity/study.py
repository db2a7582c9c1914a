"""Measurements of a radiosity solution against a reference image: the numbers a page or a benchmark states.

- :func:`render` displays a solve of one seed through a camera sampled with another, so that two
  solves can be compared pixel for pixel with the same camera samples.
- :func:`noise_and_discretisation` splits the error against a reference into the form factors'
  noise (half the relMSE between two solves of two seeds, same camera samples) and the rest.
- :func:`patch_study` gives relMSE against the reference for uniform and adaptive meshes of
  several sizes: the error-vs-patches (and vs seconds) curves.

Every function takes a scene and a reference image (H, W, 3) the caller rendered (e.g. ``path`` at
high spp), and returns plain dicts; nothing here renders the reference or writes files.
"""

from __future__ import annotations

import time

import mitsuba as mi
import numpy as np

EPSILON = 0.01      # relMSE = mean((x − r)² / (r² + ε)) over pixels and channels, ε as in tev


def relmse(reference: np.ndarray, image: np.ndarray, epsilon: float = EPSILON) -> float:
    """Mean of (x − r)² / (r² + ε) over pixels and channels."""
    return float(np.mean((image - reference) ** 2 / (reference ** 2 + epsilon)))


def render(scene, options: dict, solve_seed: int = 0, render_seed: int = 0, spp: int = 16):
    """(image (H, W, 3), solve info, seconds of the solve) of ``radiosity`` with ``options``: the form
    factors seeded by ``solve_seed``, the camera's samples by ``render_seed``."""
    integrator = mi.load_dict({"type": "radiosity", **options})
    integrator.solve_seed = solve_seed
    start = time.perf_counter()
    integrator.solution(scene, solve_seed)
    seconds = time.perf_counter() - start
    image = mi.render(scene, integrator=integrator, seed=render_seed, spp=spp)
    return np.array(image, dtype=np.float64)[:, :, :3], integrator.last_info, seconds


def noise_and_discretisation(scene, reference, options: dict, seeds=(0, 1), spp: int = 16, first=None) -> dict:
    """relMSE against ``reference`` of two solves (``seeds``) and their noise: relMSE(a, b) / 2 is the
    variance the form factors' seeds add (the same camera samples in both).

    ``first``, optional, is ``(image, info)`` of the first seed's solve already rendered with camera seed 0
    at ``spp`` — a plain render of ``radiosity`` with ``options`` and seed ``seeds[0]``, whose solve is
    seeded by the render's seed: the same pixels, bit for bit — so that only the second seed is solved.
    Its ``seconds`` are then the sum of the solve's stages as its ``info`` records them."""
    if first is None:
        a, info, seconds = render(scene, options, seeds[0], 0, spp)
    else:
        a, info = np.asarray(first[0], dtype=np.float64)[:, :, :3], first[1]
        seconds = float(sum(info["seconds"].values()))
    b, _, _ = render(scene, options, seeds[1], 0, spp)
    noise = relmse(a, b) / 2
    errors = [relmse(reference, a), relmse(reference, b)]
    return {"patches": info["patches"], "seconds": seconds, "relmse": errors, "noise": noise,
            "discretisation": float(np.mean(errors)) - noise, "mean_ratio": float(a.mean() / reference.mean())}


def patch_study(scene, reference, counts=(250, 500, 1000, 2000), adaptive_counts=(250, 500),
                options: dict | None = None, spp: int = 16) -> list[dict]:
    """One row per mesh: ``{"mesh": "uniform"|"adaptive", "patches_asked", "patches", "seconds", "relmse"}``.

    Uniform meshes have ``adaptive=0`` and about ``counts`` patches; adaptive ones start from about
    ``adaptive_counts`` patches with the default refinement passes (``options`` overrides both)."""
    options = dict(options or {})
    rows = []
    for mesh, asked in [("uniform", c) for c in counts] + [("adaptive", c) for c in adaptive_counts]:
        extra = {"adaptive": 0} if mesh == "uniform" else {}
        image, info, seconds = render(scene, {**options, **extra, "patches": int(asked)}, 0, 0, spp)
        rows.append({"mesh": mesh, "patches_asked": int(asked), "patches": info["patches"],
                     "passes": [p["patches"] for p in info["passes"]], "seconds": seconds,
                     "relmse": relmse(reference, image)})
    return rows


def patches_to_match(rows: list[dict]) -> dict:
    """Adaptive vs uniform: for the best adaptive row, the patches a uniform mesh needs for the same
    error (log-log interpolation between the uniform rows) and the ratio uniform / adaptive."""
    uniform = sorted((r for r in rows if r["mesh"] == "uniform"), key=lambda r: r["patches"])
    best = min((r for r in rows if r["mesh"] == "adaptive"), key=lambda r: r["relmse"])
    n = np.log([r["patches"] for r in uniform])
    e = np.log([r["relmse"] for r in uniform])
    target = np.log(best["relmse"])
    if target < e.min():           # beyond the finest uniform mesh: extrapolate its last slope
        slope = (e[-1] - e[-2]) / (n[-1] - n[-2])
        needed = float(np.exp(n[-1] + (target - e[-1]) / slope))
    else:
        needed = float(np.exp(np.interp(target, e[::-1], n[::-1])))
    return {"adaptive_patches": best["patches"], "adaptive_relmse": best["relmse"],
            "uniform_patches_for_that_error": needed, "ratio": needed / best["patches"]}
