"""Sweeps as a researcher runs them (issue 16): in place, cached, flat in memory, on a Dask cluster.

1. *Material sweep*: ``lightgap sweep``'s machinery (plan, in-place traverse updates, store
   lookups and writes, metrics, CSV rows) over 20 values of the boxes' exponent (local against
   the path-traced reference), against the *baseline*: the same renders — per value the two
   reference halves (``path`` at ref_spp / 2 = spp, the sweep's seeds) and ``local`` at spp —
   done bare with ``mi.render`` on one warm scene, no parameter change, nothing stored.
   Target ≤ 1.1, and 0 kernels new to the process after the warm-up (the sweeps reuse the
   process's loaded scene: :func:`compare.engine.live_scene.process_worker`). A third arm, the same
   renders through ``render_loaded`` + ``Store.put``, splits the overhead per task into the
   store writes (the sweep must cache every render) and the rest. The arms run in turn, every other round in reverse
   order; the ratio is the median over rounds of sweep / baseline, and the fastest sweep over
   the fastest baseline is stated beside it (a shared machine only ever adds time). Measured at
   the bench's size and, in quick mode, also at 128x128, 16 spp, where a render is no longer a
   few milliseconds.
2. *Re-run of a finished sweep*: the same command again, wall time of the whole ``lightgap``
   process (start-up and imports included) and of :func:`compare.sweep.run` alone. Target ≤ 2 s.
3. *Memory over rebuilds*: a structural sweep (the camera's fov: every task rebuilds the scene)
   of 200 tasks at 16x16, 1 spp on ``--executor process`` (workers recycled after
   ``MAX_REBUILDS`` rebuild jobs): the largest worker RSS over tasks 181-200 against tasks 1-20.
   Target within 10 %. Beside it, the first 60 of those values in one process without recycling.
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

from harness import load_average, summary, timed  # noqa: E402

COUNT = 20
RSS_TASKS = (20, 200)           # RSS after this many rebuild tasks, and after this many
RESEARCH_SIZE = (128, 16)       # quick mode's second material-sweep size: resolution, spp


def _spec(cfg, grid, methods=("local",), res=None, spp=None, ref_spp=None):
    from compare import sweep
    res = res or cfg["res"]
    spp = spp or cfg["spp"]
    return sweep.spec_from({"scene": "cornell-box", "params": {"resolution": res, "box_specular": 0.1},
                            "grid": grid, "methods": list(methods), "metrics": ["relmse", "missing_energy"],
                            "spp": spp, "ref_spp": ref_spp or 2 * spp})


def _exponents(offset=0.0):
    return [round(10.0 + 7.0 * i + offset, 6) for i in range(COUNT)]


def _ratios(a, b):
    r = [x / y for x, y in zip(a, b)]
    return {"ratio": statistics.median(r), "ratio_min": min(r), "ratio_max": max(r)}


def bench_material(cfg, folder: Path, res: int, spp: int) -> dict:
    import drjit as dr
    import mitsuba as mi
    import mitsuba_scenes
    from compare.engine import methods
    from compare import sweep
    from compare.engine.reference import reference_seeds
    from compare.engine.render import SceneSpec, render_loaded
    from compare.engine.store import Store, render_key
    sized = {**cfg, "res": res, "spp": spp}
    renders = [("path", spp, seed) for seed in reference_seeds(0)] + [("local", spp, 0)]   # the sweep's, per value
    runs = []

    def candidate(count=COUNT):
        index = len(runs)
        out = sweep.run(_spec(sized, {"box_exponent": _exponents(0.001 * index)[:count]}),
                        folder / f"m{res}-{index}", store=folder / f"m{res}-{index}-cache", plots=False)
        runs.append(out.info)

    params = {"resolution": res, "box_specular": 0.1}
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", **params))   # as the sweep loads it
    integrators = {m: mi.load_dict(methods.parse(m).integrator()) for m in ("path", "local")}

    def bare(count=COUNT):
        for _ in range(count):
            for method, n, seed in renders:
                np.array(mi.render(scene, integrator=integrators[method], spp=n, seed=seed))
        dr.sync_thread()

    stores, inside = [], []                       # inside: per stored round, the renders' own seconds

    def stored(count=COUNT):                      # what the sweep must do per value: render and cache
        store = Store(folder / f"b{res}-{len(stores)}")
        stores.append(store)
        inside.append(0.0)
        for i in range(count):
            spec = SceneSpec.of("cornell-box", **params, box_exponent=10.0 + i)    # a key per value
            for method, n, seed in renders:
                result = render_loaded(scene, spec, method, n, seed)
                inside[-1] += result.seconds      # mi.render to the pixels in numpy, as bare times it
                store.put(render_key(spec, method, n, seed), result)

    arms = (("sweep", candidate), ("bare", bare), ("stored", stored))
    for _, fn in arms:                            # warm-up (kernels, loaded scenes, imports): two values each
        fn(2)
    times = {"sweep": [], "bare": [], "stored": []}
    for i in range(cfg["pairs_sweep"]):           # every other round in reverse: a drifting load hits all arms
        for name, fn in (arms if i % 2 == 0 else arms[::-1]):
            times[name].append(timed(fn))
    timed_runs = runs[1:]
    per_task = {name: [t / COUNT for t in values] for name, values in times.items()}
    overhead = [s - b for s, b in zip(per_task["sweep"], per_task["bare"])]
    store_part = [s - b for s, b in zip(per_task["stored"], per_task["bare"])]
    return {"res": res, "spp": spp, "candidate": summary(times["sweep"]), "baseline": summary(times["bare"]),
            "stored": summary(times["stored"]), **_ratios(times["sweep"], times["bare"]),
            "ratio_of_minima": min(times["sweep"]) / min(times["bare"]),
            "vs_stored": _ratios(times["sweep"], times["stored"]),
            "render_s_per_task": statistics.median(per_task["bare"]),
            "overhead_s_per_task": statistics.median(overhead),
            "store_s_per_task": statistics.median(store_part),
            "stored_render_s_per_task": statistics.median(inside[-cfg["pairs_sweep"]:]) / COUNT,
            "new_kernels_after_warmup": sum(t["kernels"] for info in timed_runs for t in info["tasks_run"]),
            "compiled_after_warmup": sum(t.get("compiled", 0) for info in timed_runs for t in info["tasks_run"]),
            "first_sweep_kernels": sum(t["kernels"] for t in runs[0]["tasks_run"]),
            "rebuilds": [i["rebuilds"] for i in timed_runs], "pairs": cfg["pairs_sweep"]}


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


def _rss_windows(info, first: int) -> dict:
    """Largest RSS over the first ``first`` finished tasks and over the last ``first``."""
    order = info["tasks_run"]                    # in completion order
    early, late = [t["rss"] for t in order[:first]], [t["rss"] for t in order[-first:]]
    return {"rss_first_mb": max(early) / 2 ** 20, "rss_last_mb": max(late) / 2 ** 20,
            "ratio": max(late) / max(early), "rebuilds": info["rebuilds"], "tasks": len(order),
            "workers_seen": len({t["pid"] for t in order}), "wall_s": info["wall_seconds"]}


def bench_rss(cfg, folder: Path) -> dict:
    from compare import sweep
    from compare.engine import live_scene as sweep_worker
    from compare.sweep.runner import MAX_REBUILDS
    first, total = cfg.get("rss_tasks", RSS_TASKS)
    # fov: every value rebuilds the scene (structural), and the kernels repeat after a few loads, so this
    # measures scene loading; light_size also rebuilds, but bakes the light's size into its kernels:
    # 2 compiled per value, ~1 s each on 2 shared cores (the full-size module did not finish in 1000 s)
    spec = _spec(cfg, {"fov": f"20:80:{total}"}, res=16, spp=1, ref_spp=2)
    pool = sweep.run(spec, folder / "rss-process", "process", workers=2, store=folder / "rss-cache-p", plots=False)
    # beside it, one process without recycling over the first 3 x 20 of those values
    sweep_worker.release()                        # the in-process run starts from no loaded scene
    values = [float(v) for v in np.linspace(20.0, 80.0, total)[:3 * first]]
    single = sweep.run(_spec(cfg, {"fov": values}, res=16, spp=1, ref_spp=2), folder / "rss-inprocess",
                       store=folder / "rss-cache-i", plots=False)
    sweep_worker.release()
    return {"first": first, "total": total, "inprocess_total": len(values), "max_rebuilds": MAX_REBUILDS,
            "process": _rss_windows(pool.info, first), "inprocess": _rss_windows(single.info, first)}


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
    out.update({"res": cfg["res"], "spp": cfg["spp"], "dask": summary(walls["dask"]), "inprocess": summary(walls["inprocess"]),
                "ratio": statistics.median(ratios), "tasks": COUNT,
                "per_task_dask_s": statistics.median(walls["dask"]) / COUNT,
                "per_task_inprocess_s": statistics.median(walls["inprocess"]) / COUNT,
                "cached_per_task_dask_s": cached["dask"], "cached_per_task_inprocess_s": cached["inprocess"],
                "throughput_per_worker": COUNT / statistics.median(walls["dask"]) / 2})
    return out


def run(cfg) -> dict:
    cfg = {**cfg, "pairs_sweep": 3 if cfg.get("quick") else 4}
    sizes = [(cfg["res"], cfg["spp"])] + ([RESEARCH_SIZE] if cfg.get("quick") else [])
    out, took = {}, {}
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-sweep-") as folder:
        folder = Path(folder)
        for name, fn in (("material", lambda: [bench_material(cfg, folder, r, n) for r, n in sizes]),
                         ("rerun", lambda: bench_rerun(cfg, folder)), ("rss", lambda: bench_rss(cfg, folder)),
                         ("dask", lambda: bench_dask(cfg, folder))):
            start = time.perf_counter()
            out[name] = fn()
            took[name] = time.perf_counter() - start
            print(f"bench_sweep_research: {name} {took[name]:.1f} s", file=sys.stderr, flush=True)
    out["seconds"] = took
    out["load_average"] = load_average()
    return out




def _verdict(ok: bool) -> str:
    return "met" if ok else "**missed**"


def markdown(result, cfg):
    materials, r, rss, d = result["material"], result["rerun"], result["rss"], result["dask"]
    p, i = rss["process"], rss["inprocess"]
    rows = []
    for m in materials:
        rows.append(f"| sweep of {COUNT} exponents vs {COUNT} warm bare renders of the same images "
                    f"({m['res']}², {m['spp']} spp; local + 2 reference halves) | ≤ 1.1 | {m['ratio']:.3f} | "
                    f"{_verdict(m['ratio'] <= 1.1)} |")
    new = sum(m["new_kernels_after_warmup"] for m in materials)
    rows += [
        f"| kernels new to the process during those sweeps (after the warm-up) | 0 | {new} | {_verdict(new == 0)} |",
        f"| re-run of a finished {COUNT}-task sweep, `lightgap sweep` wall | ≤ 2 s | {r['cli_wall']['median']:.2f} s | "
        f"{_verdict(r['cli_wall']['median'] <= 2.0)} |",
        f"| worker RSS after {rss['total']} rebuild tasks / after {rss['first']} (process, recycled) | ≤ 1.10 | "
        f"{p['ratio']:.3f} | {_verdict(p['ratio'] <= 1.10)} |",
        f"| Dask LocalCluster(2) / inprocess, {COUNT}-task material sweep | (measured) | {d['ratio']:.2f} | — |",
    ]
    details = ["### Sweeps as a researcher runs them (bench_sweep_research)", "",
               f"Load average at the end of this module: {result.get('load_average', '?')}; module time "
               + ", ".join(f"{k} {v:.0f} s" for k, v in result.get("seconds", {}).items()) + ".", ""]
    for m in materials:
        details.append(
            f"- material sweep {m['res']}x{m['res']}, local at {m['spp']} spp, reference 2 x {m['spp']} spp, "
            f"metrics relmse + missing_energy, {m['pairs']} rounds after a warm-up: sweep "
            f"{m['candidate']['median']:.3f} s [{m['candidate']['min']:.3f}, {m['candidate']['max']:.3f}]; "
            f"baseline (the same {3 * COUNT} renders bare on one warm scene, same seeds, no parameter change, "
            f"nothing stored) {m['baseline']['median']:.3f} s; ratio {m['ratio']:.3f} [{m['ratio_min']:.3f}, "
            f"{m['ratio_max']:.3f}]" + (f", fastest sweep / fastest baseline {m['ratio_of_minima']:.3f}" if "ratio_of_minima" in m else "")
            + f". Per task: renders {m['render_s_per_task'] * 1e3:.1f} ms, sweep overhead "
            f"{m['overhead_s_per_task'] * 1e3:.1f} ms, of which {m['store_s_per_task'] * 1e3:.1f} ms is "
            f"rendering through `render_loaded` (its checks) and writing the 3 renders to the store"
            + (f"; that arm's renders alone, `mi.render` to numpy, {m['stored_render_s_per_task'] * 1e3:.1f} ms"
               if "stored_render_s_per_task" in m else "") + " (that arm "
            f"timed alone: the sweep / it = {m['vs_stored']['ratio']:.3f}). Kernels new to the process: "
            f"{m['first_sweep_kernels']} in the "
            f"warm-up sweep, {m['new_kernels_after_warmup']} after ({m['compiled_after_warmup']} compiled); "
            f"scene loads per timed sweep {m['rebuilds']}")
    details += [
        "- why 0 new kernels needs the process's worker: the first sweep in a process meets its kernels once "
        "(path's and local's, from drjit's disk cache or compiled); a *second copy* of the scene loaded while "
        "the first is alive gets other plugin instance numbers, and drjit lays out the kernels' dispatch to "
        "BSDFs, emitters and shapes by those numbers, so its kernels differ (in call-data offsets only) and "
        "are new again. Each sweep's fresh worker did that (the earlier 4 new kernels: 2 per timed sweep); "
        "the in-process executor now keeps one worker per process, whose loaded scene the next sweep reuses.",
        f"- re-run of the finished sweep: `lightgap sweep` {r['cli_wall']['median']:.2f} s wall "
        f"[{r['cli_wall']['min']:.2f}, {r['cli_wall']['max']:.2f}], of which Python start-up and `import compare` "
        f"{r['python_and_imports_s']:.2f} s; `sweep.run` alone {r['in_process_s']:.3f} s; tasks rendered {r['tasks_run']}",
        f"- memory over {rss['total']} rebuild tasks (fov: a scene load per task; 16x16, 1 spp): process executor, workers recycled "
        f"after {rss['max_rebuilds']} rebuild jobs ({p['workers_seen']} worker processes used): largest worker RSS "
        f"{p['rss_first_mb']:.0f} MB over the first {rss['first']} tasks, {p['rss_last_mb']:.0f} MB over the last "
        f"{rss['first']} ({p['ratio']:.3f}x), {p['wall_s']:.1f} s; one process without recycling, over the "
        f"first {rss.get('inprocess_total', rss['total'])} values: "
        f"{i['rss_first_mb']:.0f} MB -> {i['rss_last_mb']:.0f} MB ({i['ratio']:.3f}x), {i['wall_s']:.1f} s",
        f"- Dask LocalCluster(2 workers, 1 thread each) vs inprocess (drjit's own threads) on the material sweep "
        f"({d.get('res', cfg['res'])}², {d.get('spp', cfg['spp'])} spp): "
        f"{d['dask']['median']:.2f} s vs {d['inprocess']['median']:.2f} s (ratio {d['ratio']:.2f}); "
        f"{d['throughput_per_worker']:.2f} tasks/s per worker; per task {d['per_task_dask_s'] * 1e3:.0f} ms vs "
        f"{d['per_task_inprocess_s'] * 1e3:.0f} ms; with every render a store hit (the executor's own cost) "
        f"{d['cached_per_task_dask_s'] * 1e3:.0f} ms vs {d['cached_per_task_inprocess_s'] * 1e3:.0f} ms per task; "
        f"cluster start {d['cluster_start_s']:.1f} s (outside the clock)",
    ]
    return rows, details


if __name__ == "__main__":          # a small smoke run of this module alone (the bench's sizes: bench/run.py)
    import json
    quick = {"quick": True, "res": 48, "spp": 4, "pairs": 2, "rss_tasks": (5, 20)}
    result = run(quick)
    print(json.dumps(result, indent=1, default=str))
    print("\n".join(markdown(result, quick)[0] + [""] + markdown(result, quick)[1]))
