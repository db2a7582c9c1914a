"""A reference in chunks on a Dask cluster (issue 29): LocalCluster(2) against inprocess, and the cost of a chunk.

1. *Ratio*: the reference of the Cornell box (``path``, ``ref_spp`` = 1024 at 256², two halves of 512 spp)
   in chunks of ``chunk_spp`` = 64 (16 chunks), through :func:`compare.engine.reference.reference` into an
   empty store, on ``inprocess`` and on a ``LocalCluster`` of 2 worker processes (1 thread each; drjit
   uses both cores in each), in turn, ``rounds`` times; the cluster is started and warmed (imports, scene,
   kernels on both workers) outside the clock. The images of the two arms are compared bit for bit. On 2
   cores the two workers share the cores one process had: expect ≈ 1.
2. *Overhead per chunk*: the same reference in chunks of 1 spp at 16² (64 chunks whose render is ~nothing)
   on both arms: wall / chunks is what a chunk costs beside its render — on inprocess the store write, the
   sum and the render call's fixed cost; on dask also submitting, scheduling, shipping the image back.
   Beside it, what the submitting machine does per 256² chunk (keep it in the store, add it to the mean):
   the one serial part, which bounds the throughput of any number of workers.
3. *On paper, 100 workers*: chunks/s = min(100 / (t_chunk + o_worker), 1 / t_submitter), with t_chunk one
   64-spp 256² chunk's render on one worker (measured here on 2 cores), o_worker the dask overhead per chunk
   and t_submitter the submitting machine's per-chunk work (both measured).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import local_shading  # noqa: E402,F401  (backend first)

from harness import load_average, summary  # noqa: E402

WORKERS = 100           # the cluster the throughput is estimated for
FULL = {"res": 256, "ref_spp": 1024, "chunk_spp": 64, "rounds": 2}     # the size
QUICK = {"res": 128, "ref_spp": 256, "chunk_spp": 16, "rounds": 2}     # `make bench QUICK=1`


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _reference(folder: Path, name: str, res: int, ref_spp: int, chunk_spp: int, executor):
    """Seconds of one reference into an empty store, and the reference."""
    from compare.engine.reference import reference
    from compare.engine.render import SceneSpec
    from compare.engine.store import Store
    store = Store(folder / name, executor=executor, chunk_spp=chunk_spp, progress=lambda total: _NoBar())
    spec = SceneSpec.of("cornell-box", resolution=res)
    start = time.perf_counter()
    ref = reference(store, spec, ref_spp, 0)
    return time.perf_counter() - start, ref


def _arms(folder: Path, tag: str, cfg: dict, res: int, ref_spp: int, chunk_spp: int, client) -> dict:
    """Both executors in turn, every other round in reverse order; walls, ratio, and whether the images agree."""
    from compare.engine.executor import Executor
    arms = {"inprocess": Executor("inprocess"), "dask": Executor("dask", client=client)}
    walls, images = {"inprocess": [], "dask": []}, {}
    for i in range(cfg["rounds"]):
        order = ("inprocess", "dask") if i % 2 == 0 else ("dask", "inprocess")
        for name in order:
            seconds, ref = _reference(folder, f"{tag}-{name}-{i}", res, ref_spp, chunk_spp, arms[name])
            walls[name].append(seconds)
            images.setdefault(name, ref.image)
    ratios = [d / s for d, s in zip(walls["dask"], walls["inprocess"])]
    return {"res": res, "ref_spp": ref_spp, "chunk_spp": chunk_spp, "chunks": ref_spp // chunk_spp,
            "inprocess": summary(walls["inprocess"]), "dask": summary(walls["dask"]),
            "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
            "bit_identical": bool(np.array_equal(images["inprocess"], images["dask"]))}


def _submitter_per_chunk(folder: Path, res: int, chunk_spp: int, count: int = 8) -> dict:
    """What the submitting machine does with one chunk (store write, mean), and a chunk's render here."""
    from compare.engine import chunked
    from compare.engine.render import SceneSpec, render
    from compare.engine.store import Store, render_key
    spec = SceneSpec.of("cornell-box", resolution=res)
    chunks = chunked.plan(chunk_spp * count, 0, chunk_spp)
    parts = [render(spec, "path", c.spp, c.seed) for c in chunks]
    store, mean = Store(folder / "submitter"), chunked.Mean(chunks)
    start = time.perf_counter()
    for chunk, part in zip(chunks, parts):
        store.keep(render_key(spec, "path", chunk.spp, chunk.seed), part)
        mean.add(chunk.index, part)
    mean.result()
    return {"submitter_s": (time.perf_counter() - start) / count,
            "chunk_render_s": statistics.median(p.seconds for p in parts[1:])}


def run(cfg) -> dict:
    from distributed import Client, LocalCluster
    cfg = {**(QUICK if cfg.get("quick") else FULL), **cfg.get("chunked", {})}
    out = {"load_before": load_average()}
    with tempfile.TemporaryDirectory(prefix="lightgap-bench-chunked-") as folder:
        folder = Path(folder)
        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            out["cluster_start_s"] = time.perf_counter() - start
            for res in (16, cfg["res"]):                            # warm: imports, scene, kernels everywhere
                _arms(folder, f"warm{res}", {**cfg, "rounds": 1}, res, 8, 2, client)
            _say(f"warm after {time.perf_counter() - start:.0f} s")
            out["reference"] = _arms(folder, "ref", cfg, cfg["res"], cfg["ref_spp"], cfg["chunk_spp"], client)
            _say(f"reference arms after {time.perf_counter() - start:.0f} s: {out['reference']}")
            out["tiny"] = _arms(folder, "tiny", {**cfg, "rounds": 3}, 16, 128, 1, client)
            _say(f"tiny chunks after {time.perf_counter() - start:.0f} s")
        out.update(_submitter_per_chunk(folder, cfg["res"], cfg["chunk_spp"]))
    tiny = out["tiny"]
    out["overhead_inprocess_s"] = tiny["inprocess"]["median"] / tiny["chunks"]
    out["overhead_dask_s"] = tiny["dask"]["median"] / tiny["chunks"] * 2       # 2 workers: each chunk's own time
    per_worker = WORKERS / (out["chunk_render_s"] + out["overhead_dask_s"])
    out["throughput_100"] = min(per_worker, 1.0 / out["submitter_s"])
    out["throughput_100_workers_only"] = per_worker
    out["load_after"] = load_average()
    out["cfg"] = {k: cfg[k] for k in ("res", "ref_spp", "chunk_spp", "rounds")}
    return out


def _say(message: str) -> None:
    print(f"bench_chunked: {message} (load {load_average()})", file=sys.stderr, flush=True)




def markdown(result, cfg):
    r = result["reference"]
    rows = [f"| reference in chunks, LocalCluster(2) / inprocess, {r['ref_spp']} spp at {r['res']}², "
            f"{r['chunks']} chunks of {r['chunk_spp']} (bench_chunked) | ≈ 1 on 2 cores | {r['ratio']:.2f} "
            f"[{r['ratio_min']:.2f}, {r['ratio_max']:.2f}] | — |"]
    details = ["### References in chunks on a cluster (bench_chunked)", "",
               f"Load average {result['load_before']} before, {result['load_after']} after.", "",
               f"- {r['ref_spp']}-spp reference at {r['res']}², chunks of {r['chunk_spp']}: inprocess "
               f"{r['inprocess']['median']:.2f} s, LocalCluster(2) {r['dask']['median']:.2f} s, ratio {r['ratio']:.2f} "
               f"[{r['ratio_min']:.2f}, {r['ratio_max']:.2f}]; images bit-identical: {r['bit_identical']}",
               f"- overhead per chunk (1-spp chunks at 16²): inprocess {result['overhead_inprocess_s'] * 1e3:.1f} ms, "
               f"dask {result['overhead_dask_s'] * 1e3:.1f} ms of a worker; the submitting machine per {r['res']}² "
               f"chunk {result['submitter_s'] * 1e3:.1f} ms (store write + mean)",
               f"- on paper, {WORKERS} workers, {r['chunk_spp']}-spp chunks at {r['res']}² (one renders in "
               f"{result['chunk_render_s']:.2f} s here): {result['throughput_100']:.0f} chunks/s "
               f"(workers alone {result['throughput_100_workers_only']:.0f}, submitter bound "
               f"{1 / result['submitter_s']:.0f})"]
    return rows, details


if __name__ == "__main__":          # this module alone, at the size (--quick: QUICK's; bench/run.py: all)
    import json
    result = run({"quick": "--quick" in sys.argv})
    print(json.dumps(result, indent=1, default=str))
    rows, details = markdown(result, {})
    print("\n".join(rows + [""] + details))
