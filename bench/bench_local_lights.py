"""Benchmark: ``local`` under many lights — a kernel whose size does not grow with the lights.

1. The first render's trace + compile time with 1, 8 and 128 point lights (target: 128 / 1 ≤ 1.5),
   each in a fresh child process with an empty Dr.Jit kernel cache (``DRJIT_CACHE_DIR``), so every
   kernel is traced and compiled: the first render's wall time minus its kernels' run time (Dr.Jit's
   kernel history), the median of ``repeats`` children. The same for the unrolled loop over the
   lights (the integrator's ``_unrolled_lights``, what ``local`` did before), for comparison.
2. The warm render time at 1, 8 and 128 lights (median of 5 after the first render, 16 spp at the
   run's resolution, at most 128x128; wall time and its kernels' run time), and the cost of one more light per sample: render time
   stays linear in the lights. The unrolled loop's kernels in the same process, interleaved with
   the symbolic loop's (symbolic / unrolled per pair, median).

``quick`` measures 5 children per light count (1 for the unrolled loop), the full run 7 (3).

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_local_lights as b; \\
        r = b.run({'quick': True, 'res': 96, 'spp': 4}); print(*b.markdown(r, {'quick': True, 'res': 96, 'spp': 4})[1], sep='\\n')"
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

TARGET_RATIO = 1.5
LIGHT_COUNTS = (1, 8, 128)
FIRST_RES, FIRST_SPP = 32, 1          # the first render: small, its kernels' run time is a few ms
# warm renders: 16 spp, so that the kernel, not the trace, dominates; at most 128x128 (128 lights x 5 repeats)
WARM_SPP, WARM_MAX_RES = 16, 128
ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, sys, time
sys.path[:0] = [%(root)r, %(bench)r]
import local_shading, drjit as dr, mitsuba as mi, numpy as np
from bench_local_lights import lights_scene
from harness import load_average  # noqa: E402  (bench/ is on sys.path: run.py, or python bench/X.py)
scene = mi.load_dict(lights_scene(%(lights)d, %(first_res)d))
integrator = mi.load_dict({"type": "local"})
integrator._unrolled_lights = %(unrolled)r
with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
    start = time.perf_counter()
    np.array(mi.render(scene, integrator=integrator, spp=%(first_spp)d))
    wall = time.perf_counter() - start
    history = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
run = sum(k["execution_time"] for k in history) / 1e3
compile_ = sum(k["codegen_time"] + k["backend_time"] for k in history) / 1e3
warm = {False: [], True: []}         # unrolled? -> [(wall s, kernels s)], the two interleaved
if %(warm)r:
    scene = mi.load_dict(lights_scene(%(lights)d, %(res)d))
    both = {}
    for unrolled in (False, True):
        both[unrolled] = mi.load_dict({"type": "local"})
        both[unrolled]._unrolled_lights = unrolled
        np.array(mi.render(scene, integrator=both[unrolled], spp=%(spp)d))      # warm-up: compiles
    for seed in range(%(warm_repeats)d):
        for unrolled in (False, True):
            with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
                start = time.perf_counter()
                np.array(mi.render(scene, integrator=both[unrolled], spp=%(spp)d, seed=seed + 1))
                wall_s = time.perf_counter() - start
                warm[unrolled].append((wall_s, sum(k["execution_time"] for k in dr.kernel_history()) / 1e3))
median = lambda values: sorted(values)[len(values) // 2] if values else None
print(json.dumps({"first_s": wall, "trace_compile_s": wall - run, "compile_s": compile_,
                  "operations": max(k["operation_count"] for k in history),
                  "cache_hits": sum(1 for k in history if k["cache_hit"] or k["cache_disk"]),
                  "warm_s": median([w for w, _ in warm[False]]),
                  "warm_kernels_s": median([k for _, k in warm[False]]),
                  "unrolled_warm_kernels_s": median([k for _, k in warm[True]]),
                  "warm_kernel_ratio": median([a[1] / b[1] for a, b in zip(warm[False], warm[True])])}))
"""


def lights_scene(count: int, resolution: int) -> dict:
    """The point-lit Cornell box with its light replaced by ``count`` point lights at seeded random
    places under the ceiling, of total intensity 1 W/sr (so every count gives a similar image)."""
    import numpy as np
    import mitsuba_scenes
    scene = mitsuba_scenes.build("cornell-box-point", resolution=resolution)
    del scene["light"]
    rng = np.random.default_rng(count)
    for i in range(count):
        position = [float(rng.uniform(-0.8, 0.8)), float(rng.uniform(0.0, 0.9)), float(rng.uniform(-0.8, 0.8))]
        scene[f"light{i:03d}"] = mitsuba_scenes.parts.point_light(position, 1.0 / count)
    return scene


def _child(lights: int, unrolled: bool, cfg, warm: bool) -> dict:
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-kernels-") as kernels:
        code = _CHILD % {"root": str(ROOT), "bench": str(Path(__file__).parent), "lights": lights,
                         "unrolled": unrolled, "first_res": FIRST_RES, "first_spp": FIRST_SPP, "warm": warm,
                         "res": _warm_res(cfg), "spp": WARM_SPP, "warm_repeats": 5}
        env = {**os.environ, "DRJIT_CACHE_DIR": kernels, "PYTHONPATH": str(ROOT)}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(f"{lights} lights: {out.stderr.strip().splitlines()[-1:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _warm_res(cfg) -> int:
    return min(cfg["res"], WARM_MAX_RES)




def run(cfg) -> dict:
    repeats, unrolled_repeats = (5, 1) if cfg.get("quick") else (7, 3)
    out = {"load_before": load_average(), "counts": {}}
    # round robin over the light counts, so that a burst of load on a shared machine hits them alike
    symbolic_runs = {n: [] for n in LIGHT_COUNTS}
    unrolled_runs = {n: [] for n in LIGHT_COUNTS}
    for k in range(repeats):
        for lights in LIGHT_COUNTS:
            symbolic_runs[lights].append(_child(lights, False, cfg, warm=(k == 0)))
            if k < unrolled_repeats:
                unrolled_runs[lights].append(_child(lights, True, cfg, warm=False))
    for lights in LIGHT_COUNTS:
        children, unrolled = symbolic_runs[lights], unrolled_runs[lights]
        times = [c["trace_compile_s"] for c in children]
        out["counts"][lights] = {
            "trace_compile_s": {"min": min(times), "median": statistics.median(times), "max": max(times)},
            "compile_s": statistics.median(c["compile_s"] for c in children),
            "operations": children[0]["operations"], "cache_hits": sum(c["cache_hits"] for c in children),
            "warm_s": children[0]["warm_s"], "warm_kernels_s": children[0]["warm_kernels_s"],
            "unrolled_trace_compile_s": statistics.median(c["trace_compile_s"] for c in unrolled),
            "unrolled_operations": unrolled[0]["operations"],
            "unrolled_warm_kernels_s": children[0]["unrolled_warm_kernels_s"],
            "warm_kernel_ratio": children[0]["warm_kernel_ratio"]}
    counts = out["counts"]
    out["ratio"] = counts[128]["trace_compile_s"]["median"] / counts[1]["trace_compile_s"]["median"]
    # the least of the runs: load on a shared machine only ever adds time
    out["ratio_of_minima"] = counts[128]["trace_compile_s"]["min"] / counts[1]["trace_compile_s"]["min"]
    out["unrolled_ratio"] = counts[128]["unrolled_trace_compile_s"] / counts[1]["unrolled_trace_compile_s"]
    samples = _warm_res(cfg) ** 2 * WARM_SPP
    for key in ("warm_s", "warm_kernels_s", "unrolled_warm_kernels_s"):
        t1, t8, t128 = (counts[n][key] for n in LIGHT_COUNTS)
        out[f"per_light_ns_{key}"] = (t128 - t1) / 127 / samples * 1e9
        # linear in the lights: the 8-light time predicted from the 1- and 128-light times, over the measured
        out[f"linearity_8_{key}"] = (t1 + 7 * (t128 - t1) / 127) / t8
    out["load_after"] = load_average()
    return out


def markdown(result, cfg):
    ok = result["ratio"] <= TARGET_RATIO
    rows = [f"| local, first render's trace + compile, 128 lights / 1 light | ≤ {TARGET_RATIO} | "
            f"{result['ratio']:.2f} | {'met' if ok else '**missed**'} |"]
    lines = ["### local under many lights (local_shading/direct.py: one symbolic loop over the lights)", "",
             f"First render {FIRST_RES}x{FIRST_RES}, {FIRST_SPP} spp, each in a fresh process with an empty kernel "
             f"cache; trace + compile = its wall time minus its kernels' run time. Warm renders "
             f"{_warm_res(cfg)}x{_warm_res(cfg)}, {WARM_SPP} spp. Load average before {result['load_before']}, "
             f"after {result['load_after']}.", "",
             "| lights | trace + compile, s (median [min, max]) | of it compile | kernel operations | "
             "warm render, s | of it kernels, s | unrolled: trace + compile, s | unrolled: operations | "
             "unrolled: kernels, s | kernels symbolic / unrolled |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for lights, c in result["counts"].items():
        t = c["trace_compile_s"]
        lines.append(f"| {lights} | {t['median']:.3f} [{t['min']:.3f}, {t['max']:.3f}] | {c['compile_s']:.3f} | "
                     f"{c['operations']} | {c['warm_s']:.4f} | {c['warm_kernels_s']:.4f} | "
                     f"{c['unrolled_trace_compile_s']:.3f} | {c['unrolled_operations']} | "
                     f"{c['unrolled_warm_kernels_s']:.4f} | {c['warm_kernel_ratio']:.2f} |")
    lines += ["", f"- 128 / 1 lights: symbolic {result['ratio']:.2f} (of the medians; of the minima "
              f"{result['ratio_of_minima']:.2f}), unrolled {result['unrolled_ratio']:.1f}",
              f"- one more light costs {result['per_light_ns_warm_kernels_s']:.1f} ns per sample in the kernels "
              f"({result['per_light_ns_warm_s']:.1f} ns of wall time); the 8-light time predicted from the 1- and "
              f"128-light times / measured = {result['linearity_8_warm_kernels_s']:.2f} for the kernels, "
              f"{result['linearity_8_warm_s']:.2f} for the wall time (1 = linear)",
              f"- unrolled, one more light costs {result['per_light_ns_unrolled_warm_kernels_s']:.1f} ns per sample "
              f"in the kernels: symbolic / unrolled = "
              f"{result['per_light_ns_warm_kernels_s'] / result['per_light_ns_unrolled_warm_kernels_s']:.2f}"]
    return rows, lines
