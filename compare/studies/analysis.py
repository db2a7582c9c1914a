"""Beyond one number: the reference's own noise, the bounce ladder, the ambient fit, convergence.

- :func:`reference_noise`: how noisy the path-traced reference itself is, from two
  independent halves, so a difference below it is reported as such.
- :func:`bounce_ladder`: path tracing with max_depth 2, 3, ... until a bounce adds
  under 1 % of the light: how much each bounce contributes.
- :func:`fit_ambient`: the single ambient radiance I_a that makes ``local`` closest
  to the reference (least squares, closed form from the ambient AOV), and the error
  that remains: what the lecture's ambient term can and cannot fake.
- :func:`convergence`: error against spp and seconds, with the fitted log-log slope
  (−0.5 for RMSE of an unbiased estimator with independent samples);
  :func:`convergence_study` runs it for several methods against one reference.
- :func:`tradeoff`: the lecture's trade-off measured — the time ``local`` and ``path``
  each need to reach a FLIP of 0.02 against their own converged image, and the gap
  that remains between those two images: "local is N× faster and misses X % of the light".
"""

from __future__ import annotations

import math

import numpy as np

from local_shading.errors import InputError
from local_shading.params import parse_number

from .. import metrics as metrics_mod
from ..engine.methods import check_scene, parse, parse_list
from ..engine.reference import REFERENCE_METHOD, check_ref_spp, reference
from ..engine.render import SceneSpec, check_film, check_spp, load_scene, render
from ..engine.store import Store
from ..engine.util import check_output_file
from ..image import plots

__all__ = ["bounce_ladder", "check_count", "emitter_mask", "EMITTER_MASK_SPP", "CONVERGED_SEED_OFFSET", "convergence", "CONVERGENCE_METHODS",
           "convergence_study", "fit_ambient", "MIN_SECONDS", "plus_minus", "reference_noise", "tradeoff",
           "WARM_UP_SEED"]

CONVERGENCE_METHODS = "path,ptracer,local"
WARM_UP_SEED = 2 ** 31            # a seed no measured render uses: the warm-up only compiles
CONVERGED_SEED_OFFSET = 7919      # a prime: the converged image shares no samples with the test renders
MIN_SECONDS = 1e-9                # a floor for timings, so log and ratios stay finite


def reference_noise(half_a: np.ndarray, half_b: np.ndarray, names=("mse", "relmse")) -> dict:
    """Expected error of the reference (the mean of two independent halves) against the truth.

    For two independent renders with per-pixel variance σ² each, E[MSE(a, b)] = 2σ², and
    their mean has variance σ²/2: so the reference's own MSE is MSE(a, b)/4 (likewise
    relMSE, to first order). Returns {metric: value}."""
    out = {}
    for name in names:
        out[name] = metrics_mod.METRICS[name].function(half_a, half_b) / 4.0
    return out


def plus_minus(test: np.ndarray, half_a: np.ndarray, half_b: np.ndarray, names, epsilon, **options) -> dict:
    """± of each metric: half the spread between its values against the two reference halves.
    One :func:`compare.metrics.compute` per half, so the metrics share each image's sRGB and
    L*a*b* (and, inside :func:`compare.metrics.sharing`, the halves' across tests). ``options``: other
    metric options (``emitters`` of missing_reflected)."""
    names = list(names)
    if not names:
        return {}
    against_a = metrics_mod.compute(half_a, test, names, epsilon=epsilon, **options)
    against_b = metrics_mod.compute(half_b, test, names, epsilon=epsilon, **options)
    out = {}
    for name in names:
        a, b = against_a[name], against_b[name]
        out[name] = float("nan")
        if math.isfinite(a) and math.isfinite(b):
            out[name] = abs(a - b) / 2.0
    return out


EMITTER_MASK_SPP = 4      # samples per pixel of the emission-only render that says which pixels see an emitter


def emitter_mask(store, scene, seed: int = 0, spp: int = EMITTER_MASK_SPP) -> np.ndarray:
    """HxW bool: True where the camera's first hit is an emitter (a lamp, an area light, the sky).

    From Mitsuba's ``path`` with ``max_depth`` 1 — the bounce ladder's first rung, "the lamp
    alone": its only light is the emission the camera ray hits first, so a pixel with any
    luminance in it has an emitter in its footprint (a pixel on a lamp's rim counts as the
    lamp's). The mask of :func:`compare.metrics.missing_reflected`. A render, not an AOV:
    Mitsuba's ``aov`` integrator names the shape hit but not whether it emits, and an
    environment light is no shape at all."""
    image = store.render(SceneSpec.of(scene), "depth:1", spp, seed).image
    return metrics_mod.luminance(image) > 0


def bounce_ladder(store, scene, spp: int = 64, seed: int = 0, max_depth: int = 12,
                  threshold: float = 0.01, first_depth: int = 2) -> list[dict]:
    """Energy after each bounce: rows {depth, energy, added} for depth:``first_depth``, …

    ``energy`` is the image's total luminance; ``added`` the fraction of the previous
    total that this bounce adds. Stops once ``added`` < ``threshold`` (or at max_depth).
    ``first_depth`` 1 starts with the lamp alone (the emission the camera sees), 2 with
    direct light."""
    spec = SceneSpec.of(scene)
    rows, previous = [], None
    for depth in range(first_depth, max_depth + 1):
        image = store.render(spec, f"depth:{depth}", spp, seed).image
        energy = float(metrics_mod.luminance(image).sum())
        added = None                      # the first rung, or nothing to compare with
        if previous:
            added = energy / previous - 1.0
        rows.append({"depth": depth, "energy": energy, "added": added})
        if added is not None and added < threshold:
            break
        previous = energy
    return rows


def fit_ambient(reference: np.ndarray, local_image: np.ndarray, ambient_aov: np.ndarray) -> dict:
    """Least-squares ambient: I_a = <A, R − L0> / <A, A>, clipped at 0.

    ``reference`` R and ``local_image`` L0 (rendered with ambient 0) are HxWx3;
    ``ambient_aov`` A is the local integrator's ``ambient`` AOV (k_a per pixel, HxWx3),
    so that L0 + I_a A is the local image with ambient I_a. Returns
    {"ambient": I_a (float), "image": L0 + I_a A}."""
    r, l0, _ = metrics_mod.check_pair(reference, local_image)
    a = np.asarray(ambient_aov, dtype=np.float64)
    if a.shape != r.shape:
        raise InputError(f"ambient AOV is {a.shape}, images are {r.shape}")
    residual = r.astype(np.float64) - l0
    denominator = np.sum(a * a)
    if denominator == 0:
        raise InputError("the ambient AOV is black: no visible surface has an ambient reflectance")
    ambient = max(float(np.sum(a * residual) / denominator), 0.0)
    image = (l0 + ambient * a).astype(np.float32)
    return {"ambient": ambient, "image": image}


def _slope(x, y) -> float:
    """Least-squares slope of log y against log x over the finite points (NaN under two)."""
    x, y = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(x[ok], y[ok], 1)[0])


def convergence(scene, method, reference: np.ndarray, spps=(1, 2, 4, 8, 16, 32),
                seeds=(0, 1, 2), metric: str = "rmse") -> dict:
    """Error against spp and seconds, averaged over ``seeds``; the fitted log-log slope.

    Renders directly (not through the store), after one warm-up render, so that seconds
    are kernel run times without JIT compilation.
    Returns {"method", "metric", "rows": [{spp, seconds, error}], "slope_spp", "slope_seconds"}."""
    spec = SceneSpec.of(scene)
    method = parse(method)
    metric_function = metrics_mod.METRICS[_one_metric(metric)].function
    render(spec, method, 1, WARM_UP_SEED)             # compiles the kernel
    rows = []
    for spp in spps:
        errors, seconds = [], []
        for seed in seeds:
            result = render(spec, method, spp, seed)
            errors.append(metric_function(reference, result.image))
            seconds.append(result.seconds)
        rows.append({"spp": spp, "seconds": float(np.median(seconds)), "error": float(np.mean(errors))})
    spp_axis = [r["spp"] for r in rows]
    seconds_axis = [max(r["seconds"], MIN_SECONDS) for r in rows]
    errors = [r["error"] for r in rows]
    return {"method": method.label, "metric": metric, "rows": rows,
            "slope_spp": _slope(spp_axis, errors), "slope_seconds": _slope(seconds_axis, errors)}


def _one_metric(metric) -> str:
    names = metrics_mod.parse_names(metric)
    if len(names) != 1 or metric == "all":
        raise InputError(f"convergence is measured with one metric, got '{metric}' "
                         f"(e.g. rmse; valid: {', '.join(metrics_mod.METRICS)})")
    return names[0]


def convergence_study(scene, methods=None, spps=(1, 2, 4, 8, 16, 32), seeds: int = 3,
                      ref_spp: int = 1024, metric: str = "rmse", store=None, plot=None,
                      progress=None, ref_method=None) -> list[dict]:
    """:func:`convergence` of several methods against one reference, and their plot.

    The reference is the comparisons' own (:func:`compare.engine.reference.reference`, seed 0), by
    ``ref_method`` when given (a method text: bdpt or ptracer where path misses a caustic).
    ``methods`` None means :data:`CONVERGENCE_METHODS` less those the scene cannot be
    rendered with (ptracer through an orthographic camera), so the default never fails;
    methods named explicitly are refused instead. With ``plot`` (a .png path, checked
    before any render) the log-log curves are drawn there. Returns one :func:`convergence`
    result per method."""
    say = progress or (lambda message: None)
    spec = SceneSpec.of(scene)
    spps = [check_spp(v) for v in spps]
    if len(spps) < 2:
        raise InputError(f"convergence needs at least two spp values, got {len(spps)}")
    seeds = check_count(seeds, "seeds")
    metric = _one_metric(metric)
    ref_spp = check_ref_spp(ref_spp)
    if plot is not None:
        plot = check_output_file(plot, "the convergence plot", (".png",))
    mi_scene = load_scene(spec)
    check_film(mi_scene, spec, max(max(spps), ref_spp // 2))
    chosen = _renderable(methods, mi_scene, spec, say)
    store = store or Store()
    if ref_method is not None:
        ref_method = parse(ref_method)
        check_scene(ref_method, mi_scene, spec.label)
    say(f"reference: {REFERENCE_METHOD if ref_method is None else ref_method.label} at {ref_spp} spp")
    reference_image = reference(store, spec, ref_spp, 0, ref_method).image
    results = []
    for method in chosen:
        say(f"{method.label}: {len(spps)} spp values x {seeds} seeds")
        results.append(convergence(spec, method, reference_image, spps, range(seeds), metric))
    if plot is not None:
        plots.convergence_png(plot, results, f"{spec.label}: convergence")
    return results


def _renderable(methods, mi_scene, spec, say) -> list:
    """The methods to study: as named (each checked), or the default ones the scene allows."""
    if methods is not None:
        chosen = parse_list(methods)
        for method in chosen:
            check_scene(method, mi_scene, spec.label)
        return chosen
    chosen = []
    for method in parse_list(CONVERGENCE_METHODS):
        try:
            check_scene(method, mi_scene, spec.label)
        except InputError as exc:
            say(f"skipped: {exc}")
            continue
        chosen.append(method)
    return chosen


def check_count(value, name: str) -> int:
    """A whole number >= 1 (a count of seeds, workers...)."""
    count = parse_number(value, name, "int")
    if count < 1:
        raise InputError(f"{name} must be at least 1, got {count}")
    return count


def tradeoff(scene, resolution=64, target_flip: float = 0.02, max_spp: int = 2048,
             methods=("local", "path"), seed: int = 0) -> dict:
    """Time to converge per method, and the local-vs-global gap; see the module doc.

    Each method's own converged image is rendered at ``max_spp`` first, which also compiles
    its kernel (the kernel does not depend on spp), so the timings that follow are warm;
    spp then doubles from 1 until FLIP(own, image) ≤ ``target_flip``.
    Returns {"scene", "local": {spp, seconds, flip, converged}, "path": {...},
    "speedup" (path seconds / local seconds), "missing_energy", "flip_gap"}."""
    spec = SceneSpec.of(scene, resolution=resolution)
    out = {"scene": spec.label}
    converged_images = {}
    for name in methods:
        own = render(spec, name, max_spp, seed + CONVERGED_SEED_OFFSET).image
        converged_images[name] = own
        spp, row = 1, None
        while spp <= max_spp // 2:
            result = render(spec, name, spp, seed)
            value = metrics_mod.flip(own, result.image)
            row = {"spp": spp, "seconds": result.seconds, "flip": value, "converged": value <= target_flip}
            if row["converged"]:
                break
            spp *= 2
        out[name] = row
    local, global_ = methods
    out["speedup"] = out[global_]["seconds"] / max(out[local]["seconds"], MIN_SECONDS)
    out["missing_energy"] = metrics_mod.missing_energy(converged_images[global_], converged_images[local])
    out["flip_gap"] = metrics_mod.flip(converged_images[global_], converged_images[local])
    return out
