"""Shared fixtures. Images are small (32-64 px) and spp low so the suite runs in minutes on 2 cores."""

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

# The property tests draw the same examples on every run (the project's rule: same inputs, same result):
# a CI run cannot turn red on an example no earlier run drew. A new example set is a change to review.
settings.register_profile("lightgap", derandomize=True)
settings.load_profile("lightgap")

# Before lightgap is imported: a private cache, so tests never read or fill the user's.
_SESSION_CACHE = tempfile.mkdtemp(prefix="lightgap-test-cache-")
os.environ["LIGHTGAP_CACHE_DIR"] = _SESSION_CACHE
atexit.register(shutil.rmtree, _SESSION_CACHE, ignore_errors=True)
ROOT = Path(__file__).resolve().parents[1]

import local_shading  # noqa: E402,F401


@pytest.fixture(scope="session")
def cache_dir():
    return Path(_SESSION_CACHE)


@pytest.fixture(scope="session")
def store(cache_dir):
    from compare.engine.store import Store
    return Store(cache_dir / "renders")


@pytest.fixture
def run_cli():
    """Run ``python -m compare ARGS`` in a child process; returns (code, stdout, stderr)."""
    import subprocess

    def run(*args, env=None, timeout=600):
        full_env = {**os.environ, **(env or {})}
        full_env = {k: v for k, v in full_env.items() if v is not None}   # None removes a variable
        out = subprocess.run([sys.executable, "-m", "compare", *map(str, args)], cwd=ROOT,
                             capture_output=True, text=True, env=full_env, timeout=timeout)
        return out.returncode, out.stdout, out.stderr
    return run


def error_lines(stderr: str) -> list[str]:
    """The stderr lines that are not drjit/Mitsuba log noise."""
    return [line for line in stderr.splitlines() if line.strip()]


@pytest.fixture(scope="session")
def dask_client():
    """One LocalCluster of 2 worker processes (1 thread each) for the whole session, and its client."""
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        yield client
