"""Benchmark: bdpt against Mitsuba's path and ptracer — speed per sample, memory, error at equal spp and time.

1. Samples per second of ``bdpt`` as a ratio of ``path``'s at the same max_depth on the Cornell
   box (target: bdpt within 4x of path per sample, at max_depth 5).
2. Memory per sample: the subpath vertices a pass stores (max_depth x samples x 2 subpaths).
3. relMSE (ε = 0.01) against a long reference, at equal spp and at equal time, for the lecture's
   trio on three scenes: an open room (cornell-box), light through a slit (light-gap) and a
   caustic (glass-caustic). The reference is ``path`` at high spp where path is unbiased, and
   ``bdpt`` for glass-caustic (path cannot render the caustic; ptracer cannot see the ball).

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_bdpt as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[0], sep='\\n')"
"""

from __future__ import annotations

import time

import numpy as np

import local_shading  # noqa: F401  (backend first)
import global_shading  # noqa: F401
import mitsuba as mi

import mitsuba_scenes
from compare import metrics
from global_shading.bdpt_vertex import Vertex
from harness import interleaved

METHODS = ("path", "ptracer", "bdpt")
SCENES = (("cornell-box", "path"), ("light-gap", "path"), ("glass-caustic", "bdpt"))


def _render(scene, integrator, spp, seed=0):
    return np.array(mi.render(scene, integrator=integrator, spp=spp, seed=seed))


def _settings(cfg):
    quick = cfg.get("quick", False)
    return {"res": 32 if quick else 64, "spp": 8 if quick else 32, "ref_spp": 512 if quick else 8192,
            "speed_res": 64 if quick else 256, "speed_spp": 4 if quick else 16,
            "pairs": 2 if quick else cfg.get("pairs", 5), "depth": 8}


def bytes_per_vertex() -> int:
    """Bytes of one stored vertex: 4 per float/pointer lane, 1 per mask lane."""
    size = 0
    for kind in Vertex.DRJIT_STRUCT.values():
        lanes = 3 if kind in (mi.Point3f, mi.Normal3f, mi.Vector3f, mi.Spectrum) else 2 if kind is mi.Point2f else 1
        size += lanes * (1 if kind is mi.Bool else 4)
    return size


def run(cfg) -> dict:
    s = _settings(cfg)
    out = {"settings": s, "speed": {}, "scenes": {}}
    box = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=s["speed_res"]))
    samples = s["speed_res"] ** 2 * s["speed_spp"]
    for depth in (5, 8):
        bdpt = mi.load_dict({"type": "bdpt", "max_depth": depth})
        path = mi.load_dict({"type": "path", "max_depth": depth})
        timing = interleaved(lambda: _render(box, bdpt, s["speed_spp"]), lambda: _render(box, path, s["speed_spp"]),
                             pairs=s["pairs"])
        timing["bdpt_samples_per_s"] = samples / timing["candidate"]["median"]
        timing["path_samples_per_s"] = samples / timing["baseline"]["median"]
        timing["bytes_per_sample"] = bytes_per_vertex() * (2 * depth + 1)
        out["speed"][depth] = timing
    for name, reference_method in SCENES:
        scene = mi.load_dict(mitsuba_scenes.build(name, resolution=s["res"]))
        integrators = {m: mi.load_dict({"type": m, "max_depth": s["depth"]}) for m in METHODS}
        reference = _render(scene, integrators[reference_method], s["ref_spp"], seed=10_000)
        rows = {}
        for m in METHODS:
            _render(scene, integrators[m], 1, seed=1)                  # warm-up: compile
            start = time.perf_counter()
            image = _render(scene, integrators[m], s["spp"], seed=1)
            rows[m] = {"spp": s["spp"], "seconds": time.perf_counter() - start,
                       "relmse": metrics.relmse(reference, image)}
        budget = rows["bdpt"]["seconds"]
        for m in METHODS:
            spp = max(1, int(round(s["spp"] * budget / max(rows[m]["seconds"], 1e-9))))
            start = time.perf_counter()
            image = _render(scene, integrators[m], spp, seed=2)
            rows[m]["equal_time"] = {"spp": spp, "seconds": time.perf_counter() - start,
                                     "relmse": metrics.relmse(reference, image)}
        out["scenes"][name] = {"reference": f"{reference_method} at {s['ref_spp']} spp", "rows": rows}
    return out


def markdown(result, cfg):
    s = result["settings"]
    five = result["speed"][5]
    ok = five["ratio"] <= 4.0
    rows = [f"| bdpt time per sample / path's, Cornell box, max_depth 5 | ≤ 4 | {five['ratio']:.2f} | "
            f"{'met' if ok else '**missed**'} |"]
    lines = ["### bdpt: bidirectional path tracing (global_shading/bdpt.py)", "",
             f"Speed on the Cornell box at {s['speed_res']}x{s['speed_res']}, {s['speed_spp']} spp "
             "(bdpt / path time, median [min, max]):", ""]
    for depth, r in result["speed"].items():
        lines.append(f"- max_depth {depth}: ratio {r['ratio']:.2f} [{r['ratio_min']:.2f}, {r['ratio_max']:.2f}]; "
                     f"bdpt {r['bdpt_samples_per_s'] / 1e6:.2f} M samples/s, path {r['path_samples_per_s'] / 1e6:.2f} "
                     f"M samples/s; subpath storage {r['bytes_per_sample'] / 1024:.1f} KiB per sample "
                     f"(passes are sized to 256 MiB)")
    lines += ["", "Why: bdpt makes about max_depth²/2 connections per sample (each two BSDF evaluations, "
              "two reverse pdfs and a shadow ray) where path makes one emitter sample per bounce, and it "
              "runs as one kernel per depth and per strategy, storing every vertex in between.", "",
              f"relMSE (ε = 0.01) at {s['res']}x{s['res']}, max_depth {s['depth']}; equal time = the spp each "
              "method renders in bdpt's time:", "",
              "| scene | reference | path: spp, relMSE | ptracer: spp, relMSE | bdpt: spp, relMSE | "
              "equal time: path | ptracer | bdpt |", "|---|---|---|---|---|---|---|---|"]
    for name, entry in result["scenes"].items():
        r = entry["rows"]
        cells = [f"{r[m]['spp']}, {r[m]['relmse']:.3g}" for m in METHODS]
        timed = [f"{r[m]['equal_time']['spp']} spp, {r[m]['equal_time']['relmse']:.3g}" for m in METHODS]
        lines.append(f"| {name} | {entry['reference']} | " + " | ".join(cells) + " | " + " | ".join(timed) + " |")
    lines += ["", "ptracer renders glass-caustic's ball black (a camera ray cannot be joined through glass) "
              "and path renders no caustic: their errors there are bias, not noise."]
    return rows, lines
