"""The lecture's formulas typeset offline: matplotlib mathtext to SVG, no network, no TeX.

``svg(latex)`` returns the SVG text of one formula; the report writes it beside the
section's figures, so the page shows the formula without MathJax or a CDN.
"""

from __future__ import annotations

import functools
import io

__all__ = ["svg"]


@functools.lru_cache(maxsize=None)
def svg(tex: str, size: float = 15.0) -> str:
    """SVG of ``tex`` (mathtext syntax, one line, without the surrounding $)."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    from matplotlib.figure import Figure     # heavy (~0.4 s to import): only when a figure is drawn
    fig = Figure(figsize=(0.01, 0.01))
    fig.text(0, 0, f"${tex}$", fontsize=size)
    buffer = io.StringIO()
    matplotlib.rcParams["svg.fonttype"] = "path"      # glyphs as paths: no font needed in the browser
    fig.savefig(buffer, format="svg", bbox_inches="tight", pad_inches=0.04, transparent=True)
    text = buffer.getvalue()
    return text[text.index("<svg"):]
