"""Benchmark: the research report's cost beyond its renders (issue 18), cold and warm.

3 scenes (cornell-box, indirect-room and a user's XML: a diffuse sphere over a plane) × 4
methods (local, whitted, depth:3, path) at 256² (64² with --quick), 16 spp, the reference at
512 spp (64), all four of them cold in a fresh cache:

- overhead: the report's wall time (in process) minus the seconds of its renders (reference
  halves and methods as :func:`compare.render.render_loaded` times them, kernel compiles
  included); what is left is scene loading, metrics with their ±, error maps, insets, the
  PDF/PNG grids, tables and the page. Target ≤ 20 % of the render seconds.
- warm: the same ``lightgap report`` command again as a new process with the cache warm (every
  render read back): its whole wall time, interpreter start included. Target ≤ 10 s.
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


def run(cfg) -> dict:
    from compare.research import build
    from compare.store import Store
    s = _settings(cfg)
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-research-") as folder:
        xml = Path(folder) / "sphere.xml"
        xml.write_text(XML.format(res=s["res"]))
        scenes = f"cornell-box,indirect-room,{xml}"
        out, cache = os.path.join(folder, "out"), os.path.join(folder, "cache")
        report = build.write(scenes, out, methods=METHODS, spp=s["spp"], ref_spp=s["ref_spp"],
                             params={"resolution": str(s["res"])}, store=Store(cache))
        assert not report.failures, report.failures
        argv = [sys.executable, "-m", "compare", "report", "--scenes", scenes, "--methods", METHODS,
                "--res", str(s["res"]), "--spp", str(s["spp"]), "--ref-spp", str(s["ref_spp"]),
                "--out", out, "--cache", cache, "-q"]
        start = time.perf_counter()
        subprocess.run(argv, cwd=ROOT, check=True, capture_output=True, timeout=1800)
        warm = time.perf_counter() - start
    renders, total = report.seconds["renders"], report.seconds["total"]
    return {**s, "renders_s": renders, "total_s": total, "overhead_s": total - renders,
            "overhead_ratio": (total - renders) / renders, "warm_s": warm}


def markdown(result, cfg):
    r = result
    size = f"3 scenes × 4 methods at {r['res']}², {r['spp']} spp, reference {r['ref_spp']} spp"
    rows = [f"| research report overhead beyond renders ({size}) | ≤ {100 * OVERHEAD_TARGET:.0f} % | "
            f"{100 * r['overhead_ratio']:.1f} % | {'met' if r['overhead_ratio'] <= OVERHEAD_TARGET else '**missed**'} |",
            f"| research report re-run, cache warm (whole process) | ≤ {WARM_TARGET:.0f} s | {r['warm_s']:.1f} s | "
            f"{'met' if r['warm_s'] <= WARM_TARGET else '**missed**'} |"]
    details = ["### The research report (issue 18)", "",
               f"- {size}: cold build {r['total_s']:.1f} s in process, of which renders {r['renders_s']:.1f} s "
               f"(reference halves + methods, compiles included); overhead {r['overhead_s']:.1f} s "
               f"(scene loads, metrics and their ±, maps, insets, PDF/PNG grids, tables, page)",
               f"- the same command again with the cache warm: {r['warm_s']:.1f} s (a new process)"]
    return rows, details
