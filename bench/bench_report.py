"""The report's build time: `lightgap report` with a cold cache, then again with the cache warm.

Targets from issue 12: ``--quality draft`` ≤ 90 s and ``standard`` (what ``make report`` runs)
≤ 5 min with a cold cache on 2 cores (the bootstrap's ~2 min of pip installs is measured
separately, by `make venv` on a fresh clone, and not repeated here); a second build reads every
render back from the cache. ``--quick`` builds the draft only.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"draft": 90.0, "standard": 300.0}
WARM_TARGET = 30.0


def _build(quality: str, folder: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "compare", "report", "--quality", quality, "-q",
                    "--cache", os.path.join(folder, "cache"), "--out", os.path.join(folder, quality)],
                   cwd=ROOT, check=True, capture_output=True, timeout=3600)
    return time.perf_counter() - start


def run(cfg) -> dict:
    out = {}
    for quality in ("draft",) if cfg["quick"] else ("draft", "standard"):
        with tempfile.TemporaryDirectory(prefix="lightgap-bench-report-") as folder:
            out[quality] = {"cold_s": _build(quality, folder), "warm_s": _build(quality, folder)}
    return out


def markdown(result, cfg):
    rows, details = [], ["### The report's build time", ""]
    for quality, r in result.items():
        target = TARGETS[quality]
        rows.append(f"| report --quality {quality}, cold cache | ≤ {target:.0f} s | {r['cold_s']:.1f} s | "
                    f"{'met' if r['cold_s'] <= target else '**missed**'} |")
        rows.append(f"| report --quality {quality}, second build (cache warm) | ≤ {WARM_TARGET:.0f} s | "
                    f"{r['warm_s']:.1f} s | {'met' if r['warm_s'] <= WARM_TARGET else '**missed**'} |")
        details.append(f"- {quality}: cold {r['cold_s']:.1f} s, warm {r['warm_s']:.1f} s (whole process, "
                       "every section and the teaching scenes)")
    return rows, details
