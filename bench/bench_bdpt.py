"""Benchmark: bdpt against Mitsuba's path and ptracer — speed per sample, memory, error at equal spp and time.

1. Time per sample of ``bdpt`` as a ratio of ``path``'s at the same max_depth (5, 8, and −1: both
   unbounded) on the Cornell box (targets ``SPEED_TARGETS``), interleaved pairs in one process, at a size
   where the per-sample cost dominates; the fixed cost of one render (tracing the pass's kernel
   in Python and generating its code: ~depth² strategies) is measured apart, at 1 spp.
2. Memory per sample: the outputs a pass stores (the subpath vertices stay in registers).
3. relMSE (ε = 0.01) against a long reference, at equal spp and at equal time, for the lecture's
   trio on four scenes: an open room (cornell-box), light through a slit from a lamp facing it
   (light-gap) or facing the wall behind it (light-gap, lamp_facing=wall: the room gets only
   light that bounced next door, Veach's door ajar), and a caustic (glass-caustic). Each method's
   time is fitted as fixed (a 1-spp render) + per-sample cost (from a render at ``spp``); equal time gives each
   method the spp that fits in bdpt's time at ``spp``. Errors are medians over ``seeds`` renders.
   The reference is ``path`` for the open room (its own ground) and ``bdpt`` elsewhere (path
   cannot render the caustic; on light-gap it is the lowest-variance unbiased method), rendered
   as two independent halves: their relMSE / 4 estimates the reference's own error, stated.

``cfg["clock"] = "cpu"`` times by the process's CPU time instead of the wall clock: on a shared
machine the wall clock measures the neighbours.

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_bdpt as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[1], sep='\\n')"
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import local_shading  # noqa: F401  (backend first)
import global_shading  # noqa: F401
import mitsuba as mi

import mitsuba_scenes
from compare import metrics

METHODS = ("path", "ptracer", "bdpt")
# issue 25's targets for bdpt's CPU time per sample over path's; -1: both unbounded (bdpt's symbolic loops)
SPEED_TARGETS = {5: 2.0, 8: 3.0, -1: 3.0}
SPEED_DEPTHS = tuple(SPEED_TARGETS)
# (label, scene, parameters, reference method)
SCENES = (("cornell-box", "cornell-box", {}, "path"),
          ("light-gap", "light-gap", {}, "bdpt"),
          ("light-gap, lamp_facing=wall", "light-gap", {"lamp_facing": "wall"}, "bdpt"),
          ("glass-caustic", "glass-caustic", {}, "bdpt"))


def _settings(cfg):
    quick = cfg.get("quick", False)
    return {"res": 64 if quick else 128, "spp": 32 if quick else 64, "ref_spp": 1024 if quick else 2048,
            "seeds": 3, "speed_res": 256, "speed_spp": 4 if quick else 16,
            "pairs": 3 if quick else cfg.get("pairs", 5), "depth": 8, "clock": cfg.get("clock", "wall")}


def _clock(kind):
    return time.process_time if kind == "cpu" else time.perf_counter


def _timed_render(scene, integrator, spp, seed, clock):
    start = clock()
    image = np.array(mi.render(scene, integrator=integrator, spp=spp, seed=seed))   # forces the kernels
    return image, clock() - start


def _speed(box, depth, s, clock):
    """Interleaved bdpt / path pairs at one depth; fixed costs from 1-spp renders at 16²."""
    bdpt = mi.load_dict({"type": "bdpt", "max_depth": depth})
    path = mi.load_dict({"type": "path", "max_depth": depth})
    for integrator in (bdpt, path):                           # warm-up: compile
        _timed_render(box, integrator, 1, 0, clock)
    times = {"bdpt": [], "path": []}
    for _ in range(s["pairs"]):
        for name, integrator in (("bdpt", bdpt), ("path", path)):
            times[name].append(_timed_render(box, integrator, s["speed_spp"], 0, clock)[1])
    ratios = [b / p for b, p in zip(times["bdpt"], times["path"])]
    small = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    fixed = {name: statistics.median(_timed_render(small, integrator, 1, 0, clock)[1] for _ in range(3))
             for name, integrator in (("bdpt", bdpt), ("path", path))}
    samples = s["speed_res"] ** 2 * s["speed_spp"]
    return {"ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
            "bdpt_samples_per_s": samples / statistics.median(times["bdpt"]),
            "path_samples_per_s": samples / statistics.median(times["path"]),
            "fixed_bdpt": fixed["bdpt"], "fixed_path": fixed["path"],
            "bytes_per_sample": bdpt.bytes_per_sample()}


def _scene_rows(label, name, params, reference_method, s, clock):
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build(name, resolution=s["res"], **params))
    integrators = {m: mi.load_dict({"type": m, "max_depth": s["depth"]}) for m in METHODS}
    half = s["ref_spp"] // 2
    a, _ = _timed_render(scene, integrators[reference_method], half, 10_000, clock)
    b, _ = _timed_render(scene, integrators[reference_method], half, 20_000, clock)
    reference = (a + b) / 2
    rows = {}
    for m in METHODS:
        _timed_render(scene, integrators[m], 1, 1, clock)     # warm-up: compile
        # the cost model t(spp) = fixed + spp · per_spp: fixed from 1-spp renders, per_spp from spp
        fixed = statistics.median(_timed_render(scene, integrators[m], 1, 3 + i, clock)[1] for i in range(3))
        images, seconds = zip(*(_timed_render(scene, integrators[m], s["spp"], 100 + i, clock)
                                for i in range(s["seeds"])))
        t_high = statistics.median(seconds)
        per_spp = max((t_high - fixed) / (s["spp"] - 1), t_high / s["spp"] / 20)   # a floor against timer noise
        rows[m] = {"spp": s["spp"], "seconds": t_high, "per_spp": per_spp, "fixed": fixed,
                   "relmse": statistics.median(metrics.relmse(reference, x) for x in images)}
        low = max(1, s["spp"] // 4)
        image_low, _ = _timed_render(scene, integrators[m], low, 2, clock)
        # relMSE ∝ spp^-slope: 1 for an unbiased estimator of finite variance (less where fireflies
        # have not yet been sampled, or where bias remains)
        rows[m]["slope"] = float(np.log(metrics.relmse(reference, image_low) / rows[m]["relmse"]) / np.log(s["spp"] / low))
    budget = rows["bdpt"]["seconds"]
    for m in METHODS:
        r = rows[m]
        spp = s["spp"] if m == "bdpt" else int(np.clip(round((budget - r["fixed"]) / r["per_spp"]), 1, 64 * s["spp"]))
        images, seconds = zip(*(_timed_render(scene, integrators[m], spp, 200 + i, clock)
                                for i in range(s["seeds"])))
        r["equal_time"] = {"spp": spp, "seconds": statistics.median(seconds),
                           "relmse": statistics.median(metrics.relmse(reference, x) for x in images)}
    return {"reference": f"{reference_method} at {s['ref_spp']} spp",
            "reference_relmse": metrics.relmse(a, b) / 4, "rows": rows}


def run(cfg) -> dict:
    s = _settings(cfg)
    clock = _clock(s["clock"])
    out = {"settings": s, "speed": {}, "scenes": {}}
    box = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", resolution=s["speed_res"]))
    for depth in SPEED_DEPTHS:
        out["speed"][depth] = _speed(box, depth, s, clock)
    for label, name, params, reference_method in SCENES:
        out["scenes"][label] = _scene_rows(label, name, params, reference_method, s, clock)
    return out


def _winner(rows, key):
    return min(METHODS, key=lambda m: rows[m][key]["relmse"] if key else rows[m]["relmse"])


def markdown(result, cfg):
    s = result["settings"]
    # a result read back from bench/last-run.json (--resume) has the depths as JSON's string keys
    result = {**result, "speed": {int(depth): r for depth, r in result["speed"].items()}}
    clock = "CPU time of the process" if s["clock"] == "cpu" else "wall-clock time"
    rows = []
    for depth, target in SPEED_TARGETS.items():
        r = result["speed"][depth]
        if depth not in result["speed"]:
            continue
        rows.append(f"| bdpt time per sample / path's, Cornell box {s['speed_res']}², max_depth {depth} | ≤ {target:g} | "
                    f"{r['ratio']:.2f} | {'met' if r['ratio'] <= target else '**missed**'} |")
    equal_time = {label: _winner(entry["rows"], "equal_time") for label, entry in result["scenes"].items()}
    wins = [label for label, m in equal_time.items() if m == "bdpt"]
    rows.append(f"| bdpt has the lowest relMSE at equal time on some scene | yes | "
                f"{', '.join(wins) if wins else 'none'} | {'met' if wins else '**missed**'} |")
    lines = ["### bdpt: bidirectional path tracing (global_shading/bdpt/)", "",
             f"Speed on the Cornell box at {s['speed_res']}x{s['speed_res']}, {s['speed_spp']} spp, {clock} "
             f"(bdpt / path, median [min, max] of {s['pairs']} interleaved pairs):", ""]
    for depth, r in result["speed"].items():
        lines.append(f"- max_depth {depth}: ratio {r['ratio']:.2f} [{r['ratio_min']:.2f}, {r['ratio_max']:.2f}]; "
                     f"bdpt {r['bdpt_samples_per_s'] / 1e6:.2f} M samples/s, path {r['path_samples_per_s'] / 1e6:.2f} "
                     f"M samples/s; fixed cost of a render (16², 1 spp) bdpt {r['fixed_bdpt'] * 1e3:.0f} ms, path "
                     f"{r['fixed_path'] * 1e3:.0f} ms; {r['bytes_per_sample']} bytes stored per sample")
    lines += ["", "Why bdpt costs more per sample: at max_depth k it makes about k²/2 connections (each two BSDF "
              "evaluations, two reverse pdfs and a shadow ray; 36 shadow rays and ~140 BSDF calls per sample at "
              "max_depth 8 against path's ~15 rays and ~20 calls). A pass is one kernel; its fixed cost is "
              "tracing it in Python and generating its code (~8k operations at max_depth 5, ~18k at 8).", "",
              f"relMSE (ε = 0.01) at {s['res']}x{s['res']}, max_depth {s['depth']}, median of {s['seeds']} seeds; "
              f"equal time = the spp each method renders in bdpt's {clock} at {s['spp']} spp (from each method's "
              "fitted fixed + per-sample cost):", "",
              "| scene | reference (its own relMSE) | equal spp: path | ptracer | bdpt | equal time: path | ptracer "
              "| bdpt | lowest at equal time |", "|---|---|---|---|---|---|---|---|---|"]
    for label, entry in result["scenes"].items():
        r = entry["rows"]
        cells = [f"{r[m]['relmse']:.3g}" for m in METHODS]
        timed = [f"{r[m]['equal_time']['spp']} spp, {r[m]['equal_time']['relmse']:.3g}" for m in METHODS]
        best = equal_time[label]
        others = min(r[m]["equal_time"]["relmse"] for m in METHODS if m != "bdpt")
        verdict = (f"bdpt ({others / r['bdpt']['equal_time']['relmse']:.2g}x lower than the next)" if best == "bdpt"
                   else f"{best} (bdpt {r['bdpt']['equal_time']['relmse'] / r[best]['equal_time']['relmse']:.2g}x higher)")
        lines.append(f"| {label} | {entry['reference']} ({entry['reference_relmse']:.2g}) | " + " | ".join(cells)
                     + " | " + " | ".join(timed) + f" | {verdict} |")
    lines += ["", "Per-sample cost, fitted (ms per spp at this size): " + "; ".join(
        f"{label}: " + ", ".join(f"{m} {entry['rows'][m]['per_spp'] * 1e3:.1f}" for m in METHODS)
        for label, entry in result["scenes"].items()) + ".",
        "", f"relMSE ∝ spp^-slope from spp/4 to spp (1 for a converging unbiased estimator; less: fireflies "
        "not yet sampled, or bias): " + "; ".join(
            f"{label}: " + ", ".join(f"{m} {entry['rows'][m]['slope']:.2f}" for m in METHODS)
            for label, entry in result["scenes"].items()) + ".",
        "", "ptracer renders glass-caustic's ball black (a camera ray cannot be joined through glass) and path "
        "renders no caustic: their errors there are bias, not noise, and do not fall with time."]
    return rows, lines
