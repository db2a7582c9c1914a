"""The lecture's formulas typeset offline: matplotlib mathtext to SVG, no network, no TeX.

``svg(latex)`` returns the SVG text of one formula; the report writes it beside the
section's figures, so the page shows the formula without MathJax or a CDN. The picture
carries its source as text — ``<title>`` and ``aria-label`` (read aloud), ``data-tex`` (the
page copies it on a click) — and :func:`tex_of` reads it back for the page's visible
``<code>`` line, which a reader can search and select.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import html
import io
import re
from pathlib import Path

from local_shading import atomic

__all__ = ["svg", "tex_of"]


@functools.lru_cache(maxsize=None)
def svg(tex: str, size: float = 15.0) -> str:
    """SVG of ``tex`` (mathtext syntax, one line, without the surrounding $), typeset once per machine: kept
    in lightgap's cache folder (``formulas/``) under a digest of the source, the size, this module and
    matplotlib's version and settings, so a warm report typesets nothing (~50 ms a formula)."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    key = hashlib.blake2b(repr((tex, size, matplotlib.__version__, sorted(matplotlib.rcParams.items()))).encode()
                          + Path(__file__).read_bytes(), digest_size=20).hexdigest()
    kept = _folder() / f"{key}.svg"
    with contextlib.suppress(OSError, UnicodeDecodeError):
        return kept.read_text(encoding="utf-8")
    text = _typeset(tex, size)
    with contextlib.suppress(OSError):
        with atomic.open_text(kept) as f:
            f.write(text)
    return text


def _folder() -> Path:
    from local_shading.backend import cache_dir
    return cache_dir() / "formulas"


def _typeset(tex: str, size: float) -> str:
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    from matplotlib.figure import Figure     # heavy (~0.4 s to import): only when a figure is drawn
    fig = Figure(figsize=(0.01, 0.01))
    fig.text(0, 0, f"${tex}$", fontsize=size)
    buffer = io.StringIO()
    matplotlib.rcParams["svg.fonttype"] = "path"      # glyphs as paths: no font needed in the browser
    fig.savefig(buffer, format="svg", bbox_inches="tight", pad_inches=0.04, transparent=True)
    text = buffer.getvalue()
    text = text[text.index("<svg"):]
    source = html.escape(tex, quote=True)
    opening = text.index(">", text.index("<svg")) + 1
    head = text[:opening - 1].rstrip("/")
    return (f'{head} role="img" aria-label="{source}" data-tex="{source}">'
            f"<title>{source}</title>{text[opening:]}")


def tex_of(svg_text: str) -> str:
    r"""The TeX source an :func:`svg` picture carries (its ``data-tex``), unescaped; "" if none.

    Examples
    --------
    >>> tex_of(svg(r"R = 2N(N\cdot L) - L"))
    'R = 2N(N\\cdot L) - L'
    """
    found = re.search(r'data-tex="([^"]*)"', svg_text)
    return html.unescape(found.group(1)) if found else ""
