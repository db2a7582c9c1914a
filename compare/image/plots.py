"""Every figure lightgap draws, with matplotlib's file-only backend: maps, ladders, curves.

- :func:`map_png`, :func:`signed_png`: a false-colour HxW map with a labelled colour bar
  (the error maps of :mod:`compare.metrics.maps`);
- :func:`ladder_png`: the light each bounce adds, as bars (the report's bounce ladder);
- :func:`convergence_png`: error against spp and seconds, log-log (``lightgap converge``).

A sweep's plots are :mod:`compare.sweep.plots`'.

Each writes its PNG atomically (:mod:`local_shading.atomic`) and closes the figure. Every module that
draws takes matplotlib from :func:`pyplot`.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from local_shading import atomic

__all__ = ["convergence_png", "DIRECT_COLOUR", "DPI", "INDIRECT_COLOUR", "ladder_png", "map_png", "pyplot",
           "save_figure", "SIGNED_PERCENTILE", "signed_png"]

DPI = 100
SIGNED_PERCENTILE = 98.0       # the signed map's colour range: robust to a few emitter-edge pixels
DIRECT_COLOUR, INDIRECT_COLOUR = "#3b6ea8", "#d08c2b"


@functools.cache
def pyplot():
    """matplotlib's ``pyplot`` on its file-only backend (``Agg``: no display is needed or opened).

    Imported on first use, not with :mod:`compare`: pyplot is half a second of every ``lightgap``
    command's start-up, and most commands draw nothing.
    """
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt     # heavy (~0.4 s to import): only when a figure is drawn
    return plt


def save_figure(fig, path, formats=("png",)) -> Path:
    """Save a matplotlib figure as PNG at ``path`` (and, with ``formats``, e.g. a PDF beside it:
    the same name with the other formats' suffixes), atomically, and release it."""
    path = Path(path)
    try:
        for fmt in formats:
            with atomic.target(path if fmt == formats[0] else path.with_suffix(f".{fmt}")) as tmp:
                fig.savefig(tmp, dpi=DPI, bbox_inches="tight", format=fmt)
    finally:
        pyplot().close(fig)
    return path


def map_png(path, values: np.ndarray, title: str, label: str, cmap: str = "viridis",
            vmin=None, vmax=None) -> Path:
    """A false-colour PNG of an HxW map with a colour bar labelled ``label``."""
    h, w = values.shape
    longest = max(h, w)
    fig, ax = pyplot().subplots(figsize=(max(3.0, 4.0 * w / longest) + 1.0, max(3.0, 4.0 * h / longest)))
    im = ax.imshow(values, cmap=cmap, vmin=vmin, vmax=vmax, interpolation="nearest")
    ax.set_title(title, fontsize=10)
    ax.axis("off")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04).set_label(label)
    return save_figure(fig, path)


def signed_png(path, values: np.ndarray, title: str) -> Path:
    """Signed map: blue = too dark, red = too bright, symmetric about 0."""
    limit = float(np.percentile(np.abs(values), SIGNED_PERCENTILE)) or 1e-6
    return map_png(path, values, title, "Y(test) − Y(reference)", "RdBu_r", -limit, limit)


def ladder_png(path, rows: list, title: str) -> Path:
    """Bars of the share of the total light each path length adds (rows of
    :func:`compare.studies.analysis.bounce_ladder`); depth 2, direct light, in its own colour, and
    depth 1, the lamp alone (the emission the camera sees), in grey."""
    depths = [r["depth"] for r in rows]
    energies = [r["energy"] for r in rows]
    total = energies[-1] or 1.0
    fig, ax = pyplot().subplots(figsize=(4.2, 2.6))
    previous = 0.0
    for depth, energy in zip(depths, energies):
        colour = "0.55" if depth == 1 else DIRECT_COLOUR if depth == 2 else INDIRECT_COLOUR
        ax.bar(depth, (energy - previous) / total * 100, color=colour)
        previous = energy
    ax.set_xlabel("path length (max_depth); 1 = the lamp alone, 2 = + direct light"
                  if depths and depths[0] == 1 else "path length (max_depth); 2 = direct light only")
    ax.set_ylabel("% of the total light added")
    ax.set_title(title, fontsize=9)
    ax.set_xticks(depths)
    return save_figure(fig, path)


def convergence_png(path, results: list, title: str) -> Path:
    """Log-log error against spp and against seconds, one line per method, fitted slopes in the legend."""
    fig, axes = pyplot().subplots(1, 2, figsize=(8.5, 3.2))
    for r in results:
        spp = [row["spp"] for row in r["rows"]]
        seconds = [max(row["seconds"], 1e-6) for row in r["rows"]]
        error = [row["error"] for row in r["rows"]]
        axes[0].loglog(spp, error, "o-", label=f"{r['method']} (slope {r['slope_spp']:.2f})")
        axes[1].loglog(seconds, error, "o-", label=f"{r['method']} (slope {r['slope_seconds']:.2f})")
    axes[0].set_xlabel("samples per pixel")
    axes[1].set_xlabel("seconds")
    for ax in axes:
        ax.set_ylabel(results[0]["metric"].upper() + " against the reference")
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)
