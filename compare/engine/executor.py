"""Where independent pieces of work run: in this process, on a pool of processes, or on a Dask cluster.

An :class:`Executor` runs one function over a list of argument tuples and hands each result back
as it finishes (``done(index, result)``), on this process: whatever is written (the store, a
table) is written here, from finished results only. The three kinds:

- ``inprocess``: one after another, here;
- ``process``: a pool of ``workers`` spawned processes (drjit is not fork-safe), made on first use
  and kept for the executor's life; a pool process exits by itself when this process dies; one that
  dies breaks the pool, and a fresh pool runs what had not finished (:data:`POOL_RESTARTS` times);
- ``dask``: a ``distributed`` cluster, the one at ``scheduler`` (``tcp://HOST:8786``) or a
  ``LocalCluster`` of ``workers`` processes; a piece whose worker dies is run again elsewhere by
  the scheduler (distributed's ``allowed-failures``), so every result arrives exactly once.

The connection to a scheduler is bounded in time (:func:`connect`): an address where nothing
answers, or something that is not a scheduler, is one line, not a hang. ``dask`` and
``distributed`` are the optional extra ``lightgap[cluster]``; without them ``--executor dask`` is
one line naming the install command.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import re
import signal
import socket
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

from local_shading.errors import InputError

__all__ = ["check_executor", "check_scheduler", "connect", "DASK_MISSING", "Executor", "EXECUTORS",
           "MAX_WORKERS", "POOL_RESTARTS", "SCHEDULER", "SCHEDULER_SECONDS", "start_in_pool",
           "worker_name"]

EXECUTORS = ("inprocess", "process", "dask")
MAX_WORKERS = 256                # processes of a local pool or LocalCluster on one machine
POOL_RESTARTS = 3                # fresh pools after a pool process died, before giving up
SCHEDULER_SECONDS = 10.0         # the whole connection to a --scheduler, handshake included
SCHEDULER = re.compile(r"^(tcp|tls|ws|wss|ucx)://[A-Za-z0-9_.\-\[\]:]+:\d{1,5}$")
DASK_MISSING = ("the dask executor needs dask and distributed: `.venv/bin/pip install 'lightgap[cluster]'`")


def worker_name() -> str:
    """Who ran a piece of work: ``host:pid`` of this process (the same on every executor)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def start_in_pool(parent: int) -> None:
    """Initializer of a pool process: ignore Ctrl-C (the parent stops the pool) and exit as soon
    as the parent is gone (killed, even by SIGKILL), instead of rendering or idling on."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(3)
            time.sleep(0.25)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def check_scheduler(executor: str, scheduler) -> str | None:
    """``scheduler`` if it is an address like ``tcp://HOST:8786`` for the dask executor; else one line."""
    if scheduler is None:
        return None
    if executor != "dask":
        raise InputError("--scheduler is for --executor dask")
    if not SCHEDULER.match(str(scheduler)):
        raise InputError(f"--scheduler must be an address like tcp://HOST:8786, got '{scheduler}'")
    return str(scheduler)


def check_executor(executor, workers=2, scheduler=None) -> tuple[str, int, str | None]:
    """The executor's name, workers (1..:data:`MAX_WORKERS`) and scheduler, each checked in one line."""
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor '{executor}' (valid: {', '.join(EXECUTORS)})")
    if isinstance(workers, bool) or not str(workers).isdecimal() or not 1 <= int(workers) <= MAX_WORKERS:
        raise InputError(f"--workers must be a positive whole number, 1..{MAX_WORKERS}, got '{workers}'")
    return executor, int(workers), check_scheduler(executor, scheduler)


def connect(client_class, scheduler: str, seconds: float | None = None):
    """A Dask client of ``scheduler``, the whole connection (TCP, distributed's handshake, the
    scheduler's first answer) bounded by ``seconds`` (:data:`SCHEDULER_SECONDS`). distributed's own
    ``timeout`` does not cover the handshake: a server that accepts and never answers hung it for
    good. So the client is made on a daemon thread; one still connecting past the bound is given up
    (and closed, should it connect later)."""
    seconds = SCHEDULER_SECONDS if seconds is None else seconds
    box, decided = {}, threading.Lock()          # box: "client" or "error", and "given_up"

    def attempt():
        try:
            client = client_class(scheduler, timeout=f"{seconds / 2}s")   # its own error first, if any
        except BaseException as exc:           # reported by the caller, if it still waits
            box["error"] = exc
            return
        with decided:
            late = box.get("given_up", False)
            if not late:
                box["client"] = client
        if late:
            client.close()

    thread = threading.Thread(target=attempt, name="lightgap-dask-connect", daemon=True)
    thread.start()
    thread.join(seconds)
    with decided:
        box["given_up"] = True
        if "client" in box:
            return box["client"]
    exc = box.get("error")
    if exc is None:                              # still connecting (or connected too late)
        raise InputError(f"the Dask scheduler at {scheduler} did not answer within {seconds:g} s "
                         "(is it a Dask scheduler?)")
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {text}") from None


def _distributed():
    try:
        import distributed     # optional (the 'cluster' extra): imported only by --executor dask
    except ImportError:
        raise InputError(DASK_MISSING) from None
    return distributed


class Executor:
    """Runs pieces of work on ``kind`` (:data:`EXECUTORS`); see the module doc. ``client`` is a Dask
    client to use instead of connecting (not closed here). The pool or cluster is made on first
    use and let go by :meth:`close` (also a context manager)."""

    def __init__(self, kind: str = "inprocess", workers=2, scheduler: str | None = None, client=None):
        self.kind, self.workers, self.scheduler = check_executor(kind, workers, scheduler)
        if client is not None and self.kind != "dask":
            raise InputError("a Dask client is for the dask executor")
        self._client, self._own_client, self._cluster, self._pool = client, False, None, None

    def check(self) -> "Executor":
        """For dask: that distributed is installed and, given a ``scheduler``, connect now, so a bad
        address is refused before any render (a LocalCluster is still started on first use only)."""
        if self.kind == "dask":
            _distributed()
            if self.scheduler:
                self.client()
        return self

    def client(self):
        """The Dask client (connected, or a LocalCluster started, on first use)."""
        if self._client is None:
            distributed = _distributed()
            if self.scheduler:
                self._client = connect(distributed.Client, self.scheduler)
            else:
                self._cluster = distributed.LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                                         processes=True, dashboard_address=None)
                self._client = distributed.Client(self._cluster)
            self._own_client = True
        return self._client

    def describe(self) -> dict:
        """The executor as provenance records it: its kind, and the scheduler or the pool's size."""
        out = {"kind": self.kind}
        if self.kind == "dask" and self._client is not None and self._cluster is None and not self.scheduler:
            out["scheduler"] = str(getattr(self._client.scheduler, "address", "a given client"))
        elif self.kind == "dask" and self.scheduler:
            out["scheduler"] = self.scheduler
        elif self.kind != "inprocess":
            out["processes"] = self.workers
        return out

    def run(self, fn: Callable, arguments: list, done: Callable) -> None:
        """``fn(*arguments[i])`` for every i, ``done(i, result)`` here as each finishes."""
        if not arguments:
            return
        if self.kind == "inprocess":
            for i, args in enumerate(arguments):
                done(i, fn(*args))
        elif self.kind == "process":
            self._run_pool(fn, arguments, done)
        else:
            self._run_dask(fn, arguments, done)

    def _run_pool(self, fn, arguments, done) -> None:
        """On the pool; a pool process that dies (killed, out of memory) breaks the pool: a fresh one runs
        what had not finished, at most :data:`POOL_RESTARTS` times, as Dask's scheduler would."""
        pending = dict(enumerate(arguments))
        for _ in range(POOL_RESTARTS + 1):
            try:
                self._run_pool_once(fn, pending, done)
                return
            except BrokenProcessPool:
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
        raise InputError(f"the process pool broke {POOL_RESTARTS + 1} times (a worker killed, or out of memory?); "
                         f"{len(pending)} of {len(arguments)} pieces unfinished")

    def _run_pool_once(self, fn, pending: dict, done) -> None:
        """``pending`` (index -> arguments) on the pool; each finished piece is done and leaves ``pending``."""
        if self._pool is None:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=start_in_pool, initargs=(os.getpid(),))
        index = {self._pool.submit(fn, *args): i for i, args in pending.items()}
        try:
            for future in concurrent.futures.as_completed(index):
                result = future.result()
                del pending[index[future]]
                done(index[future], result)
        except BaseException:
            for future in index:
                future.cancel()
            raise

    def _run_dask(self, fn, arguments, done) -> None:
        distributed = _distributed()
        client = self.client()
        index = {client.submit(fn, *args, pure=False): i for i, args in enumerate(arguments)}
        try:
            for future in distributed.as_completed(list(index)):
                done(index[future], future.result())
        except BaseException:
            client.cancel(list(index))
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._own_client and self._client is not None:
            self._client.close()
            self._client, self._own_client = None, False
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
