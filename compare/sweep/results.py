"""A sweep's tidy table on disk: appended task by task, resumable after any kill, summarised.

``results.csv`` has one row per scene × point × repeat × method × metric (pandas reads it as
is). A finished task's rows are appended in one ``write`` to a file opened ``O_APPEND``, so a
kill — SIGKILL included — leaves whole tasks and at most one torn last line. On resume
:meth:`Results.open` keeps exactly the tasks whose rows are all there (dropping a torn line
and a partial task, by an atomic rewrite) and reports them done; at the end :meth:`finish`
rewrites the table in canonical order, so a resumed sweep's table equals an uninterrupted
one's. A tampered table is repaired, not trusted: given the sweep's ``expected`` tasks, a row
of a task the sweep does not have (point 99, another scene), whose seed, swept values or spp
differ from its task's, or whose value is not a number is dropped (its task runs again), a
pair written twice counts once; :attr:`Results.dropped` says how many and the first reason.
``summary.csv``: per point, method and metric over the repeats, the mean and a 95 %
confidence interval (Student's t).
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from local_shading import atomic
from local_shading.errors import InputError
from ..engine import numbers

__all__ = ["cell", "columns", "expected_cells", "read_table", "record_fault", "Results", "summarise",
           "SUMMARY_COLUMNS", "t975", "TAIL", "write_summary"]

SUMMARY_COLUMNS = ("scene", "point", "method", "metric", "n", "mean", "std", "ci95_low", "ci95_high")
TAIL = ("method", "metric", "value", "spp", "ref_spp", "seconds", "render_key", "variant", "lightgap",
        "mitsuba", "drjit")


def t975(df: int) -> float:
    """The 97.5 % quantile of Student's t with ``df`` degrees of freedom (a two-sided 95 % interval).

    >>> round(t975(2), 6)
    4.302653
    """
    from scipy.stats import t     # heavy (~0.3 s): only when a summary is computed
    return float(t.ppf(0.975, df))


def columns(keys) -> list[str]:
    return ["scene", "point", "repeat", "seed", *keys, *TAIL]


cell = numbers.csv      # a CSV cell at full precision: the CSV rule of compare.engine.numbers


def _csv_text(header: list, rows: list[dict], with_header: bool) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if with_header:
        writer.writerow(header)
    for r in rows:
        writer.writerow([r[c] if isinstance(r[c], str) else cell(r[c]) for c in header])
    return buffer.getvalue()


def _texts(value) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def record_fault(record) -> str | None:
    """Why ``record`` (a parsed ``sweep.json``) is not a sweep's record, or None: its ``spec`` must
    have the shape :meth:`Spec.as_dict` writes, its ``kinds`` be a table of texts."""
    if not isinstance(record, dict):
        return "not a JSON object"
    spec = record.get("spec")
    if not isinstance(spec, dict):
        return f"its 'spec' is {type(spec).__name__}, not a table"
    for field in ("scenes", "methods", "metrics"):
        if not _texts(spec.get(field)):
            return f"its spec's {field!r} is not a list of texts"
    axes = spec.get("axes")
    if not isinstance(axes, list) or not all(isinstance(a, dict) and a and all(isinstance(v, list) for v in a.values())
                                             for a in axes):
        return "its spec's 'axes' is not a list of tables of value lists"
    for field in ("spp", "ref_spp", "seed", "repeats"):
        if not _whole(spec.get(field)):
            return f"its spec's {field!r} is not a whole number"
    kinds = record.get("kinds", {})
    if not isinstance(kinds, dict) or not all(isinstance(v, str) for v in kinds.values()):
        return "its 'kinds' is not a table of texts"
    return None


def expected_cells(spec, all_tasks) -> dict:
    """What each task's rows must hold, as written: ``{(scene, point, repeat): {column: text}}``."""
    out = {}
    for t in all_tasks:
        cells = {"seed": cell(t.seed), **{k: cell(v) for k, v in t.columns.items()},
                 "spp": cell(spec.spp), "ref_spp": cell(spec.ref_spp)}
        out[(spec.scenes[t.scene_index], str(t.point), str(t.repeat))] = cells
    return out


def _row_fault(r: dict, expected: dict | None, pairs: set) -> str | None:
    """Why row ``r`` does not belong to the sweep (None: it does)."""
    if (r["method"], r["metric"]) not in pairs:
        return f"method {r['method'][:40]!r} and metric {r['metric'][:40]!r} are not measured by this sweep"
    try:
        float(r["value"])
    except ValueError:
        return f"the value {r['value'][:40]!r} is not a number"
    if expected is None:
        return None
    cells = expected.get((r["scene"], r["point"], r["repeat"]))
    if cells is None:
        return (f"scene {r['scene'][:60]!r}, point {r['point'][:20]!r}, repeat {r['repeat'][:20]!r} is not a "
                "task of this sweep")
    for column, text in cells.items():
        if r[column] != text:
            return f"{column} is {r[column][:40]!r} where point {r['point']} repeat {r['repeat']} has {text!r}"
    return None


class Results:
    """``results.csv`` of one sweep: ``pairs`` are the (method, metric) pairs a task writes;
    ``expected`` (:func:`expected_cells`) what each task's rows hold (None: not checked)."""

    def __init__(self, path, keys, pairs, expected: dict | None = None):
        self.path = Path(path)
        self.header = columns(keys)
        self.pairs = [tuple(p) for p in pairs]
        self.expected = expected
        self.dropped = (0, None)          # rows left out by the last read, and the first reason

    @staticmethod
    def task_of(r: dict) -> tuple:
        return (r["scene"], int(r["point"]), int(r["repeat"]))

    def read(self) -> list[dict]:
        """The rows of whole tasks (strings, as written), each pair once, in the order of ``pairs``; a torn
        last line, partial tasks and rows that do not belong (see the module doc) are left out."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return []
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read {self.path}: {getattr(exc, 'strerror', None) or exc}") from None
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]           # a line torn by a kill
        try:
            lines = list(csv.reader(io.StringIO(text)))
        except csv.Error as exc:
            raise InputError(f"{self.path} is not a sweep's table ({exc}); give this sweep another --out") from None
        if not lines:
            return []
        if lines[0] != self.header:
            found = " ".join(", ".join(lines[0][:8]).split())[:200]
            raise InputError(f"{self.path} holds another table (its columns: {found}...); "
                             "give this sweep another --out")
        by_task: dict = {}
        pairs, dropped, reason = set(self.pairs), 0, None
        for values in lines[1:]:
            if len(values) != len(self.header):          # (a torn last line was cut above: tampered)
                dropped, reason = dropped + 1, reason or f"a row has {len(values)} cells, not {len(self.header)}"
                continue
            r = dict(zip(self.header, values))
            fault = _row_fault(r, self.expected, pairs)
            if fault is None:
                try:
                    task = by_task.setdefault(self.task_of(r), {})
                except ValueError:
                    fault = f"point {r['point'][:20]!r} or repeat {r['repeat'][:20]!r} is not a whole number"
                else:
                    task.setdefault((r["method"], r["metric"]), r)      # a pair written twice counts once
            if fault is not None:
                dropped, reason = dropped + 1, reason or fault
        rows = []
        for task_rows in by_task.values():
            if len(task_rows) == len(pairs):
                rows += [task_rows[p] for p in self.pairs]
        self.dropped = (dropped, reason)
        return rows

    def open(self) -> set:
        """Prepare the file for appending; returns the tasks already complete in it."""
        rows = self.read()
        existing = self.path.exists() and self.path.stat().st_size > 0
        clean = _csv_text(self.header, rows, True)
        if not existing or self.path.read_text(encoding="utf-8") != clean:
            with atomic.open_text(self.path) as f:
                f.write(clean)
        return {self.task_of(r) for r in rows}

    def append(self, rows: list[dict]) -> None:
        """Append one task's rows in a single write (whole tasks survive any kill)."""
        data = _csv_text(self.header, rows, False).encode("utf-8")
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            written = os.write(fd, data)
            while written < len(data):                   # a short write: finish it
                written += os.write(fd, data[written:])
        finally:
            os.close(fd)

    def finish(self, scene_order: list) -> list[dict]:
        """Rewrite the table in canonical order (scene, point, repeat, method, metric); returns its rows."""
        rows = self.read()
        pair_index = {p: i for i, p in enumerate(self.pairs)}
        scene_index = {s: i for i, s in enumerate(scene_order)}
        rows.sort(key=lambda r: (scene_index.get(r["scene"], len(scene_index)), int(r["point"]),
                                 int(r["repeat"]), pair_index[(r["method"], r["metric"])]))
        with atomic.open_text(self.path) as f:
            f.write(_csv_text(self.header, rows, True))
        return rows


def summarise(rows: list[dict], keys: list) -> list[dict]:
    """Per scene, point, method and metric: n repeats, mean, standard deviation, 95 % interval."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["scene"], int(r["point"]), r["method"], r["metric"]), []).append(r)
    out = []
    for (scene, point, method, metric), members in groups.items():
        values = [float(m["value"]) for m in members]
        n = len(values)
        mean = sum(values) / n
        std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else float("nan")
        half = t975(n - 1) * std / math.sqrt(n) if n > 1 else float("nan")
        out.append({"scene": scene, "point": point, **{k: members[0][k] for k in keys}, "method": method,
                    "metric": metric, "n": n, "mean": mean, "std": std, "ci95_low": mean - half,
                    "ci95_high": mean + half})
    return out


def write_summary(path, summary: list[dict], keys: list) -> Path:
    header = ["scene", "point", *keys, "method", "metric", "n", "mean", "std", "ci95_low", "ci95_high"]
    with atomic.open_text(path) as f:
        f.write(_csv_text(header, summary, True))
    return Path(path)


def read_table(path) -> list[dict]:
    """Any of a sweep's CSV files as a list of dicts of strings."""
    with open(path, encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))
