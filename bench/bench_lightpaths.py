"""Benchmark: lightpaths against Mitsuba's path — the cost per sample of sorting light by expressions.

Time per sample of ``lightpaths`` as a ratio of ``path``'s at the same max_depth (8) on the Cornell box
at 256² (targets: ≤ 1.3x with the six default classes, ≤ 1.5x with eight expressions, with and without
one that tells D from G), interleaved
pairs in one process after a warm-up (bench/harness.py), each render forced (``np.array``). Also
measured: a classes set that tells D from G (its extra BSDF evaluations at phong vertices), the
kernel's compile time (the warm-up), and that a scene parameter change compiles no kernel.
Timed by the process's CPU time (``cfg["clock"] = "wall"`` for the wall clock): on a shared machine the
wall clock measures the neighbours; the load average (``os.getloadavg``) is recorded with the numbers.

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_lightpaths as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[1], sep='\\n')"
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

import local_shading  # noqa: F401  (backend first)
import global_shading  # noqa: F401
import drjit as dr
import mitsuba as mi

import mitsuba_scenes
from harness import summary

# eight expressions: the six default classes and two more; the second set's radiosity light (LD*E)
# tells D from G, so phong vertices split their light by lobe (extra BSDF evaluations)
DEFAULT_SIX = ("emitters=LE; direct=L[DG]E; indirect=L[DG][DG]+E; caustics=L.*S[DG]E; mirrors=L.*SE; "
               "rest=L.*S.*[DG][DG]E")
EIGHT = DEFAULT_SIX + "; whitted=L[DG]S*E; through_glass=L.*<ST>E"
EIGHT_DG = DEFAULT_SIX + "; whitted=L[DG]S*E; radiosity=LD*E"
CASES = (("default classes", "default", 1.3), ("eight expressions", EIGHT, 1.5),
         ("eight expressions, one telling D from G", EIGHT_DG, 1.5))


def _settings(cfg):
    quick = cfg.get("quick", False)
    return {"res": 256, "spp": 4 if quick else 16, "pairs": 5 if quick else 7, "depth": 8,
            "clock": cfg.get("clock", "cpu")}


def _render(scene, integrator, spp):
    return lambda: np.array(mi.render(scene, integrator=integrator, spp=spp, seed=0))    # forces the kernels


def _interleaved(candidate, baseline, pairs, clock) -> dict:
    """bench/harness.py's interleaved pairs after a warm-up, on ``clock``."""
    def timed(fn):
        start = clock()
        fn()
        return clock() - start
    warm_a, warm_b = timed(candidate), timed(baseline)
    a, b = [], []
    for _ in range(pairs):
        a.append(timed(candidate))
        b.append(timed(baseline))
    ratios = [x / y for x, y in zip(a, b)]
    return {"candidate": summary(a), "baseline": summary(b), "warmup_candidate": warm_a, "warmup_baseline": warm_b,
            "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios), "pairs": pairs}


def _compiles_on_change(scene, integrator):
    """JIT kernels compiled (not cache hits) while a wall's albedo changes three times."""
    params = mi.traverse(scene)
    np.array(mi.render(scene, integrator=integrator, spp=1))
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        for i in range(3):
            params["white.diffuse_reflectance.value"] = mi.Color3f(0.4 + 0.1 * i, 0.5, 0.5)
            params.update()
            np.array(mi.render(scene, integrator=integrator, spp=1))
        history = dr.kernel_history()
    return sum(1 for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit"))


def run(cfg) -> dict:
    s = _settings(cfg)
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=s["res"]))
    path = mi.load_dict({"type": "path", "max_depth": s["depth"]})
    out = {"settings": s, "load_before": os.getloadavg(), "cases": {}}
    for label, classes, target in CASES:
        ours = mi.load_dict({"type": "lightpaths", "max_depth": s["depth"], "classes": classes})
        clock = time.process_time if s["clock"] == "cpu" else time.perf_counter
        r = _interleaved(_render(scene, ours, s["spp"]), _render(scene, path, s["spp"]), s["pairs"], clock)
        r["target"] = target
        r["classes"] = len(ours.classes)
        r["splits_dg"] = bool(ours.tables.split_dg)
        r["samples_per_s"] = s["res"] ** 2 * s["spp"] / r["candidate"]["median"]
        r["path_samples_per_s"] = s["res"] ** 2 * s["spp"] / r["baseline"]["median"]
        out["cases"][label] = r
    small = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    out["compiled_on_change"] = _compiles_on_change(small, mi.load_dict({"type": "lightpaths", "max_depth": 8}))
    out["load_after"] = os.getloadavg()
    return out


def markdown(result, cfg):
    s = result["settings"]
    rows = []
    for label, r in result["cases"].items():
        ok = r["ratio"] <= r["target"]
        rows.append(f"| lightpaths ({label}) time per sample / path's, Cornell box {s['res']}², max_depth "
                    f"{s['depth']} | ≤ {r['target']:g} | {r['ratio']:.2f} | {'met' if ok else '**missed**'} |")
    rows.append(f"| kernels compiled by 3 scene parameter changes (lightpaths) | 0 | {result['compiled_on_change']} | "
                f"{'met' if result['compiled_on_change'] == 0 else '**missed**'} |")
    load = ", ".join(f"{v:.2f}" for v in result["load_before"])
    per = "M samples per CPU second" if s["clock"] == "cpu" else "M samples/s"
    lines = ["### lightpaths: light path expressions (global_shading/lightpaths/)", "",
             f"Cornell box {s['res']}x{s['res']}, {s['spp']} spp, max_depth {s['depth']}, "
             f"{'CPU time of the process' if s['clock'] == 'cpu' else 'wall clock'}, lightpaths / path, median "
             f"[min, max] of {s['pairs']} interleaved pairs; load average before {load}:", ""]
    for label, r in result["cases"].items():
        lines.append(f"- {label} ({r['classes']} classes{', D/G split at phong vertices' if r['splits_dg'] else ''}): "
                     f"ratio {r['ratio']:.2f} [{r['ratio_min']:.2f}, {r['ratio_max']:.2f}]; lightpaths "
                     f"{r['samples_per_s'] / 1e6:.2f} {per}, path "
                     f"{r['path_samples_per_s'] / 1e6:.2f} {per}; "
                     f"warm-up (JIT) {r['warmup_candidate']:.2f} s vs {r['warmup_baseline']:.2f} s")
    lines += ["", "Where the time goes: per event and class the kernel does one or two look-ups in a UInt32 table "
              "(the class's DFA) and adds the contribution where the state accepts; the film splats 3 more "
              "channels per class (measured once, 6 classes: ~10 % of path's time for the AOVs' splatting, ~10 % "
              "for the kernel). A set that tells D from G adds three single-lobe BSDF evaluations per phong "
              "vertex (NEE's f_D, the sampled direction's f_D and f_G) and one random number."]
    return rows, lines
