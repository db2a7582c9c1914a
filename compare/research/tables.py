"""The report's numbers as tables: tidy rows, the summary across scenes, CSV, JSON and LaTeX.

- :func:`tidy`: one row per number, ``scene, method, metric, value, plus_minus, spp, seconds, note``
  (``value`` the mean over repeats, ``plus_minus`` both ± of :mod:`compare.research.measure`
  in quadrature; NaN where undefined; ``note`` empty, or why an ``--equal-time`` budget was not
  met: :func:`equal_time_note`); with ``--classes`` each method also has the rows ``share_CLASS``
  (the reference's share of that light path class) and ``missing_CLASS`` (the part of its missing
  light in that class, :func:`compare.studies.light_paths.split_missing` on its first repeat; ± NaN).
  ``tables.csv`` and ``tables.json`` hold exactly these
  rows; the JSON adds the two ± apart, the summary and the reference's noise.
- :func:`summary`: per method and metric over the scenes, the mean and the worst value (the
  largest of a lower-is-better metric, the smallest of a higher-is-better one, the farthest
  from 0 of missing energy) and its scene. A method that rendered fewer scenes than the others
  (one refused or failed) is ``complete: False``: its mean is over its own scenes, stated with its
  n, and it is never bolded against means over another set of scenes (:func:`best_complete`).
- :func:`latex`: a booktabs table, one row per method, one column per metric (and seconds),
  the best value of each column in bold (missing energy: the one closest to 0). ``table.tex`` is the summary's means; with more than
  one scene, ``table-SCENE.tex`` has each scene's values with their ±.
"""

from __future__ import annotations

import json
import math

from local_shading import atomic

from ..engine.util import json_safe
from ..engine import numbers
from ..metrics import METRICS
from ..sweep.results import _csv_text

__all__ = ["best", "better", "COLUMNS", "escape", "latex", "LATEX_SPECIAL", "scene_latex",
           "SIGNED", "summary", "summary_latex", "tidy", "uncertainty", "write_csv", "write_json",
           "write_latex"]

COLUMNS = ("scene", "method", "metric", "value", "plus_minus", "spp", "seconds", "note")
EQUAL_TIME_TOLERANCE = 0.10    # a render within 10 % of the equal time filled its budget
SIGNED = ("missing_energy",)   # 0 is best: missing light and added light are both errors
LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                 "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def equal_time_note(measured, equal_time: float | None) -> str:
    """Why ``measured`` (a :class:`measure.Measured`) did not get the equal time, or "" if it did.

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> equal_time_note(S(calibration=S(capped=True), spp=2048, seconds=7.0), 10)
    'equal time not met: capped by memory at 2048 spp (7 s of 10 s)'
    >>> equal_time_note(S(calibration=S(capped=False), spp=64, seconds=11.4), 10)
    'equal time not met: 11.4 s of 10 s'
    >>> equal_time_note(S(calibration=S(capped=False), spp=64, seconds=10.5), 10)
    ''
    """
    cal = getattr(measured, "calibration", None)
    if not equal_time or cal is None:
        return ""
    took = f"{measured.seconds:.3g} s of {equal_time:g} s"
    if cal.capped:
        return f"equal time not met: capped by memory at {measured.spp} spp ({took})"
    if abs(measured.seconds - equal_time) > EQUAL_TIME_TOLERANCE * equal_time:
        return f"equal time not met: {took}"
    return ""


def tidy(results, equal_time: float | None = None) -> list[dict]:
    """The tidy rows of every measured method of every scene (:class:`measure.SceneResult`\\ s)."""
    rows = []
    for result in results:
        for m in result.measured:
            note = equal_time_note(m, equal_time)
            for metric, c in m.cells.items():
                rows.append({"scene": result.scene.label, "method": m.method.label, "metric": metric,
                             "value": c.value, "plus_minus": c.plus_minus, "spp": m.spp, "seconds": m.seconds,
                             "note": note})
            split = getattr(result, "light_paths", {}).get(m.method.label)
            for name in (split.shares if split else ()):
                for metric, value in ((f"share_{name}", split.shares[name]), (f"missing_{name}", split.parts[name])):
                    rows.append({"scene": result.scene.label, "method": m.method.label, "metric": metric,
                                 "value": value, "plus_minus": float("nan"), "spp": m.spp, "seconds": m.seconds,
                                 "note": ""})
    return rows


def uncertainty(results) -> list[dict]:
    """The two ± of every tidy row, apart."""
    return [{"scene": r.scene.label, "method": m.method.label, "metric": metric,
             "plus_minus_reference": c.plus_minus_reference, "plus_minus_repeats": c.plus_minus_repeats,
             **({"undefined": c.undefined} if c.undefined else {})}
            for r in results for m in r.measured for metric, c in m.cells.items()]


def better(metric: str) -> str:
    """``lower`` or ``higher``: which way a column is better (seconds: lower)."""
    return METRICS[metric].better if metric in METRICS else "lower"


def best(values: dict, metric: str):
    """The key of ``values`` ({key: number}) with the best finite value, None if there is none."""
    finite = {k: v for k, v in values.items() if isinstance(v, (int, float)) and math.isfinite(v)}
    if not finite:
        return None
    return min(finite, key=lambda k: _badness(finite[k], metric))


def _badness(value: float, metric: str) -> float:
    """Larger is worse: the value (lower is better), its negative (higher is better), |value| (signed)."""
    if metric in SIGNED:
        return abs(value)
    return value if better(metric) == "lower" else -value


def summary(rows: list[dict]) -> list[dict]:
    """Per method and metric (``seconds`` included) over scenes: mean, worst, worst's scene, scenes
    (with a finite value), rendered (the method's scenes), of (every scene of the report), complete."""
    out = []
    every_scene = set(r["scene"] for r in rows)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    metrics = list(dict.fromkeys(r["metric"] for r in rows)) + ["seconds"]
    for method in methods:
        own = [r for r in rows if r["method"] == method]
        for metric in metrics:
            if metric == "seconds":
                per_scene = {r["scene"]: r["seconds"] for r in own}
            else:
                per_scene = {r["scene"]: r["value"] for r in own if r["metric"] == metric}
            finite = {s: v for s, v in per_scene.items() if math.isfinite(v)}
            if not per_scene:
                continue
            worst = max(finite, key=lambda k: _badness(finite[k], metric)) if finite else None
            rendered = {r["scene"] for r in own}
            out.append({"method": method, "metric": metric,
                        "mean": sum(finite.values()) / len(finite) if finite else math.nan,
                        "worst": finite[worst] if worst else math.nan, "worst_scene": worst,
                        "scenes": len(finite), "rendered": len(rendered), "of": len(every_scene),
                        "complete": rendered == every_scene})
    return out


def best_complete(summary_rows: list[dict], metric: str):
    """The method with the best mean of ``metric`` among those that rendered every scene (None if none):
    a mean over fewer scenes is not compared with means over all of them."""
    return best({r["method"]: r["mean"] for r in summary_rows if r["metric"] == metric and r["complete"]}, metric)


def partial_methods(summary_rows: list[dict]) -> dict:
    """{method: (scenes it rendered, scenes of the report)} for the methods that rendered fewer."""
    return {r["method"]: (r["rendered"], r["of"]) for r in summary_rows if not r["complete"]}


def write_csv(path, rows: list[dict]):
    with atomic.open_text(path) as f:
        f.write(_csv_text(list(COLUMNS), rows, True))
    return path


def write_json(path, rows, results, summary_rows, extra: dict):
    data = {"columns": list(COLUMNS), "rows": rows, "uncertainty": uncertainty(results),
            "summary": summary_rows,
            "reference_noise": {r.scene.label: r.noise for r in results}, **extra}
    with atomic.open_text(path) as f:
        json.dump(json_safe(data), f, indent=1)
    return path


def escape(text: str) -> str:
    """Text safe in LaTeX.

    >>> escape("delta_e2000 & 5%")
    'delta\\\\_e2000 \\\\& 5\\\\%'
    """
    return "".join(LATEX_SPECIAL.get(c, c) for c in str(text))


def latex(caption: str, methods: list, columns: list, values: dict, plus_minus: dict | None = None,
          partial: dict | None = None) -> str:
    """A booktabs table: ``values[(method, column)]`` (and ``plus_minus``), best per column bold
    among the methods not in ``partial`` ({method: (n, of)}: means over fewer scenes, labelled so)."""
    partial = partial or {}
    bold = {col: best({m: values.get((m, col), math.nan) for m in methods if m not in partial}, col)
            for col in columns}
    header = " & ".join(["method"] + [escape(c) + (r" $\downarrow$" if better(c) == "lower" else r" $\uparrow$")
                                      for c in columns])
    lines = [r"\begin{table}[t]", r"\centering", r"\begin{tabular}{l" + "r" * len(columns) + "}",
             r"\toprule", header + r" \\", r"\midrule"]
    for m in methods:
        cells = [escape(m) + (f" ({partial[m][0]} of {partial[m][1]} scenes)" if m in partial else "")]
        for col in columns:
            v = values.get((m, col), math.nan)
            text = numbers.latex(v)
            pm = (plus_minus or {}).get((m, col), math.nan)
            if math.isfinite(pm) and math.isfinite(v):
                text += rf" $\pm$ {numbers.latex(pm)}"
            cells.append(rf"\textbf{{{text}}}" if bold[col] == m else text)
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", rf"\caption{{{escape(caption)}}}", r"\end{table}", ""]
    return "\n".join(lines)


def write_latex(path, caption, methods, columns, values, plus_minus=None, partial=None):
    with atomic.open_text(path) as f:
        f.write(latex(caption, methods, columns, values, plus_minus, partial))
    return path


def summary_latex(summary_rows: list[dict]) -> tuple[list, list, dict, None, dict]:
    """(methods, columns, {(method, column): mean}, no ±, partial methods) of the summary, for :func:`latex`."""
    methods = list(dict.fromkeys(r["method"] for r in summary_rows))
    columns = list(dict.fromkeys(r["metric"] for r in summary_rows))
    return (methods, columns, {(r["method"], r["metric"]): r["mean"] for r in summary_rows}, None,
            partial_methods(summary_rows))


def scene_latex(rows: list[dict], scene: str) -> tuple[list, list, dict, dict]:
    """(methods, columns, values, ±) of one scene's tidy rows, for :func:`latex`."""
    own = [r for r in rows if r["scene"] == scene]
    methods = list(dict.fromkeys(r["method"] for r in own))
    columns = list(dict.fromkeys(r["metric"] for r in own)) + ["seconds"]
    values = {(r["method"], r["metric"]): r["value"] for r in own}
    values.update({(r["method"], "seconds"): r["seconds"] for r in own})
    return methods, columns, values, {(r["method"], r["metric"]): r["plus_minus"] for r in own}
