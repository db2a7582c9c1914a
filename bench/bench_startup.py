"""Benchmark: how fast lightgap starts — whole processes, as a user runs them.

Each command runs ``repeats`` times in a fresh ``python`` process (wall time from spawn to exit,
the median and [min, max], and the median CPU time, user + system, which other processes on a busy
machine move less), after one untimed run that writes the byte-code caches:

- ``lightgap --help`` and ``lightgap scenes`` (target ≤ 0.5 s each),
- ``import compare`` (target ≤ 0.4 s),
- a fully cached ``lightgap compare cornell-box``: every render a store hit (the untimed run fills a
  temporary store, and the metric memo, compare/metrics/memo.py), the table and files as always
  (target ≤ 1.0 s),

and, in the same run, the floors they stand on: ``python -c pass``, ``import mitsuba`` with
``mi.set_variant("llvm_ad_rgb")`` (Mitsuba's own start-up, its Python integrators' ``@dr.syntax``
included) and ``import local_shading`` (that, the backend's choice and lightgap's plugins registered:
what any command that renders pays).

The load average before and after is stated: on a shared 2-core machine it moves the numbers.
``root`` (default: this checkout) is put first on ``PYTHONPATH``, so another checkout can be
measured by the same code for a before/after.

    .venv/bin/python -c "import sys; sys.path[:0] = ['bench', '.']; import bench_startup as b; \\
        r = b.run({'quick': True}); print(*b.markdown(r, {'quick': True})[1], sep='\\n')"
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from harness import load_average  # noqa: E402  (bench/ is on sys.path: run.py, or python bench/X.py)

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"help": 0.5, "scenes": 0.5, "import": 0.4, "compare_cached": 1.0,
           "python": None, "mitsuba": None, "local_shading": None}      # None: a floor, no target
LABELS = {"help": "`lightgap --help`", "scenes": "`lightgap scenes`", "import": "`import compare`",
          "compare_cached": "`lightgap compare cornell-box`, fully cached",
          "python": "floor: `python -c pass`", "mitsuba": "floor: `import mitsuba` + `set_variant('llvm_ad_rgb')`",
          "local_shading": "floor: `import local_shading` (Mitsuba, backend, plugins)"}




def _commands(folder: str) -> dict:
    cli = [sys.executable, "-m", "compare"]
    python = [sys.executable, "-c"]
    return {"help": cli + ["--help"], "scenes": cli + ["scenes"], "import": python + ["import compare"],
            "compare_cached": cli + ["compare", "cornell-box", "--cache", os.path.join(folder, "cache"),
                                     "--out", os.path.join(folder, "out"), "-q"],
            "python": python + ["pass"], "mitsuba": python + ["import mitsuba; mitsuba.set_variant('llvm_ad_rgb')"],
            "local_shading": python + ["import local_shading"]}


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _timed(command, env, cwd) -> tuple[float, float]:
    """Wall time and CPU time (user + system: less moved by other processes on a busy machine) of one run."""
    cpu, start = _cpu(), time.perf_counter()
    proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    wall, cpu = time.perf_counter() - start, _cpu() - cpu
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(command[1:])} exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    return wall, cpu


def run(cfg, root: Path = ROOT) -> dict:
    """Whole-process wall times of the start-up commands (see the module doc)."""
    repeats = 5 if cfg.get("quick") else 9
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    env.pop("PYTHONDONTWRITEBYTECODE", None)      # a user's checkout keeps its byte-code caches
    out = {"repeats": repeats, "load_before": load_average(), "commands": {}}
    with tempfile.TemporaryDirectory() as folder:
        for name, command in _commands(folder).items():
            _timed(command, env, root)                   # byte-code caches, and for compare the renders in the store
            runs = [_timed(command, env, root) for _ in range(repeats)]
            times, cpu = [r[0] for r in runs], [r[1] for r in runs]
            out["commands"][name] = {"median": statistics.median(times), "min": min(times), "max": max(times),
                                     "cpu_median": statistics.median(cpu)}
    out["load_after"] = load_average()
    return out


def markdown(result, cfg):
    rows, lines = [], ["### Start-up (whole processes)", "",
                       f"Each command in a fresh process, {result['repeats']} runs after one untimed run; "
                       f"load average before {result['load_before']}, after {result['load_after']}.", "",
                       "| command | wall s, median [min, max] | CPU s (user + system), median | target |",
                       "|---|---|---|---|"]
    for name, t in result["commands"].items():
        target = TARGETS[name]
        if target is not None:
            ok = t["median"] <= target
            rows.append(f"| start-up: {LABELS[name]} | ≤ {target} s | {t['median']:.2f} s | "
                        f"{'met' if ok else '**missed**'} |")
        lines.append(f"| {LABELS[name]} | {t['median']:.3f} [{t['min']:.3f}, {t['max']:.3f}] | {t['cpu_median']:.3f} | "
                     f"{'—' if target is None else f'≤ {target} s'} |")
    return rows, lines


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    roots = [Path(a) for a in sys.argv[1:] if not a.startswith("--")] or [ROOT]
    for r in roots:
        print(f"## {r}")
        print(*markdown(run({"quick": quick}, r), {"quick": quick})[1], sep="\n")
