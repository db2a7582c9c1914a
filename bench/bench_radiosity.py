"""Radiosity: form-factor throughput against a bare ray-casting ceiling, the whole Cornell-box solve,
and how form-factor time, solve time and memory grow with the patch count.

The ceiling is measured in the same run on the same rays: the form-factor rays of the same patches,
generated once and kept, each traced by ``ray_intersect_preliminary`` and its distance read back — one
ray cast per ray and nothing else. The form-factor pass does that plus sampling the rays, finding the
patch each lands on and building the sparse F; the ratio is ceiling time / form-factor time (rays per
second as a fraction of the ceiling's).
"""

from __future__ import annotations

import math
import time

import drjit as dr
import mitsuba as mi
import numpy as np

import global_shading  # noqa: F401
import mitsuba_scenes
from global_shading.radiosity import form_factors, integrator as radiosity, patches as patches_mod
from harness import interleaved, repeat

RAYS = 256


def _scene():
    return mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=32))


def _tracer(scene, count):
    h, _ = patches_mod.plan(scene, patches=count)
    return form_factors.Tracer(patches_mod.build(scene, patch_size=h))


def throughput(scene, count, pairs):
    tracer = _tracer(scene, count)
    n = tracer.patches.count
    ray, _ = tracer.rays(mi.UInt32(np.arange(n)), RAYS, 0, 0)
    dr.eval(ray)
    dr.sync_thread()

    def ceiling():
        np.array(tracer.scene.ray_intersect_preliminary(ray, coherent=False).t)

    def estimate():
        form_factors.estimate(tracer, RAYS, seed=0)

    timing = interleaved(estimate, ceiling, pairs=pairs)
    rays = n * RAYS
    return {"patches": n, "rays": rays, **timing, "fraction": 1.0 / timing["ratio"],
            "rays_per_s": rays / timing["candidate"]["median"],
            "ceiling_rays_per_s": rays / timing["baseline"]["median"]}


def whole_solve(scene, count, times):
    start = time.perf_counter()
    first = radiosity.solve(scene, patches=count, rays=RAYS)
    cold = time.perf_counter() - start
    warm = repeat(lambda: radiosity.solve(scene, patches=count, rays=RAYS), times=times, warmup=0)
    return {"patches": first.patches.count, "cold_s": cold, "warm": warm, "iterations": first.result.iterations,
            "residual": first.result.residual, "parts": first.seconds}


def scaling(scene, counts, shooting_counts):
    rows = []
    for count, solver in [(c, "jacobi") for c in counts] + [(c, "shooting") for c in shooting_counts]:
        radiosity.solve(scene, patches=min(count, 500), rays=RAYS, solver=solver)     # kernels compiled
        start = time.perf_counter()
        solution = radiosity.solve(scene, patches=count, rays=RAYS, solver=solver)
        total = time.perf_counter() - start
        n = solution.patches.count
        f_bytes = solution.stored_entries * form_factors.BYTES_PER_ENTRY + 8 * n
        rows.append({"nominal": count, "patches": n, "solver": solver,
                     "form_factor_s": solution.seconds.get("form_factors", 0.0),
                     "solve_s": solution.seconds["solve"], "total_s": total,
                     "iterations": solution.result.iterations, "residual": solution.result.residual,
                     "f_mib": f_bytes / 2**20,
                     "memory_mib": (f_bytes + n * patches_mod.BYTES_PER_PATCH) / 2**20,
                     "planned_mib": form_factors.memory_needed(n, RAYS, solver != "shooting") / 2**20})
    jacobi = [r for r in rows if r["solver"] == "jacobi"]
    slope = (math.log(jacobi[-1]["form_factor_s"] / jacobi[0]["form_factor_s"])
             / math.log(jacobi[-1]["patches"] / jacobi[0]["patches"])) if len(jacobi) > 1 else float("nan")
    return {"rows": rows, "form_factor_exponent": slope}


def run(cfg):
    quick = cfg["quick"]
    scene = _scene()
    radiosity.solve(scene, patches=200, rays=RAYS)             # compile the kernels once
    return {
        "throughput": throughput(scene, 500 if quick else 2000, 3 if quick else cfg["pairs"]),
        "solve": whole_solve(scene, 500 if quick else 2000, 2 if quick else 3),
        "scaling": scaling(scene, (250, 500, 1000) if quick else (500, 2000, 8000),
                           (2000,) if quick else (2000, 32000)),
    }


def markdown(result, cfg):
    t, s, sc = result["throughput"], result["solve"], result["scaling"]
    ok = lambda flag: "met" if flag else "**missed**"   # noqa: E731
    rows = [
        f"| radiosity form-factor rays/s / ray-casting ceiling ({t['patches']} patches × {RAYS}) | ≥ 0.5 | "
        f"{t['fraction']:.3f} | {ok(t['fraction'] >= 0.5)} |",
        f"| radiosity: whole cornell-box solve, {s['patches']} patches × {RAYS} rays (first call) | ≤ 10 s | "
        f"{s['cold_s']:.2f} s | {ok(s['cold_s'] <= 10)} |",
    ]
    lines = [
        "### Radiosity (cornell-box)", "",
        f"- form factors: {t['rays'] / 1e6:.2f} M rays in {t['candidate']['median']:.3f} s "
        f"[{t['candidate']['min']:.3f}, {t['candidate']['max']:.3f}] = {t['rays_per_s'] / 1e6:.2f} M rays/s; "
        f"the bare ceiling on the same rays {t['baseline']['median']:.3f} s = {t['ceiling_rays_per_s'] / 1e6:.2f} "
        f"M rays/s; fraction {t['fraction']:.3f} (1 / the median over {t['pairs']} interleaved pairs of form-factor time / ceiling time)",
        f"- whole solve: first call {s['cold_s']:.2f} s, then {s['warm']['median']:.2f} s "
        f"[{s['warm']['min']:.2f}, {s['warm']['max']:.2f}]; Jacobi {s['iterations']} iterations to residual "
        f"{s['residual']:.1e}; parts of the first: "
        + ", ".join(f"{k} {v:.3f} s" for k, v in s["parts"].items()),
        "",
        "| patches (asked) | patches | solver | form factors s | solve s | iterations | F MiB | memory MiB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in sc["rows"]:
        lines.append(f"| {r['nominal']} | {r['patches']} | {r['solver']} | {r['form_factor_s']:.3f} | "
                     f"{r['solve_s']:.3f} | {r['iterations']} | {r['f_mib']:.1f} | {r['memory_mib']:.1f} |")
    lines += ["", f"Form-factor time grows as N^{sc['form_factor_exponent']:.2f} over the Jacobi rows (O(N·rays) "
              "is N^1; O(N²) would be N^2). F holds one entry per ray (12 bytes), so its memory is N·rays·12 B; "
              "shooting stores no F and casts its rays batch by batch (its solve time includes them)."]
    return rows, lines
