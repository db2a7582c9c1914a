"""Sweeps as a researcher runs them (issue 16): in place, cached, flat in memory, on a Dask cluster.

1. *Material sweep*: ``lightgap sweep``'s machinery (plan, in-place traverse updates, store
   writes, metrics, CSV rows) over 20 values of the boxes' exponent, against the same renders
   done bare on one warm scene (2 reference halves + the method per value, no parameter
   change). Target ≤ 1.1, and 0 kernels new to the process after the warm-up.
2. *Re-run of a finished sweep*: the same command again, wall time of the whole ``lightgap``
   process (start-up and imports included) and of :func:`compare.sweep.run` alone. Target ≤ 2 s.
3. *Memory over rebuilds*: a structural sweep (the light's size: every task rebuilds the scene)
   on ``--executor process`` (workers recycled after ``MAX_REBUILDS`` rebuild jobs): the largest
   worker RSS over tasks 1-20 against tasks 181-200. Target within 10 %. The same sweep in one
   process without recycling is measured beside it, to show what recycling saves.
4. *Dask*: ``LocalCluster(2)`` against ``inprocess`` on the material sweep (cluster started and
   warmed outside the clock), and the time per task when every render is a store hit — the
   executor's own overhead per task.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import local_shading  # noqa: E402,F401  (backend first)

from harness import interleaved, summary  # noqa: E402

COUNT = 20


def _spec(cfg, grid, methods=("local",), res=None, spp=None, ref_spp=None):
    from compare import sweep
    res = res or cfg["res"]
    spp = spp or cfg["spp"]
    return sweep.spec_from({"scene": "cornell-box", "params": {"resolution": res, "box_specular": 0.1},
                            "grid": grid, "methods": list(methods), "metrics": ["relmse", "missing_energy"],
                            "spp": spp, "ref_spp": ref_spp or 2 * spp})


def _exponents(offset=0.0):
    return [round(10.0 + 7.0 * i + offset, 6) for i in range(COUNT)]


def bench_material(cfg, folder: Path) -> dict:
    import drjit as dr
    import mitsuba as mi
    import mitsuba_scenes
    from compare import sweep
    from compare.reference import reference_seeds
    spp = cfg["spp"]
    half = spp                                    # ref_spp = 2 spp: two halves of spp each
    runs = []

    def candidate():
        index = len(runs)
        out = sweep.run(_spec(cfg, {"box_exponent": _exponents(0.001 * index)}), folder / f"m{index}",
                        store=folder / f"m{index}-cache", plots=False)
        runs.append(out.info)

    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=cfg["res"], box_specular=0.1))
    path, local = mi.load_dict({"type": "path", "max_depth": -1}), mi.load_dict({"type": "local"})

    def baseline():
        for i in range(COUNT):
            for seed in reference_seeds(0):
                np.array(mi.render(scene, integrator=path, spp=half, seed=seed))
            np.array(mi.render(scene, integrator=local, spp=spp, seed=0))
        dr.sync_thread()

    timing = interleaved(candidate, baseline, pairs=cfg["pairs_sweep"], warmup=1)
    timed = runs[1:]                              # the first was the warm-up
    new_kernels = [t["kernels"] for info in timed for t in info["tasks_run"]]
    return {**timing, "new_kernels_after_warmup": sum(new_kernels), "rebuilds": [i["rebuilds"] for i in timed]}


def bench_rerun(cfg, folder: Path) -> dict:
    from compare import sweep
    args = ["sweep", "cornell-box", "--set", "box_specular=0.1", "--param", f"box_exponent=10:200:{COUNT}",
            "--methods", "local", "--metrics", "relmse,missing_energy", "--res", str(cfg["res"]), "--spp",
            str(cfg["spp"]), "--ref-spp", str(2 * cfg["spp"]), "--out", str(folder / "rerun"), "--cache",
            str(folder / "rerun-cache"), "-q"]
    first = subprocess.run([sys.executable, "-m", "compare", *args], cwd=ROOT, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        again = subprocess.run([sys.executable, "-m", "compare", *args], cwd=ROOT, capture_output=True, text=True)
        walls.append(time.perf_counter() - start)
        assert again.returncode == 0, again.stderr
    start = time.perf_counter()
    spec = sweep.spec_from({"scene": "cornell-box", "params": {"resolution": cfg["res"], "box_specular": 0.1},
                            "grid": {"box_exponent": f"10:200:{COUNT}"}, "methods": ["local"],
                            "metrics": ["relmse", "missing_energy"], "spp": cfg["spp"], "ref_spp": 2 * cfg["spp"]})
    outcome = sweep.run(spec, folder / "rerun", store=folder / "rerun-cache")
    in_process = time.perf_counter() - start
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import compare"], cwd=ROOT, check=True)
    imports = time.perf_counter() - start
    return {"cli_wall": summary(walls), "in_process_s": in_process, "python_and_imports_s": imports,
            "tasks_run": len(outcome.info["tasks_run"])}


def _rss_windows(info, first: int, last: int) -> dict:
    order = info["tasks_run"]                    # in completion order
    early = [t["rss"] for t in order[:first]]
    late = [t["rss"] for t in order[-(last - first if last > first else first):]]
    return {"rss_first_mb": max(early) / 2 ** 20, "rss_last_mb": max(late) / 2 ** 20,
            "ratio": max(late) / max(early), "rebuilds": info["rebuilds"], "tasks": len(order),
            "workers_seen": len({t["pid"] for t in order}), "wall_s": info["wall_seconds"]}


def bench_rss(cfg, folder: Path) -> dict:
    from compare import sweep
    from compare.sweep_run import MAX_REBUILDS
    first, total = (5, 40) if cfg["quick"] else (20, 200)
    grid = {"light_size": f"0.05:3.5:{total}"}
    spec = _spec(cfg, grid, res=16, spp=1, ref_spp=2)
    pool = sweep.run(spec, folder / "rss-process", "process", workers=2, store=folder / "rss-cache-p", plots=False)
    single = sweep.run(spec, folder / "rss-inprocess", store=folder / "rss-cache-i", plots=False)
    return {"first": first, "total": total, "max_rebuilds": MAX_REBUILDS,
            "process": _rss_windows(pool.info, first, total), "inprocess": _rss_windows(single.info, first, total)}


def bench_dask(cfg, folder: Path) -> dict:
    from distributed import Client, LocalCluster
    from compare import sweep
    spec = _spec(cfg, {"box_exponent": _exponents()})
    out = {}
    start = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        out["cluster_start_s"] = time.perf_counter() - start
        sweep.run(_spec(cfg, {"box_exponent": [3.0, 4.0]}), folder / "dask-warm", "dask", store=folder / "dw",
                  client=client, plots=False)                        # imports and kernels on both workers
        sweep.run(_spec(cfg, {"box_exponent": [3.0, 4.0]}), folder / "in-warm", store=folder / "iw", plots=False)
        walls = {"dask": [], "inprocess": []}
        for i in range(cfg["pairs_sweep"]):
            for name in ("dask", "inprocess"):
                start = time.perf_counter()
                sweep.run(spec, folder / f"{name}{i}", "dask" if name == "dask" else "inprocess",
                          store=folder / f"{name}{i}-cache", client=client if name == "dask" else None,
                          plots=False)
                walls[name].append(time.perf_counter() - start)
        cached = {}
        for name in ("dask", "inprocess"):     # every render a store hit: what the executor itself costs
            start = time.perf_counter()
            sweep.run(spec, folder / f"{name}-cached", "dask" if name == "dask" else "inprocess",
                      store=folder / f"{name}0-cache", client=client if name == "dask" else None, plots=False)
            cached[name] = (time.perf_counter() - start) / COUNT
    ratios = [d / i for d, i in zip(walls["dask"], walls["inprocess"])]
    out.update({"dask": summary(walls["dask"]), "inprocess": summary(walls["inprocess"]),
                "ratio": statistics.median(ratios), "tasks": COUNT,
                "per_task_dask_s": statistics.median(walls["dask"]) / COUNT,
                "per_task_inprocess_s": statistics.median(walls["inprocess"]) / COUNT,
                "cached_per_task_dask_s": cached["dask"], "cached_per_task_inprocess_s": cached["inprocess"],
                "throughput_per_worker": COUNT / statistics.median(walls["dask"]) / 2})
    return out


def run(cfg) -> dict:
    cfg = {**cfg, "pairs_sweep": 2 if cfg.get("quick") else 3}
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-sweep-") as folder:
        folder = Path(folder)
        return {"material": bench_material(cfg, folder), "rerun": bench_rerun(cfg, folder),
                "rss": bench_rss(cfg, folder), "dask": bench_dask(cfg, folder)}


def _verdict(ok: bool) -> str:
    return "met" if ok else "**missed**"


def markdown(result, cfg):
    m, r, rss, d = result["material"], result["rerun"], result["rss"], result["dask"]
    p = rss["process"]
    rows = [
        f"| sweep of {COUNT} exponents vs {COUNT} warm renders (local + reference halves) | ≤ 1.1 | "
        f"{m['ratio']:.3f} | {_verdict(m['ratio'] <= 1.1)} |",
        f"| kernels new to the process during those sweeps (after the warm-up) | 0 | {m['new_kernels_after_warmup']} | "
        f"{_verdict(m['new_kernels_after_warmup'] == 0)} |",
        f"| re-run of a finished {COUNT}-task sweep, `lightgap sweep` wall | ≤ 2 s | {r['cli_wall']['median']:.2f} s | "
        f"{_verdict(r['cli_wall']['median'] <= 2.0)} |",
        f"| worker RSS after {rss['total']} rebuild tasks / after {rss['first']} (process, recycled) | ≤ 1.10 | "
        f"{p['ratio']:.3f} | {_verdict(p['ratio'] <= 1.10)} |",
        f"| Dask LocalCluster(2) / inprocess, {COUNT}-task material sweep | (measured) | {d['ratio']:.2f} | — |",
    ]
    i = rss["inprocess"]
    details = [
        "### Sweeps as a researcher runs them (bench_sweep_research)", "",
        f"- material sweep ({cfg['res']}x{cfg['res']}, local at {cfg['spp']} spp, reference 2 x {cfg['spp']} spp, "
        f"metrics relmse + missing_energy): sweep {m['candidate']['median']:.3f} s [{m['candidate']['min']:.3f}, "
        f"{m['candidate']['max']:.3f}] vs bare renders {m['baseline']['median']:.3f} s; ratio {m['ratio']:.3f} "
        f"[{m['ratio_min']:.3f}, {m['ratio_max']:.3f}]; scene loads per sweep {m['rebuilds']}",
        f"- re-run of the finished sweep: `lightgap sweep` {r['cli_wall']['median']:.2f} s wall "
        f"[{r['cli_wall']['min']:.2f}, {r['cli_wall']['max']:.2f}], of which Python start-up and `import compare` "
        f"{r['python_and_imports_s']:.2f} s; `sweep.run` alone {r['in_process_s']:.3f} s; tasks rendered {r['tasks_run']}",
        f"- memory over {rss['total']} rebuild tasks (light_size, 16x16): process executor, workers recycled after "
        f"{rss['max_rebuilds']} rebuild jobs ({p['workers_seen']} worker processes used): largest worker RSS "
        f"{p['rss_first_mb']:.0f} MB over the first {rss['first']} tasks, {p['rss_last_mb']:.0f} MB over the last "
        f"({p['ratio']:.3f}x), {p['wall_s']:.1f} s; one process without recycling: {i['rss_first_mb']:.0f} MB -> "
        f"{i['rss_last_mb']:.0f} MB ({i['ratio']:.3f}x), {i['wall_s']:.1f} s",
        f"- Dask LocalCluster(2 workers, 1 thread each) vs inprocess (drjit's own threads) on the material sweep: "
        f"{d['dask']['median']:.2f} s vs {d['inprocess']['median']:.2f} s (ratio {d['ratio']:.2f}); "
        f"{d['throughput_per_worker']:.2f} tasks/s per worker; per task {d['per_task_dask_s'] * 1e3:.0f} ms vs "
        f"{d['per_task_inprocess_s'] * 1e3:.0f} ms; with every render a store hit (the executor's own cost) "
        f"{d['cached_per_task_dask_s'] * 1e3:.0f} ms vs {d['cached_per_task_inprocess_s'] * 1e3:.0f} ms per task; "
        f"cluster start {d['cluster_start_s']:.1f} s (outside the clock)",
    ]
    return rows, details


if __name__ == "__main__":          # a small run of this module alone
    import json
    quick = {"quick": True, "res": 48, "spp": 4, "pairs": 2}
    result = run(quick)
    print(json.dumps(result, indent=1, default=str))
    print("\n".join(markdown(result, quick)[0] + [""] + markdown(result, quick)[1]))
