"""Benchmark: the research report's cost beyond its renders (issue 18), cold and warm.

3 scenes (cornell-box, indirect-room and a user's XML: a diffuse sphere over a plane) × 4
methods (local, whitted, depth:3, path) at 256² (64² with --quick), 16 spp, the reference at
512 spp (64), all four of them cold in a fresh cache:

- overhead: the report's wall time (in process) minus the seconds of its renders (reference
  halves and methods as :func:`compare.engine.render.render_loaded` times them, kernel compiles
  included); what is left is scene loading, metrics with their ±, error and FLIP maps, insets,
  the PDF/PNG grids, tables and the page. Target ≤ 20 % of the render seconds. Split into
  measuring (metrics, store, loads: the build's "measuring" minus the renders; FLIP's own calls
  timed apart), the scene's files and the rest (tables, provenance, page).
- the same at the issue's example ``--ref-spp 4096`` (full run only; its own fresh cache): the
  same overhead over ~8x the reference's render time.
- warm: the same ``lightgap report`` command again as a new process with the cache warm (every
  render read back): its whole wall time, interpreter start included. Target ≤ 10 s.

Load average before and after each arm is recorded: two shared cores make every number noisy,
FLIP's most: flip_evaluator's OpenMP threads spin at each barrier for a partner thread the
scheduler gave to another process. So the bench also times the build's 12 FLIP pairs alone in
new processes under libgomp's default wait and three that give the core up sooner.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OVERHEAD_TARGET, WARM_TARGET = 0.20, 10.0
EXAMPLE_REF_SPP = 4096         # the example command's reference
METHODS = "local,whitted,depth:3,path"
XML = """<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>
  <shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="5"/><translate z="-1.5"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
  <emitter type="point"><point name="position" x="2" y="2" z="3"/><rgb name="intensity" value="20"/></emitter>
</scene>
"""


def _settings(cfg) -> dict:
    return {"res": 64, "spp": 16, "ref_spp": 64} if cfg["quick"] else {"res": 256, "spp": 16, "ref_spp": 512}


def _timed_flip():
    """Wrap FLIP's evaluate to sum its seconds: (list holding the sum, undo)."""
    import flip_evaluator
    original, spent = flip_evaluator.evaluate, [0.0]

    def evaluate(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - start
    flip_evaluator.evaluate = evaluate
    return spent, lambda: setattr(flip_evaluator, "evaluate", original)


def _cold(folder: str, s: dict) -> dict:
    """One cold build (fresh cache) in process: its seconds, split, and the load around it."""
    from compare.research import build
    from compare.engine.store import Store
    xml = Path(folder) / "sphere.xml"
    xml.write_text(XML.format(res=s["res"]))
    scenes = f"cornell-box,indirect-room,{xml}"
    out, cache = os.path.join(folder, "out"), os.path.join(folder, "cache")
    load_before = os.getloadavg()
    flip, undo = _timed_flip()
    try:
        report = build.write(scenes, out, methods=METHODS, spp=s["spp"], ref_spp=s["ref_spp"],
                             params={"resolution": str(s["res"])}, store=Store(cache))
    finally:
        undo()
    assert not report.failures, report.failures
    sec = report.seconds
    overhead = sec["total"] - sec["renders"]
    return {"scenes": scenes, "out": out, "cache": cache, "renders_s": sec["renders"], "total_s": sec["total"],
            "overhead_s": overhead, "overhead_ratio": overhead / sec["renders"],
            "measuring_s": sec["measuring"] - sec["renders"], "flip_s": flip[0], "files_s": sec["scene_files"],
            "rest_s": sec["total"] - sec["measuring"] - sec["scene_files"],
            "load": [round(x, 2) for x in load_before + os.getloadavg()]}


# FLIP's 12 pairs of the cold build, alone in a new process: the seconds of all of them, as lightgap calls them
FLIP_ALONE = """
import glob, json, os, sys, time
from compare import metrics
from compare.image.io import read_exr
spent = 0.0
for folder in sorted(glob.glob(os.path.join(sys.argv[1], "scenes", "*"))):
    reference = read_exr(os.path.join(folder, "reference.exr"))
    exposures = metrics.flip_exposures(reference)
    for test in sorted(glob.glob(os.path.join(folder, "*.exr"))):
        if os.path.basename(test).count(".") == 1 and not test.endswith("reference.exr"):
            image = read_exr(test)
            start = time.perf_counter()
            metrics.flip(reference, image, exposures=exposures)
            spent += time.perf_counter() - start
print(json.dumps(spent))
"""
# how libgomp waits at FLIP's barriers: its default (spin ~300k times, then sleep) and two that yield sooner
FLIP_WAITS = {"default": {}, "GOMP_SPINCOUNT=1000": {"GOMP_SPINCOUNT": "1000"},
              "OMP_WAIT_POLICY=passive": {"OMP_WAIT_POLICY": "passive"}, "OMP_NUM_THREADS=1": {"OMP_NUM_THREADS": "1"}}


def _flip_waits(out: str) -> dict:
    """FLIP's seconds for the report's pairs under each of :data:`FLIP_WAITS`, each in a new
    process, in turn twice (the shorter kept): on shared cores OpenMP's spinning threads wait for
    a partner the scheduler took away, which is the noise in the report's FLIP seconds."""
    seconds = {}
    for _ in range(2):
        for name, extra in FLIP_WAITS.items():
            env = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY",
                                                                    "OMP_NUM_THREADS")}
            done = subprocess.run([sys.executable, "-c", FLIP_ALONE, out], cwd=ROOT, env={**env, **extra}, check=True,
                                  capture_output=True, text=True, timeout=600)
            took = float(done.stdout.strip().splitlines()[-1])
            seconds[name] = min(seconds.get(name, took), took)
    return {"seconds": seconds, "load": [round(x, 2) for x in os.getloadavg()]}


def run(cfg) -> dict:
    s = _settings(cfg)
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-research-") as folder:
        cold = _cold(folder, s)
        flip_waits = _flip_waits(cold["out"])
        argv = [sys.executable, "-m", "compare", "report", "--scenes", cold["scenes"], "--methods", METHODS,
                "--res", str(s["res"]), "--spp", str(s["spp"]), "--ref-spp", str(s["ref_spp"]),
                "--out", cold["out"], "--cache", cold["cache"], "-q"]
        start = time.perf_counter()
        subprocess.run(argv, cwd=ROOT, check=True, capture_output=True, timeout=1800)
        warm = time.perf_counter() - start
    result = {**s, **{k: v for k, v in cold.items() if k not in ("scenes", "out", "cache")}, "warm_s": warm,
              "flip_waits": flip_waits}
    if not cfg["quick"]:
        with tempfile.TemporaryDirectory(prefix="lightgap-bench-research-4096-") as folder:
            big = _cold(folder, {**s, "ref_spp": EXAMPLE_REF_SPP})
        result["example"] = {"ref_spp": EXAMPLE_REF_SPP,
                             **{k: v for k, v in big.items() if k not in ("scenes", "out", "cache")}}
    return result


def _split(r) -> str:
    return (f"overhead {r['overhead_s']:.1f} s = measuring {r['measuring_s']:.1f} s (metrics and their ±, scene loads, "
            f"store; of it FLIP {r['flip_s']:.1f} s) + scene files {r['files_s']:.1f} s (images, |error| and FLIP "
            f"maps, insets, PDF/PNG grids) + tables and page {r['rest_s']:.1f} s; load average before "
            f"{'/'.join(map(str, r['load'][:3]))}, after {'/'.join(map(str, r['load'][3:]))}")


def markdown(result, cfg):
    r = result
    size = f"3 scenes × 4 methods at {r['res']}², {r['spp']} spp, reference {r['ref_spp']} spp"
    rows = [f"| research report overhead beyond renders ({size}) | ≤ {100 * OVERHEAD_TARGET:.0f} % | "
            f"{100 * r['overhead_ratio']:.1f} % | {'met' if r['overhead_ratio'] <= OVERHEAD_TARGET else '**missed**'} |"]
    if "example" in r:
        e = r["example"]
        rows.append(f"| the same at the issue's example reference ({e['ref_spp']} spp) | ≤ {100 * OVERHEAD_TARGET:.0f} % | "
                    f"{100 * e['overhead_ratio']:.1f} % | {'met' if e['overhead_ratio'] <= OVERHEAD_TARGET else '**missed**'} |")
    rows.append(f"| research report re-run, cache warm (whole process) | ≤ {WARM_TARGET:.0f} s | {r['warm_s']:.1f} s | "
                f"{'met' if r['warm_s'] <= WARM_TARGET else '**missed**'} |")
    details = ["### The research report (issue 18)", "",
               f"- {size}: cold build {r['total_s']:.1f} s in process, of which renders {r['renders_s']:.1f} s "
               f"(reference halves + methods, compiles included); {_split(r)}"]
    if "example" in r:
        e = r["example"]
        details.append(f"- reference {e['ref_spp']} spp (the issue's example), its own cold cache: cold build "
                       f"{e['total_s']:.1f} s, renders {e['renders_s']:.1f} s; {_split(e)}")
    details.append(f"- the same command again with the cache warm: {r['warm_s']:.1f} s (a new process)")
    if "flip_waits" in r:
        w = r["flip_waits"]
        details.append("- FLIP's 12 pairs alone in a new process, by how OpenMP waits (shorter of two): "
                       + ", ".join(f"{name} {sec:.2f} s" for name, sec in w["seconds"].items())
                       + f" (load average {'/'.join(map(str, w['load']))})")
    return rows, details
