"""A sweep killed with SIGKILL midway and re-run: only what is missing is rendered, the table is exact."""

import json
import signal
import subprocess
import sys
import time

from conftest import ROOT

from compare.engine.store import Store
from compare.sweep.results import read_table

ARGS = ["sweep", "cornell-box", "--param", "wall_albedo=0.3:0.9:4", "--param", "box_exponent=10,100",
        "--set", "box_specular=0.2", "--methods", "local,depth:3", "--metrics", "relmse,missing_energy",
        "--res", "24", "--spp", "4", "--ref-spp", "32", "-q"]


def lightgap(*args, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "compare", *map(str, args)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def rows_without_time(path):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in read_table(path)]


def test_sigkill_midway_then_rerun_equals_an_uninterrupted_run(tmp_path):
    whole = lightgap(*ARGS, "--out", tmp_path / "whole", "--cache", tmp_path / "cache-whole")
    assert whole.wait(timeout=600) == 0, whole.stderr.read()

    out, cache = tmp_path / "killed", tmp_path / "cache-killed"
    victim = lightgap(*ARGS, "--out", out, "--cache", cache)
    results = out / "results.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and victim.poll() is None:
        if results.exists() and len(results.read_text().splitlines()) > 1:   # the first task is in
            break
        time.sleep(0.005)
    victim.send_signal(signal.SIGKILL)
    victim.wait(timeout=60)
    assert victim.returncode == -signal.SIGKILL, "the sweep finished before it could be killed"
    done = {(r["point"], r["repeat"]) for r in read_table(results)}
    assert 1 <= len(done) < 8, done
    stored = Store(cache)                                   # a row in the table has its render in the store
    assert all(stored.get(r["render_key"]) for r in read_table(results) if len(r["render_key"] or "") == 64)
    info = json.loads((out / "sweep.json").read_text())
    assert info["status"] == "running"                      # what a SIGKILL leaves behind

    again = lightgap(*ARGS, "--out", out, "--cache", cache)
    assert again.wait(timeout=600) == 0, again.stderr.read()
    info = json.loads((out / "sweep.json").read_text())
    assert info["status"] == "complete"
    assert info["done_before"] >= len(done) and len(info["tasks_run"]) == 8 - info["done_before"]
    table = rows_without_time(results)
    assert table == rows_without_time(tmp_path / "whole" / "results.csv")
    keys = [(r["point"], r["repeat"], r["method"], r["metric"]) for r in table]
    assert len(keys) == len(set(keys)) == 8 * 2 * 2
