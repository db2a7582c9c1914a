"""Benchmark harness: candidate and baseline measured in one process, interleaved, after warm-up.

Each timed call must force its work to completion (``np.array(mi.render(...))``), so the
clock measures kernels running, not kernels being traced. The first call of each
(``warmup``) includes JIT compilation and is reported separately, never in the ratio.
Pairs run A B A B ...; the ratio is candidate / baseline per pair, reported as the median
with the min and max over pairs (a ratio below 1 means the candidate is faster).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def interleaved(candidate, baseline, pairs: int = 5, warmup: int = 1) -> dict:
    """Time ``candidate`` and ``baseline`` alternately; returns seconds and the ratio's statistics."""
    first_a = [timed(candidate) for _ in range(warmup)]
    first_b = [timed(baseline) for _ in range(warmup)]
    a, b = [], []
    for _ in range(pairs):
        a.append(timed(candidate))
        b.append(timed(baseline))
    ratios = [x / y for x, y in zip(a, b)]
    return {
        "candidate": summary(a), "baseline": summary(b),
        "warmup_candidate": sum(first_a), "warmup_baseline": sum(first_b),
        "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
        "pairs": pairs,
    }


def summary(values) -> dict:
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def repeat(fn, times: int = 5, warmup: int = 1) -> dict:
    for _ in range(warmup):
        fn()
    return summary([timed(fn) for _ in range(times)])


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages as one string ("?" where the system has none): stated beside
    every figure, since neighbours on a shared machine move wall times."""
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"
