"""Benchmark: the scene where bidirectional wins (issue 25 §4) — door-ajar, the three directions at equal time.

Each of path, ptracer and bdpt renders ``door-ajar`` (Veach's door scene) in the same ``seconds``: its
spp is calibrated from its own measured seconds per sample (a render at ``probe_spp`` after a warm-up
that compiles the kernel), then ``seeds`` renders at that spp give the relMSE (ε = 0.01) against a
reference. The reference is bdpt at ``ref_spp`` in two independent halves (cached in
``bench/.cache/``: it is minutes of CPU); ``relmse(a, b) / 4`` estimates its own error, stated beside
the results and required to be below all three. The target: bdpt's relMSE at least
``TARGET``× lower than the better of path and ptracer, stated as the ratio of the medians and the
spread (the smallest and largest ratio over the seed pairs).

``cfg["clock"] = "cpu"`` times by the process's CPU time (on a shared machine the wall clock measures
the neighbours).

    PYTHONPATH=$PWD .venv/bin/python -c "import sys; sys.path[:0] = ['bench']; import bench_door as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[1], sep='\\n')"
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

import local_shading  # noqa: F401  (backend first)
import global_shading  # noqa: F401
import mitsuba as mi

import mitsuba_scenes
from compare import metrics

METHODS = ("path", "ptracer", "bdpt")
SCENE = "door-ajar"
MAX_DEPTH = 5              # the lecture's transport section renders at this path length
TARGET = 2.0               # bdpt's relMSE at least this many times lower than the better other direction
CACHE = Path(__file__).parent / ".cache"


def _settings(cfg):
    quick = cfg.get("quick", False)
    return {"res": 64, "seconds": 2.0 if quick else 4.0, "seeds": 3, "probe_spp": 16,
            "ref_spp": 4096 if quick else 8192, "depth": MAX_DEPTH, "clock": cfg.get("clock", "cpu")}


def _clock(kind):
    return time.process_time if kind == "cpu" else time.perf_counter


def _render(scene, integrator, spp, seed, clock):
    start = clock()
    image = np.array(mi.render(scene, integrator=integrator, spp=spp, seed=seed))   # forces the kernels
    return image, clock() - start


def reference(scene, s, params=()) -> tuple[np.ndarray, float]:
    """bdpt at ``ref_spp`` as two halves (cached): (their mean, its relMSE estimated as relmse(a, b) / 4)."""
    tag = "-".join(f"{k}{v}" for k, v in params)
    path = CACHE / f"{SCENE}{tag}-{s['res']}-bdpt{s['depth']}-{s['ref_spp']}.npz"
    if path.exists():
        data = np.load(path)
        a, b = data["a"], data["b"]
    else:
        bdpt = mi.load_dict({"type": "bdpt", "max_depth": s["depth"]})
        half = s["ref_spp"] // 2
        a = np.array(mi.render(scene, integrator=bdpt, spp=half, seed=10_000))
        b = np.array(mi.render(scene, integrator=bdpt, spp=half, seed=20_000))
        CACHE.mkdir(exist_ok=True)
        np.savez_compressed(path, a=a, b=b)
    return (a + b) / 2, metrics.relmse(a, b) / 4


def run(cfg) -> dict:
    s = _settings(cfg)
    clock = _clock(s["clock"])
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build(SCENE, resolution=s["res"]))
    ref, noise = reference(scene, s)
    rows = {}
    for m in METHODS:
        integrator = mi.load_dict({"type": m, "max_depth": s["depth"]})
        _render(scene, integrator, s["probe_spp"], 1, clock)                  # warm-up: compile at this spp
        per_spp = _render(scene, integrator, s["probe_spp"], 2, clock)[1] / s["probe_spp"]
        spp = max(1, round(s["seconds"] / per_spp))
        _render(scene, integrator, spp, 3, clock)                              # ptracer compiles per spp
        images, seconds = zip(*(_render(scene, integrator, spp, 100 + i, clock) for i in range(s["seeds"])))
        rows[m] = {"spp": spp, "seconds": list(seconds), "relmse": [metrics.relmse(ref, x) for x in images],
                   "mean": [float(x.mean()) for x in images]}
    other = [min(rows["path"]["relmse"][i], rows["ptracer"]["relmse"][i]) for i in range(s["seeds"])]
    ratios = [o / b for o, b in zip(other, rows["bdpt"]["relmse"])]
    best_other = min(("path", "ptracer"), key=lambda m: statistics.median(rows[m]["relmse"]))
    return {"settings": s, "reference_relmse": noise, "reference_mean": float(ref.mean()), "rows": rows,
            "best_other": best_other,
            "ratio": statistics.median(rows[best_other]["relmse"]) / statistics.median(rows["bdpt"]["relmse"]),
            "ratio_min": min(ratios), "ratio_max": max(ratios)}


def markdown(result, cfg):
    s, r = result["settings"], result["rows"]
    ratio = result["ratio"]
    rows = [f"| door-ajar: bdpt's relMSE at equal time / the better of path and ptracer, {s['res']}² | "
            f"≥ {TARGET:g}× lower | {ratio:.2f}× [{result['ratio_min']:.2f}, {result['ratio_max']:.2f}] | "
            f"{'met' if ratio >= TARGET else '**missed**'} |"]
    clock = "CPU time of the process" if s["clock"] == "cpu" else "wall-clock time"
    lines = [f"### door-ajar: the scene where bidirectional wins (issue 25 §4)", "",
             f"{s['res']}², max_depth {s['depth']}, {s['seconds']:g} s of {clock} per image, {s['seeds']} seeds; "
             f"reference bdpt at {s['ref_spp']} spp (two halves), its own relMSE {result['reference_relmse']:.3g}.", "",
             "| method | spp in the budget | seconds (each seed) | relMSE (each seed) | image mean (each seed) |",
             "|---|---|---|---|---|"]
    for m in METHODS:
        lines.append(f"| {m} | {r[m]['spp']} | " + ", ".join(f"{x:.2f}" for x in r[m]["seconds"]) + " | "
                     + ", ".join(f"{x:.3g}" for x in r[m]["relmse"]) + " | "
                     + ", ".join(f"{x:.4g}" for x in r[m]["mean"]) + " |")
    lines += ["", f"bdpt / {result['best_other']} (the better other direction): {ratio:.2f}× lower relMSE "
              f"(ratio of medians; per seed, against the better of the two, {result['ratio_min']:.2f}–"
              f"{result['ratio_max']:.2f}×); reference mean {result['reference_mean']:.4g}."]
    return rows, lines
