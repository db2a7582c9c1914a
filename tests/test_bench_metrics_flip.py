"""The FLIP benchmark's pairing (its structure, never its timings)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "bench"))

from bench_metrics_flip import alternating  # noqa: E402


def test_alternating_pairs_swap_which_side_runs_first():
    calls = []
    result = alternating(lambda: calls.append("ours"), lambda: calls.append("bare"), pairs=4, warmup=1)
    assert calls == ["ours", "bare"] + ["ours", "bare", "bare", "ours"] * 2
    assert result["pairs"] == 4
    assert result["ratio_min"] <= result["ratio"] <= result["ratio_max"]
    assert result["ratio_of_medians"] > 0
