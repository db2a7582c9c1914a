"""Parameter sweeps that answer a question in one command: ``lightgap sweep``.

    lightgap sweep cornell-box --param wall_albedo=0.1:0.9:9 --param box_exponent=1,10,100,1000 \\
        --methods local,local:ambient=0.05,path --metrics relmse,flip,missing_energy --repeats 4

or ``lightgap sweep --spec sweep.toml`` (the same keys in a file; see :mod:`compare.sweep.spec`).
Each scene × grid point × repeat is compared with the path-traced reference exactly as
``lightgap compare --seed SEED`` would; the output folder holds ``results.csv`` (a tidy table),
``summary.csv`` (mean and 95 % interval over the repeats), ``sweep.json`` (the spec, versions,
timings, kernels compiled, rebuilds) and ``plots/``. Re-running the same command resumes.

The parts, one concept each: :mod:`compare.sweep.spec` (what is asked, validated),
:mod:`compare.sweep.plan` (tasks grouped by scene structure; traversable vs structural),
:mod:`compare.engine.live_scene` (rendering through the store, in place),
:mod:`compare.sweep.runner` (executors, resume), :mod:`compare.sweep.results` (the tables),
:mod:`compare.sweep.plots` and :mod:`compare.sweep.page` (the report page); the
``lightgap sweep`` command line is :mod:`compare.cli.sweep`.

>>> from compare import sweep
>>> spec = sweep.spec_from({"scene": "cornell-box", "grid": {"wall_albedo": "0.2:0.8:4"}})
>>> outcome = sweep.run(spec, "reports/sweep-albedo")          # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from . import plots as sweep_plots
from .runner import EXECUTORS, Outcome, run as _run
from .spec import Spec, parse_values, read_file, validate

__all__ = ["EXECUTORS", "Outcome", "Spec", "default_out", "load", "parse_values", "run", "spec_from"]


def spec_from(data: dict, where: str = "sweep") -> Spec:
    """A validated :class:`Spec` from a dict with a spec file's keys."""
    return validate(data, where)


def load(path) -> Spec:
    """Read and validate a sweep file (TOML or JSON)."""
    return validate(read_file(path), str(path))


def run(spec: Spec, out_dir, executor="inprocess", workers=2, scheduler=None, store=None, progress=None,
        plots=True, **kwargs) -> Outcome:
    """Run or resume ``spec`` into ``out_dir`` (see :func:`compare.sweep.runner.run`), then plot it."""
    def draw(outcome: Outcome) -> None:           # while the folder is still held
        drawn = sorted((outcome.out / "plots").glob("*.png")) if (outcome.out / "plots").is_dir() else []
        if plots and drawn and not outcome.info["tasks_run"]:
            outcome.files += drawn                # nothing new: the plots drawn last time still hold
        elif plots:
            outcome.files += sweep_plots.write(outcome.out, outcome.summary, spec.keys, list(spec.methods),
                                               list(spec.metrics), list(spec.axes))

    return _run(spec, out_dir, executor, workers, scheduler, store, progress, finish=draw, **kwargs)


def default_out(spec: Spec) -> Path:
    """``reports/sweep-SCENE-HASH``: the same command resumes into the same folder."""
    digest = hashlib.sha256(json.dumps(spec.as_dict(), sort_keys=True).encode()).hexdigest()[:8]
    scene = spec.scenes[0]
    label = Path(scene).stem if scene.endswith(".xml") else scene
    return Path("reports") / f"sweep-{label}-{digest}"
