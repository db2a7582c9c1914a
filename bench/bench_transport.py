"""Benchmark: the report's transport section (forward / backward / bidirectional at equal time).

1. Its build time at ``--quality standard`` with a cold cache (target: ≤ 40 s added to `make report`
   on a quiet machine), and again with the cache warm (every render a store hit).
2. The equal-time table it measured: per scene and method the calibrated spp, the measured seconds
   (against the budget) and the relMSE; the longest / shortest time of the three per scene
   (the section's own claim states ≤ 1.5).

``quick`` builds the draft only.

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_transport as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[1], sep='\\n')"
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

TARGET_S = 40.0


def _build(quality: str, folder: Path):
    from compare.lecture import build
    from compare.engine.store import Store
    start = time.perf_counter()
    sections, _ = build(folder / "out", quality, ["transport"], Store(folder / "cache"), progress=False)
    return time.perf_counter() - start, sections[0]


def run(cfg) -> dict:
    import local_shading  # noqa: F401  (backend first)
    quality = "draft" if cfg.get("quick") else "standard"
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-transport-") as folder:
        cold, section = _build(quality, Path(folder))
        warm, _ = _build(quality, Path(folder))
    return {"quality": quality, "cold_s": cold, "warm_s": warm, "values": section.values,
            "claims": [c.as_dict() for c in section.claims]}


def markdown(result, cfg):
    q, v = result["quality"], result["values"]
    rows = []
    if q == "standard":
        ok = result["cold_s"] <= TARGET_S
        rows.append(f"| report's transport section, standard, cold cache | ≤ {TARGET_S:.0f} s | {result['cold_s']:.1f} s | "
                    f"{'met' if ok else '**missed**'} |")
    lines = ["### The transport section (compare/lecture/transport.py)", "",
             f"Built at quality {q}: cold cache {result['cold_s']:.1f} s, warm {result['warm_s']:.1f} s; "
             f"budget {v['budget_seconds']:g} s per image, max_depth {v['max_depth']}.", "",
             "| scene | reference | method | spp | seconds | relMSE |", "|---|---|---|---|---|---|"]
    for scene, entry in v["scenes"].items():
        ref = entry["reference"]
        for method, e in entry["equal_time"].items():
            lines.append(f"| {scene} | {ref['method']} {ref['spp']} spp (noise {ref['relmse_noise']:.2g}) | {method} | "
                         f"{e['spp']} | {e['seconds']:.3f} | {e['relmse']:.4g} |")
        seconds = [e["seconds"] for e in entry["equal_time"].values()]
        lines.append(f"| {scene} | | longest / shortest time | | {max(seconds) / min(seconds):.2f} | |")
    lines += ["", "The section's sentences, as measured in this run:", ""]
    lines += [f"- {c['sentence']}" for c in result["claims"]]
    return rows, lines
