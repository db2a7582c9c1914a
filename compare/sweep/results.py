"""A sweep's tidy table on disk: appended task by task, resumable after any kill, summarised.

``results.csv`` has one row per scene × point × repeat × method × metric (pandas reads it as
is). A finished task's rows are appended in one ``write`` to a file opened ``O_APPEND``, so a
kill — SIGKILL included — leaves whole tasks and at most one torn last line. On resume
:meth:`Results.open` keeps exactly the tasks whose rows are all there (dropping a torn line
and a partial task, by an atomic rewrite) and reports them done; at the end :meth:`finish`
rewrites the table in canonical order, so a resumed sweep's table equals an uninterrupted
one's. ``summary.csv``: per point, method and metric over the repeats, the mean and a 95 %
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
from ..pages import numbers

__all__ = ["cell", "columns", "read_table", "Results", "summarise", "t975", "TAIL", "write_summary"]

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


cell = numbers.csv      # a CSV cell at full precision: the CSV rule of compare.pages.numbers


def _csv_text(header: list, rows: list[dict], with_header: bool) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if with_header:
        writer.writerow(header)
    for r in rows:
        writer.writerow([r[c] if isinstance(r[c], str) else cell(r[c]) for c in header])
    return buffer.getvalue()


class Results:
    """``results.csv`` of one sweep: ``pairs`` are the (method, metric) pairs a task writes."""

    def __init__(self, path, keys, pairs):
        self.path = Path(path)
        self.header = columns(keys)
        self.pairs = [tuple(p) for p in pairs]

    @staticmethod
    def task_of(r: dict) -> tuple:
        return (r["scene"], int(r["point"]), int(r["repeat"]))

    def read(self) -> list[dict]:
        """The rows of whole tasks (strings, as written); a torn last line and partial tasks are left out."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return []
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read {self.path}: {getattr(exc, 'strerror', None) or exc}") from None
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]           # a line torn by a kill
        lines = list(csv.reader(io.StringIO(text)))
        if not lines:
            return []
        if lines[0] != self.header:
            raise InputError(f"{self.path} holds another table (its columns: {', '.join(lines[0][:8])}...); "
                             "give this sweep another --out")
        by_task: dict = {}
        for values in lines[1:]:
            if len(values) != len(self.header):
                continue
            r = dict(zip(self.header, values))
            try:
                by_task.setdefault(self.task_of(r), []).append(r)
            except ValueError:
                continue
        rows = []
        for task_rows in by_task.values():
            if sorted((r["method"], r["metric"]) for r in task_rows) == sorted(self.pairs):
                rows += task_rows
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
