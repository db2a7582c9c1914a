"""How lightgap writes a number, one rule per purpose.

============  ==============================  =========================================================
purpose       function                        rule
============  ==============================  =========================================================
table cell    :func:`cell`                    4 significant digits; NaN ``—`` (undefined), ±∞ as ``∞``
                                              and ``−∞``; booleans ``true``/``false``; an RGB triple
                                              ``r,g,b`` (``%g``); text as it is. Pages, the terminal
                                              tables of ``lightgap compare``/``sweep`` alike.
page text     :func:`text`                    a number inside a sentence: 3 significant digits (a
                                              sentence states a size, the table beside it the value);
                                              NaN and ±∞ as :func:`cell`.
LaTeX         :func:`latex`                   4 significant digits; NaN ``--``, ±∞ ``$\\infty$``.
CSV           :func:`csv`                     full precision: ``repr`` of the float, so a reader gets the
                                              very number back; NaN ``nan``, ±∞ ``inf``/``-inf``; lists
                                              as JSON.
============  ==============================  =========================================================

JSON files are written by :mod:`json` from the floats themselves (:func:`compare.engine.util.json_safe`),
never through these functions.

>>> cell(0.123456), cell(float("nan")), cell(float("-inf")), cell(True), cell((0.5, 0.25, 1.0))
('0.1235', '—', '−∞', 'true', '0.5,0.25,1')
>>> text(2.71828), text(float("inf"))
('2.72', '∞')
>>> latex(1234567.0), latex(float("nan")), latex(float("inf"))
('1.235e+06', '--', '$\\\\infty$')
>>> csv(0.1 + 0.2), csv(float("nan")), csv([1, 2])
('0.30000000000000004', 'nan', '[1, 2]')
"""

from __future__ import annotations

import json
import math

__all__ = ["cell", "csv", "format_table", "latex", "text", "UNDEFINED"]

UNDEFINED = "—"          # a NaN on a page: the metric is undefined there (metrics.Undefined says why)


def _finite(value: float, digits: int, infinity: str, minus_infinity: str, undefined: str) -> str:
    if math.isnan(value):
        return undefined
    if math.isinf(value):
        return infinity if value > 0 else minus_infinity
    return f"{value:.{digits}g}"


def cell(value) -> str:
    """A table cell (HTML page or terminal): see the module's table."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return _finite(float(value), 4, "∞", "−∞", UNDEFINED)
    if isinstance(value, (list, tuple)):
        return ",".join(f"{x:g}" for x in value)
    return str(value)


def text(value, digits: int = 3) -> str:
    """A number inside a sentence on a page (``digits`` significant digits where the sentence needs more)."""
    return _finite(float(value), digits, "∞", "−∞", UNDEFINED)


def latex(value) -> str:
    """A number in a LaTeX table cell."""
    return _finite(float(value), 4, r"$\infty$", r"$-\infty$", "--")


def csv(value) -> str:
    """A value in a CSV file, at full precision."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


def format_table(columns: list, rows: list) -> str:
    """An aligned text table: a header line and one line per row (each a list of cells).

    >>> print(format_table(["metric", "value"], [["relmse", 0.012345], ["flip", float("nan")]]))
    metric  value
    relmse  0.01235
    flip    —
    """
    cells = [[cell(v) for v in row] for row in rows]
    widths = [max(len(str(c)), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(columns, widths))]
    lines += ["  ".join(x.ljust(w) for x, w in zip(row, widths)) for row in cells]
    return "\n".join(line.rstrip() for line in lines)
