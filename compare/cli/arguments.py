"""The options several subcommands share, each declared once (``--cache`` on every command that renders;
``--executor``, ``--scheduler``, ``--workers``, ``--chunk-spp`` on those whose references may outgrow one
machine), and the options one command refuses because another takes them (``report --methods``: one line
naming ``lightgap research``)."""

from __future__ import annotations

import argparse
import contextlib

from local_shading.errors import InputError

from ..engine.chunked import DEFAULT_CHUNK_SPP, check_chunk_spp
from ..engine.executor import EXECUTORS, MAX_WORKERS, Executor
from ..engine.render import MAX_SPP
from ..engine.store import Store

__all__ = ["add_cache_argument", "add_executor_arguments", "add_refused", "CACHE_HELP", "executors_closed",
           "LECTURE_ONLY", "OWNER", "refuse_given", "RESEARCH_ONLY", "store_from"]

CACHE_HELP = "render cache folder (default: the user's cache)"
RESEARCH_ONLY = ("methods", "reference", "equal_time", "inset", "repeats", "set", "seed", "metrics", "epsilon", "classes")
LECTURE_ONLY = ("quality", "sections")
# the command that takes an option, and what it is for, as the one line of a command that does not says it
OWNER = {**{name: "`lightgap research` (your scenes x methods against a reference)" for name in RESEARCH_ONLY},
         **{name: "`lightgap report` (the lecture)" for name in LECTURE_ONLY}}


def add_cache_argument(p, more: str = "") -> None:
    """``--cache DIR``: the render store's folder (:class:`compare.engine.store.Store`); ``more``
    adds what the subcommand does with it."""
    p.add_argument("--cache", metavar="DIR", help=CACHE_HELP + more)


def add_executor_arguments(p) -> None:
    """Where renders above the chunk size run (:mod:`compare.engine.chunked`): the reference's halves and
    any method's render with more samples than ``--chunk-spp``."""
    p.add_argument("--executor", default="inprocess", metavar="|".join(EXECUTORS),
                   help="where the chunks of a render above --chunk-spp run: here, a pool of --workers "
                        "processes, or a Dask cluster (default inprocess); the image is the same on each")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786",
                   help="the Dask scheduler of --executor dask (default: a LocalCluster of --workers)")
    p.add_argument("--workers", default="2", help=f"processes of --executor process, or of the LocalCluster, "
                                                  f"1..{MAX_WORKERS} (default 2)")
    p.add_argument("--chunk-spp", default=str(DEFAULT_CHUNK_SPP),
                   help=f"a render above this many spp is chunks of at most this many, each with its own seed, "
                        f"combined as their weighted mean, 1..{MAX_SPP} (default {DEFAULT_CHUNK_SPP}); "
                        f"part of the render's key, so keep it to reuse the store")


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


_OPEN: list = []      # the executors this command made (closed by executors_closed)


def store_from(args, console=None) -> Store:
    """The render store of ``args.cache`` rendering chunks on the executor of ``args`` (checked first:
    a bad or unreachable ``--scheduler``, or dask not installed, is one line before any render); no
    progress bar under ``--quiet``."""
    chunk_spp = check_chunk_spp(getattr(args, "chunk_spp", DEFAULT_CHUNK_SPP))
    executor = Executor(getattr(args, "executor", "inprocess"), getattr(args, "workers", 2),
                        getattr(args, "scheduler", None))
    _OPEN.append(executor)
    executor.check()
    quiet = console is not None and console.quiet
    return Store(args.cache, executor=executor, chunk_spp=chunk_spp,
                 progress=(lambda total: _NoBar()) if quiet else None)


@contextlib.contextmanager
def executors_closed():
    """Close every executor :func:`store_from` made inside (the pool, the Dask client, the LocalCluster)."""
    try:
        yield
    finally:
        while _OPEN:
            _OPEN.pop().close()


def add_refused(p, names) -> None:
    """Options of :data:`OWNER` that ``p`` accepts only to refuse them by name (hidden from --help)."""
    for name in names:
        # nargs="?": an option that takes no value where it belongs (research --classes) is refused alike
        p.add_argument("--" + name.replace("_", "-"), dest=name, default=None, nargs="?", const="",
                       help=argparse.SUPPRESS)


def refuse_given(args, names) -> None:
    """One line for the first of ``names`` given: which command takes it (``--sweep DIR``: ``sweep-page``)."""
    given = [n for n in names if getattr(args, n, None) is not None]
    if given[:1] == ["sweep"]:
        raise InputError(f"a finished sweep's page is a command of its own: `lightgap sweep-page {args.sweep}`, "
                         f"not `lightgap {args.command} --sweep`")
    if given:
        option = "--" + given[0].replace("_", "-")
        raise InputError(f"{option} is an option of {OWNER[given[0]]}, not of `lightgap {args.command}`")
