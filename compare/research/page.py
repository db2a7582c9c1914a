"""The research page: ``index.html`` from ``templates/research.html``.

It uses the lecture's script and style (``assets/lecture.js``: wipe and flicker between any
two images of a scene, click to enlarge without resampling, the exposure slider) — the same
files, written by :func:`compare.pages.write_assets`. Every number on it is a tidy row's.
"""

from __future__ import annotations

import datetime
import math

from local_shading import atomic

from .. import pages
from ..engine import numbers
from ..metrics import METRICS
from ..studies import comparison
from . import tables

__all__ = ["write"]

fmt = numbers.cell      # a number on the page: the table-cell rule of compare.engine.numbers


def _scene_table(result, metrics, p) -> list[dict]:
    rows = []
    values = {(m.method.label, name): c.value for m in result.measured for name, c in m.cells.items()}
    bold = {name: tables.best({m.method.label: values[(m.method.label, name)] for m in result.measured}, name)
            for name in metrics}
    for m in result.measured:
        cells = []
        for name in metrics:
            c = m.cells[name]
            pm = "" if not math.isfinite(c.plus_minus) else f"±{fmt(c.plus_minus)}"
            detail = (f"reference ±{fmt(c.plus_minus_reference)}, repeats ±{fmt(c.plus_minus_repeats)}"
                      if math.isfinite(c.plus_minus_reference) else "")
            cells.append({"value": "undefined" if c.undefined else fmt(c.value), "pm": pm, "detail": detail,
                          "why": c.undefined or "", "best": bold[name] == m.method.label})
        cal = m.calibration
        rows.append({"method": m.method.label, "side": m.method.side, "spp": m.spp, "seconds": fmt(m.seconds),
                     "cells": cells,
                     "calibration": None if cal is None else
                     f"{fmt(cal.seconds_per_spp * 1e3)} ms/spp + {fmt(cal.overhead_s)} s"
                     + (" (from memo.json: an earlier run's)" if cal.reused else ""),
                     "note": tables.equal_time_note(m, p.equal_time)})
    return rows


def write(out, p, results, shown, rows, summary_rows, failures, prov, seconds, memo_ignored=()):
    pages.write_assets(out)
    env = pages.templates()
    env.filters["fmt"] = fmt
    scenes = []
    for r in results:
        s = shown[r.scene.label]
        scenes.append({"label": r.scene.label, "entry": r.scene.entry, "size": r.scene.size,
                       "reference": r.scene.reference.label, "noise": {k: fmt(v) for k, v in r.noise.items()},
                       "ignored": r.scene.ignored, "failed": r.failed, **s,
                       "notes": comparison.scene_notes(r.scene.spec) if r.scene.spec else [],
                       "rows": _scene_table(r, p.metrics, p)})
    summary = {}
    for row in summary_rows:
        summary.setdefault(row["method"], {})[row["metric"]] = row
    columns = list(p.metrics) + ["seconds"]
    # the best mean per column in bold among the methods that rendered every scene, as table.tex bolds it
    best = {c: tables.best_complete(summary_rows, c) for c in columns}
    html = env.get_template("research.html").render(
        p=p, scenes=scenes, failures=failures, summary=summary, columns=columns, best=best, prov=prov,
        metrics=[(m, METRICS[m].summary, METRICS[m].better) for m in p.metrics],
        date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), seconds=seconds,
        built=len(results), n_rows=len(rows), partial=tables.partial_methods(summary_rows),
        memo_ignored=list(memo_ignored))
    path = out / "index.html"
    with atomic.open_text(path) as f:
        f.write(html)
    return path
