"""A smoke test of the benchmark harness (its structure, never its timings)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "bench"))

from harness import interleaved  # noqa: E402


def test_interleaved_warms_up_then_alternates():
    calls = []
    result = interleaved(lambda: calls.append("A"), lambda: calls.append("B"), pairs=5, warmup=1)
    assert calls == ["A", "B"] + ["A", "B"] * 5            # warm-up of each, then A B A B ...
    assert result["pairs"] == 5
    assert result["ratio_min"] <= result["ratio"] <= result["ratio_max"]
    assert set(result["candidate"]) == {"min", "median", "max"}
