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


def _fake_sections(monkeypatch, calls, fail=None, kill=None):
    """bench/run.py with every section replaced by one that records its call (no rendering)."""
    import types
    import run
    names = list(run.BUILT_IN)

    def section(name):
        def fn(cfg):
            calls.append(name)
            if name == kill:
                raise KeyboardInterrupt            # the run is killed here
            if name == fail:
                raise RuntimeError("broken")
            return {"value": len(calls)}
        return fn

    for name in names:
        monkeypatch.setattr(run, f"bench_{name}", section(name))
    topic = types.SimpleNamespace(__name__="bench_fake", run=section("bench_fake"),
                                  markdown=lambda result, cfg: (["| fake | - | 1 | met |"], ["fake details"]))
    monkeypatch.setattr(run, "topic_modules", lambda: [topic])
    monkeypatch.setattr(run, "write_markdown", lambda results, cfg, path, topics: path.write_text(str(sorted(results))))
    return run


def test_the_bench_saves_each_section_as_it_finishes_and_resumes_after_a_kill(tmp_path, monkeypatch):
    import json
    import pytest
    calls = []
    run = _fake_sections(monkeypatch, calls, kill="tradeoff")
    args = ["--quick", "--out", str(tmp_path / "B.md"), "--record", str(tmp_path / "rec.json")]
    with pytest.raises(KeyboardInterrupt):
        run.main(args)
    saved = json.loads((tmp_path / "rec.json").read_text())
    assert sorted(saved["results"]) == ["bsdf", "ceiling", "local"] and saved["cfg"]["quick"] is True
    assert not (tmp_path / "B.md").exists()
    calls.clear()
    run = _fake_sections(monkeypatch, calls)
    assert run.main(args + ["--resume"]) == 0
    assert calls == ["tradeoff", "sweep", "metrics", "cli", "bench_fake"]     # only what was missing
    assert (tmp_path / "B.md").exists() and saved["results"]["bsdf"] == \
        json.loads((tmp_path / "rec.json").read_text())["results"]["bsdf"]   # kept, not re-measured


def test_a_failing_topic_module_is_recorded_and_the_others_still_run(tmp_path, monkeypatch):
    import json
    calls = []
    run = _fake_sections(monkeypatch, calls, fail="bench_fake")
    code = run.main(["--quick", "--out", str(tmp_path / "B.md"), "--record", str(tmp_path / "rec.json")])
    assert code == 1 and calls[-1] == "bench_fake" and len(calls) == 8
    assert json.loads((tmp_path / "rec.json").read_text())["results"]["bench_fake"] == {"error": "RuntimeError: broken"}
    assert (tmp_path / "B.md").exists()          # the built-ins' numbers are written; the module is marked
    calls.clear()
    run = _fake_sections(monkeypatch, calls)
    assert run.main(["--quick", "--out", str(tmp_path / "B.md"), "--record", str(tmp_path / "rec.json"),
                     "--only", "bench_fake"]) == 0 and calls == ["bench_fake"]
