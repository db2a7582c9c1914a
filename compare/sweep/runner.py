"""Running a sweep: its output folder, the executors, resume, and what it cost.

``run(spec, out_dir)`` holds the folder for the whole run (a second sweep into it, from any
process, is refused with one line naming the running one: two runs appending to one table lost
its rows), checks that every output can be written *before* any work, reads what an earlier run
of the same sweep already finished (``results.csv``, its bad rows dropped; a folder holding
another sweep, or a ``sweep.json`` that is not a sweep's record, is refused), plans the missing
tasks (:mod:`compare.sweep.plan`), runs them on one of three executors and appends each task's
rows as it finishes (:mod:`compare.sweep.results`):

- ``inprocess``: in this process, on its :class:`~compare.engine.live_scene.Worker` (kept between
  sweeps: a second sweep of the same scene structure loads nothing and compiles nothing);
- ``process``: a pool of ``workers`` fresh (spawned) processes, replaced by a fresh pool after
  every ``workers x max_rebuilds`` jobs (each job is one structure, so at most one rebuild:
  Mitsuba's scene loading grows a process); a worker ignores Ctrl-C (the parent stops the
  pool) and exits by itself within a fraction of a second when the parent dies, even by SIGKILL;
- ``dask``: a ``distributed`` cluster (``scheduler`` address, or a ``LocalCluster`` of
  ``workers`` processes); a job whose worker dies is run again elsewhere by the scheduler,
  and rows are written only by this process, from finished jobs, so the table stays exact.

Every executor renders each task with its own seeds, so the tables are identical. SIGTERM
stops a sweep like Ctrl-C: finished rows stay, the pool is stopped, and re-running the same
command resumes.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import datetime
import json
import multiprocessing
import os
import signal
import sys
import threading
import time
from pathlib import Path

from local_shading import atomic
from local_shading.errors import InputError

from ..engine import folder_lock
from ..engine.executor import DASK_MISSING, SCHEDULER, SCHEDULER_SECONDS, check_scheduler, connect, start_in_pool
from ..engine.live_scene import run_job, run_task
from ..engine.render import backend_provenance, versions
from ..engine.util import check_output_dir, json_safe
from .plan import check_raw_keys, classify, jobs, tasks
from .results import Results, expected_cells, record_fault, summarise, write_summary
from .spec import Spec

__all__ = ["check_executor", "check_outputs", "EXECUTORS", "MAX_REBUILDS", "Outcome", "OUTPUTS", "read_record",
           "run", "SCHEDULER", "SCHEDULER_SECONDS"]

EXECUTORS = ("inprocess", "process", "dask")
MAX_REBUILDS = 16
OUTPUTS = ("results.csv", "summary.csv", "sweep.json")


@dataclasses.dataclass
class Outcome:
    out: Path
    rows: list            # the final table (dicts of strings)
    summary: list
    info: dict            # what sweep.json holds
    files: list


def check_outputs(out_dir, spec: Spec) -> Path:
    """Create ``out_dir``, prove each output writable, and refuse a folder holding another sweep."""
    out = check_output_dir(out_dir)
    for name in OUTPUTS:
        if (out / name).is_dir():
            raise InputError(f"cannot write {out / name}: it is a folder")
        if (out / name).exists() and not os.access(out / name, os.W_OK):
            raise InputError(f"cannot write {out / name}: permission denied")
    if (out / "plots").exists() and not (out / "plots").is_dir():
        raise InputError(f"cannot write plots into {out / 'plots'}: it is a file")
    meta, results = out / "sweep.json", out / "results.csv"
    if meta.exists():
        previous = read_record(out)["spec"]
        if previous != json.loads(json.dumps(spec.as_dict())):
            changed = sorted(k for k in spec.as_dict() if previous.get(k) != json.loads(json.dumps(spec.as_dict()[k])))
            raise InputError(f"{out} holds another sweep (it differs in: {', '.join(changed) or 'layout'}); "
                             "give this one another --out")
    elif results.exists() and results.stat().st_size:
        raise InputError(f"{results} exists but was not written by a sweep (no sweep.json beside it); "
                         "give this sweep another --out")
    return out


def read_record(out: Path) -> dict:
    """``out/sweep.json`` as a resume needs it (``{}`` if there is none): refused with its first fault
    when it is not a sweep's record (:func:`~compare.sweep.results.record_fault`), since what the
    folder holds can then not be told."""
    meta = out / "sweep.json"
    try:
        record = json.loads(meta.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError, RecursionError):
        record = None
    fault = record_fault(record)
    if fault:
        raise InputError(f"{meta} is not a sweep's record ({fault}); give this sweep another --out "
                         "(or delete the folder to start again)")
    return record


def check_executor(executor: str, workers, scheduler: str | None) -> int:
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor '{executor}' (valid: {', '.join(EXECUTORS)})")
    if isinstance(workers, bool) or not str(workers).isdecimal() or int(workers) < 1:
        raise InputError(f"--workers must be a positive whole number, got '{workers}'")
    check_scheduler(executor, scheduler)
    return int(workers)


class _Terminate:
    """SIGTERM raises KeyboardInterrupt while a sweep runs (in the main thread), so ``kill``,
    ``timeout`` and ``docker stop`` stop it as cleanly as Ctrl-C."""

    def __enter__(self):
        self.previous = None
        # only where nobody handles SIGTERM yet (the lightgap command has its own handler)
        if threading.current_thread() is threading.main_thread() \
                and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
            self.previous = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
        return False


def run(spec: Spec, out_dir, executor: str = "inprocess", workers=2, scheduler: str | None = None,
        store=None, progress=None, client=None, on_result=None, max_rebuilds: int = MAX_REBUILDS,
        say=None, finish=None) -> Outcome:
    """Run (or resume) ``spec`` into ``out_dir``; see the module doc.

    ``store`` is the render cache folder (None: each worker's user cache); ``progress(n)`` is
    called as tasks finish, ``on_result(result)`` with each task's result (tests use it to
    inject faults); ``client`` a Dask client to use instead of connecting; ``finish(outcome)``
    runs before the folder is let go (the plots). The folder is held for the whole run
    (:func:`compare.engine.folder_lock.hold`): a second sweep into it is refused with one line."""
    workers = check_executor(executor, workers, scheduler)
    check_raw_keys(spec)
    say = say or (lambda message: None)
    with folder_lock.hold(check_output_dir(out_dir), "sweep"):
        outcome = _run_held(spec, out_dir, executor, workers, scheduler, store, progress, client, on_result,
                            max_rebuilds, say)
        if finish is not None:
            finish(outcome)
    return outcome


def _run_held(spec, out_dir, executor, workers, scheduler, store, progress, client, on_result, max_rebuilds,
              say) -> Outcome:
    """:func:`run` once the folder is held."""
    out = check_outputs(out_dir, spec)
    store = None if store is None else str(Path(store).resolve())
    pairs = [(m, k) for m in spec.methods for k in spec.metrics]
    all_tasks = tasks(spec)
    results = Results(out / "results.csv", spec.keys, pairs, expected_cells(spec, all_tasks))
    done = {results.task_of(r) for r in results.read()}
    if results.dropped[0]:
        say(f"sweep: {results.path}: dropped {results.dropped[0]} row(s) that do not belong to this sweep "
            f"(first: {results.dropped[1]}); their tasks run again")
    missing = [t for t in all_tasks if (spec.scenes[t.scene_index], t.point, t.repeat) not in done]
    kinds = read_record(out).get("kinds", {})                     # a resume keeps what was learnt
    if missing:
        kinds = {**kinds, **classify(missing, spec.methods)}     # may refuse: before anything is written
    info = {"spec": spec.as_dict(), "status": "running", "executor": executor,
            "workers": workers if executor != "inprocess" else 1, "tasks": len(all_tasks),
            "done_before": len(all_tasks) - len(missing), "versions": versions(), "backend": backend_provenance(),
            "started": datetime.datetime.now().isoformat(timespec="seconds"), "kinds": kinds, "tasks_run": []}
    _write_info(out, info)
    results.open()
    start = time.perf_counter()
    points = len(all_tasks) // spec.repeats // len(spec.scenes)
    say(f"sweep: {len(spec.scenes)} scene(s) x {points} points x {spec.repeats} repeat(s) = {len(all_tasks)} "
        f"tasks of {len(spec.methods)} method(s); output {out}/")
    if missing:
        for key, kind in info["kinds"].items():
            say(f"sweep: {key}: {kind}")
        say(f"sweep: {len(missing)} of {len(all_tasks)} tasks to run"
            + (f" ({len(all_tasks) - len(missing)} already in {out / 'results.csv'})" if done else "")
            + f", {len({t.structure for t in missing})} scene structure(s), on {executor}")
        common = {"methods": list(spec.methods), "metrics": list(spec.metrics), "spp": spec.spp,
                  "ref_spp": spec.ref_spp, "epsilon": spec.epsilon, "store": store,
                  "scene_labels": list(spec.scenes)}

        def finished(result):
            results.append(result["rows"])
            info["tasks_run"].append({k: v for k, v in result.items() if k != "rows"})
            if progress:
                progress(1)
            if on_result:
                on_result(result)

        try:
            with _Terminate():
                if executor == "inprocess":
                    for task in missing:
                        finished(run_task(task, common))
                elif executor == "process":
                    _run_pool(jobs(missing, workers), common, workers, max_rebuilds, finished)
                else:
                    _run_dask(jobs(missing, workers), common, workers, scheduler, client, finished)
        except BaseException as exc:
            info["status"] = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
            info["wall_seconds"] = time.perf_counter() - start
            _write_info(out, info)
            raise
    return _complete(out, spec, results, info, start)


def _complete(out: Path, spec: Spec, results: Results, info: dict, start: float) -> Outcome:
    """The canonical table, the summary and the record of a finished sweep."""
    rows = results.finish(list(spec.scenes))
    summary = summarise(rows, spec.keys)
    files = [out / "results.csv", write_summary(out / "summary.csv", summary, spec.keys)]
    info["status"] = "complete"
    info["wall_seconds"] = time.perf_counter() - start
    run_stats = info["tasks_run"]
    info["kernels_compiled"] = sum(t["kernels"] for t in run_stats)      # new to the process
    info["kernels_llvm_compiled"] = sum(t.get("compiled", 0) for t in run_stats)  # of those, not on disk
    info["rebuilds"] = sum(t["rebuilds"] for t in run_stats)
    files.append(_write_info(out, info))
    return Outcome(out, rows, summary, info, files)


def _write_info(out: Path, info: dict) -> Path:
    path = out / "sweep.json"
    with atomic.open_text(path) as f:
        json.dump(json_safe(info), f, indent=1)
    return path


def _run_pool(job_list, common, workers, max_rebuilds, finished) -> None:
    """Jobs on spawned processes (drjit is not fork-safe), a fresh pool for every ``workers x
    max_rebuilds`` jobs: each job rebuilds at most once, so memory grown by scene loading is given
    back every so often. (Not ``max_tasks_per_child``: with it Python 3.11's pool can hang when a
    worker retires.)"""
    per_pool = workers * max_rebuilds
    for first in range(0, len(job_list), per_pool):
        batch = job_list[first:first + per_pool]
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=min(workers, len(batch)), mp_context=multiprocessing.get_context("spawn"),
            initializer=start_in_pool, initargs=(os.getpid(),))
        try:
            futures = [pool.submit(run_job, job, common) for job in batch]
            for future in concurrent.futures.as_completed(futures):
                for result in future.result():
                    finished(result)
        except BaseException:
            for process in list((getattr(pool, "_processes", None) or {}).values()):   # stop renders now
                process.kill()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


def _run_dask(job_list, common, workers, scheduler, client, finished) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed     # optional (the 'cluster' extra)
    except ImportError:
        raise InputError(DASK_MISSING) from None
    cluster, own = None, client is None
    if client is None:
        if scheduler:
            client = connect(Client, scheduler)
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
    try:
        futures = [client.submit(run_job, job, common, pure=False) for job in job_list]
        for future in as_completed(futures):
            for result in future.result():
                finished(result)
    except BaseException:
        if own:
            client.cancel(futures) if "futures" in locals() else None
        raise
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
