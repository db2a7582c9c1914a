"""A sweep on a page of the report: ``lightgap sweep-page DIR``.

:func:`write` reads a finished sweep's folder (``sweep.json``, ``summary.csv``, ``plots/``) and
writes ``OUT/sweep-NAME.html`` from ``templates/sweep.html``, with the plots copied into
``OUT/sweep-NAME/`` so that the report folder stays self-contained (copied or served as it
is; nothing from the network). ``NAME`` is the sweep folder's name. The page states the
question (scenes, swept parameters and whether each changed the scene in place), the
methods, samples and repeats, shows each plot and the summary table (mean ± half the 95 %
interval), and ends with the provenance (versions, backend, timings).
"""

from __future__ import annotations

import csv
import datetime
import json
import shutil
from pathlib import Path

from local_shading import atomic
from local_shading.errors import InputError

from .. import pages
from ..engine import numbers
from ..engine.util import check_output_dir
from .results import SUMMARY_COLUMNS, read_table, record_fault

__all__ = ["write"]


def _number(text) -> str:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return str(text)
    return numbers.cell(value)


def _load(sweep_dir: Path) -> tuple[dict, list]:
    try:
        info = json.loads((sweep_dir / "sweep.json").read_text(encoding="utf-8"))
        summary = read_table(sweep_dir / "summary.csv")
        info["spec"]["axes"]
    except FileNotFoundError as exc:
        raise InputError(f"--sweep {sweep_dir}: not a finished sweep ({Path(exc.filename).name} is missing; "
                         "run or resume the sweep first)") from None
    except (OSError, ValueError, KeyError, TypeError, RecursionError, csv.Error):
        raise InputError(f"--sweep {sweep_dir}: sweep.json or summary.csv is not a sweep's") from None
    fault = record_fault(info)
    keys = [k for axis in info["spec"]["axes"] for k in axis] if fault is None else []
    missing = [c for c in (*SUMMARY_COLUMNS, *keys) if summary and c not in summary[0]]
    if fault is None and (missing or any(None in r.values() for r in summary)):
        fault = f"summary.csv lacks {', '.join(missing)}" if missing else "summary.csv has a row of too few cells"
    if fault is not None:
        raise InputError(f"--sweep {sweep_dir}: sweep.json or summary.csv is not a sweep's ({fault})")
    if info.get("status") != "complete":
        status = " ".join(str(info.get("status", "unfinished")).split())[:40]
        raise InputError(f"--sweep {sweep_dir}: the sweep is {status}; "
                         "re-run its command to finish it")
    return info, summary


def write(sweep_dir, out_dir="reports") -> Path:
    """Write the page of the sweep in ``sweep_dir`` into ``out_dir``; returns the page's path."""
    sweep_dir = Path(sweep_dir)
    info, summary = _load(sweep_dir)
    out = check_output_dir(out_dir)
    name = sweep_dir.resolve().name
    images = out / f"sweep-{name}"
    spec = info["spec"]
    keys = [k for axis in spec["axes"] for k in axis]
    plots = []
    for png in sorted((sweep_dir / "plots").glob("*.png")):
        with atomic.target(images / png.name) as tmp:
            shutil.copyfile(png, tmp)
        heat = "-heatmap-" in png.name
        caption = f"{png.stem}: " + ("the mean over repeats at each grid point" if heat else
                                     "each metric against one parameter, a line per method")
        if not heat and spec["repeats"] > 1:
            caption += f"; error bars: the mean 95 % half-interval over {spec['repeats']} repeats"
        plots.append({"src": f"{images.name}/{png.name}", "caption": caption})
    rows = []
    by_point: dict = {}
    for r in summary:
        cells = by_point.setdefault((r["scene"], r["point"], r["method"]),
                                    {"scene": Path(r["scene"]).name, "keys": [r[k] for k in keys],
                                     "method": r["method"], "values": {}})
        half = ""
        try:
            if int(r["n"]) > 1:
                half = _number((float(r["ci95_high"]) - float(r["ci95_low"])) / 2)
        except ValueError:
            pass
        cells["values"][r["metric"]] = (_number(r["mean"]), half)
    rows = list(by_point.values())
    env = pages.templates()
    page = env.get_template("sweep.html").render(
        name=name, spec=spec, keys=keys, kinds=info.get("kinds", {}), plots=plots, rows=rows,
        metrics=spec["metrics"], info=info, has_index=(out / "index.html").exists(),
        axes=[" × ".join(axis) if len(axis) == 1 else "zipped: " + ", ".join(axis) for axis in spec["axes"]],
        date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"))
    path = out / f"sweep-{name}.html"
    with atomic.open_text(path) as f:
        f.write(page)
    return path
