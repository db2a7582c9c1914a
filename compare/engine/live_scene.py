"""One sweep worker: renders and measures tasks, keeping one loaded scene and changing it in place.

A :class:`Worker` lives in whatever process runs tasks (the sweep's own for ``inprocess``, a
pool process, a Dask worker): one per process (:func:`process_worker`), so a second sweep in
the same process (a notebook, the benchmarks) finds its scene already loaded. It holds the
scene of the structure it met last; a task of the same structure only sets its values through
``mi.traverse`` (no recompilation), a task of another structure rebuilds (``mi.load_dict``).
Loading a second copy of a scene while the first is alive would also cost new kernels: drjit
numbers every plugin instance, and the kernels' dispatch to BSDFs, emitters and shapes is laid
out by those numbers, so the copy's kernels differ (by offsets only) and are compiled again or
read from drjit's disk cache. Every render goes through the render store,
keyed by the task's full parameter set, so a render done once — by a sweep, by ``compare``,
before a kill — is never done again; a render is stored before the next one starts, so a
row in the table always has its renders in the store. The scene is still loaded once per
structure: which method is the reference (``path``, or ``volpath`` in a medium) is read from
the loaded scene, and the reference's store keys depend on it.

The reference is the one :mod:`compare.engine.reference` defines (``path`` at ``ref_spp`` as the
mean of two independent halves, seeds offset from the test's), so a sweep row equals the
row of a single ``lightgap compare --seed SEED`` at that point.
"""

from __future__ import annotations

import dataclasses
import json
import os
import threading
import time

import drjit as dr
import mitsuba as mi

import mitsuba_scenes

from .. import metrics as metrics_mod
from . import chunked, methods as methods_mod
from .executor import worker_name
from .reference import reference_method, render_reference
from .render import SceneSpec, backend_provenance, render_loaded, versions
from .scene_structure import Task
from .store import Store, render_key

__all__ = ["kernels_so_far", "key_spec", "MAX_STORES", "process_worker", "release", "row", "rss_bytes",
           "run_job", "run_task", "Worker"]

MAX_STORES = 8                      # store roots a worker keeps open


def rss_bytes() -> int:
    """This process's resident set size now (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def kernels_so_far() -> tuple[int, int]:
    """``(new, compiled)``: the JIT kernels this process has met that were not in drjit's in-memory
    cache (compiled, or read from its disk cache), and those of them it compiled. drjit counts
    these at every launch, so reading them costs nothing (``JitFlag.KernelHistory`` would record
    every launch, IR included, and slow short renders by several per cent)."""
    _, soft, hard = dr.detail.launch_stats()
    return soft + hard, hard


def key_spec(task: Task) -> SceneSpec:
    """The scene of a task as the store keys it: its scene parameters and its raw traverse values."""
    spec = SceneSpec.of(task.scene, **task.scene_params)
    if task.raw:
        raw = ("mi.traverse", json.dumps(sorted(task.raw.items())))
        spec = dataclasses.replace(spec, params=tuple(sorted(spec.params + (raw,), key=lambda kv: kv[0])))
    return spec


class Worker:
    """Runs tasks; ``rebuilds`` counts scene loads. A task's ``kernels`` are the JIT kernels new to
    the process (compiled, or read from drjit's disk cache; ``compiled`` those compiled): 0 when it
    only reused kernels."""

    def __init__(self):
        self.structure = None
        self.scene = None
        self.params = None
        self.values = None
        self.rebuilds = 0
        self.raw_set = set()      # raw keys set since the load that a task's in-place values do not reset
        self.stores = {}          # store root -> Store (one per root: its housekeeping runs once)

    def forget(self) -> None:
        """Drop the loaded scene (its memory; the next task loads again)."""
        self.structure = self.scene = self.params = self.values = None
        self.raw_set = set()

    def store(self, root) -> Store:
        if root not in self.stores:
            if len(self.stores) >= MAX_STORES:
                self.stores.clear()
            self.stores[root] = Store(root)
        return self.stores[root]

    def _scene(self, task: Task):
        # a raw key another sweep set, that this task does not set, would leak into it: reload
        stale = self.raw_set - set(task.in_place) - set(task.raw)
        if task.structure != self.structure or stale:
            self.forget()
            if task.scene.endswith(".xml"):
                self.scene = mitsuba_scenes.load(task.scene, **task.scene_params)
            else:
                self.scene = mitsuba_scenes.load_dict(mitsuba_scenes.build(task.scene, **task.scene_params))
            self.params = mi.traverse(self.scene)
            self.structure, self.values = task.structure, None
            self.rebuilds += 1
        values = {**task.in_place, **task.raw}
        if values != self.values:
            for key, value in values.items():
                _set(self.params, key, value)
            self.params.update()
            self.values = values
            self.raw_set |= set(task.raw) - set(task.in_place)
        return self.scene

    def scene_for(self, task: Task):
        """The loaded scene set to ``task``'s values: rebuilt on a structural change, else in place."""
        return self._scene(task)

    def run(self, task: Task, common: dict) -> dict:
        """Render and measure ``task``; returns its rows and what it cost."""
        store = self.store(common.get("store"))
        spec, keyed = SceneSpec.of(task.scene, **task.scene_params), key_spec(task)
        rebuilds_before, start = self.rebuilds, time.perf_counter()
        new_before, compiled_before = kernels_so_far()

        def cached(method, spp, seed):
            key = render_key(keyed, method, spp, seed, store.chunk_spp)
            result = store.get(key)
            if result is None:
                chunks = chunked.plan(spp, seed, store.chunk_spp)     # as the store chunks it, here
                if chunks:
                    mean, seconds, first = chunked.Mean(chunks), 0.0, None
                    for chunk in chunks:
                        part = cached(method, chunk.spp, chunk.seed)[0]
                        mean.add(chunk.index, part)
                        seconds, first = seconds + part.seconds, first or part
                    result = chunked.combined(chunks, mean, first, spp, seed, store.chunk_spp,
                                              [worker_name()] * len(chunks), seconds, {"kind": "inprocess"})
                else:
                    result = render_loaded(self._scene(task), spec, method, spp, seed)
                store.put(key, result)
            return result, key

        reference = render_reference(lambda m, spp, seed: cached(m, spp, seed)[0], common["ref_spp"],
                                     task.seed, reference_method(self._scene(task)))   # volpath in a medium
        measure = {"epsilon": common["epsilon"]}
        if any("exposures" in metrics_mod.METRICS[name].options() for name in common["metrics"]):
            measure["exposures"] = reference.exposures    # FLIP's, fixed by the reference (1+ ms at 256²)
        rows = []
        for label in common["methods"]:
            method = methods_mod.parse(label)
            options = task.method_options.get(method.name)
            if options:
                method = methods_mod.parse({**method.as_dict(), **options})
            result, key = cached(method, common["spp"], task.seed)
            values = metrics_mod.compute(reference.image, result.image, common["metrics"], **measure)
            for metric in common["metrics"]:
                rows.append(row(task, label, metric, values[metric], result.seconds, key, common))
        new, compiled = kernels_so_far()
        return {"id": task.id, "rows": rows, "kernels": new - new_before, "compiled": compiled - compiled_before,
                "rebuilds": self.rebuilds - rebuilds_before, "seconds": time.perf_counter() - start,
                "rss": rss_bytes(), "pid": os.getpid()}


def row(task: Task, method: str, metric: str, value: float, seconds: float, key: str, common: dict) -> dict:
    """One row of the tidy table: the task, the swept values, the measurement, the provenance."""
    v = versions()
    return {"scene": common["scene_labels"][task.scene_index], "point": task.point, "repeat": task.repeat,
            "seed": task.seed, **task.columns, "method": method, "metric": metric, "value": float(value),
            "spp": common["spp"], "ref_spp": common["ref_spp"], "seconds": seconds,
            "render_key": key, "variant": backend_provenance()["variant"], "lightgap": v["lightgap"],
            "mitsuba": v["mitsuba"], "drjit": v["drjit"]}


def _set(params, key: str, value) -> None:
    kind = type(params[key])
    if "Transform" in kind.__name__:
        params[key] = kind(mi.ScalarMatrix4f(value))
    elif kind.__name__ == "Float":
        params[key] = mi.Float(value)
    elif isinstance(value, (list, tuple)):
        params[key] = kind(*value)
    else:
        params[key] = kind(value, value, value)


# -- one worker per process ------------------------------------------------------------------

_WORKER: Worker | None = None
_WORKER_LOCK = threading.Lock()     # one task at a time on the process's scene (threads of a Dask worker)


def process_worker() -> Worker:
    """This process's worker, made on first use."""
    global _WORKER
    with _WORKER_LOCK:
        if _WORKER is None:
            _WORKER = Worker()
        return _WORKER


def run_task(task: Task, common: dict) -> dict:
    """Run one task on this process's worker."""
    worker = process_worker()
    with _WORKER_LOCK:
        return worker.run(task, common)


def release() -> None:
    """Drop the scene this process's worker holds (the next sweep loads it again)."""
    with _WORKER_LOCK:
        if _WORKER is not None:
            _WORKER.forget()


def run_job(job: list, common: dict) -> list[dict]:
    """Run a list of tasks in this process's worker (pool and Dask processes call this)."""
    import local_shading  # noqa: F401  (backend and plugins in a fresh process)
    return [run_task(task, common) for task in job]
