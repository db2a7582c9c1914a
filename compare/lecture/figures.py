"""Matplotlib figures for the page and for slides: labelled image strips and measured plots.

Every writer saves a PNG (the page shows it) and an SVG (vector, for slides) atomically
and returns both paths. Image panels are drawn with nearest-neighbour sampling, so the
pixels stay the renderer's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from local_shading import atomic

from ..image.plots import figure_digest, pyplot
from ..metrics import memo
from .model import Figure

__all__ = ["bars", "colourbar_map", "irradiance", "loglog", "plot_figure", "save", "signed_colour", "spectra",
           "strip", "tone_curves"]


def plot_figure(ctx, figure_id: str, title: str, png: Path, caption: str = "", alt: str = "") -> Figure:
    """The page's figure of a plot file: ``png`` (drawn by one of the writers here, or by
    :mod:`compare.lecture.diagrams`) with its SVG beside it for slides, no wipe tool."""
    png = Path(png)
    return Figure(figure_id, title, plot=ctx.rel(png), plot_svg=ctx.rel(png.with_suffix(".svg")), compare=False,
                  caption=caption, alt=alt)


def save(fig, png: Path, formats=("svg",), dpi: int = 150) -> list[Path]:
    """``fig`` as ``png`` (at ``dpi``) and beside it in each of ``formats``; the figure is closed. Inside the store's memo
    (:func:`compare.metrics.memo.drawn`, open while the report builds) a figure whose content
    (:func:`compare.image.plots.figure_digest`) drew these files before, still there unchanged, is not drawn again."""
    png = Path(png)
    try:
        content = figure_digest(fig)
        if content is None:
            return _draw(fig, png, formats, dpi)
        return memo.drawn(png.parent, "lecture figure", (content, png.name, dpi, *formats),
                          lambda: _draw(fig, png, formats, dpi))
    finally:
        pyplot().close(fig)


def _draw(fig, png: Path, formats, dpi: int) -> list[Path]:
    out = []
    for suffix in ("png", *formats):
        path = png.with_suffix("." + suffix)
        with atomic.target(path) as tmp:
            fig.savefig(tmp, dpi=dpi if suffix == "png" else None, bbox_inches="tight", format=suffix)
        out.append(path)
    return out


def strip(png: Path, images: list, labels: list, details: list | None = None, title: str = "",
          caption: str = "", columns: int | None = None, formats=("svg",)) -> list[Path]:
    """Images (PNG paths or sRGB arrays) in a row or grid, each with its label burned in above and
    its details (spp, seconds, parameters) below; the caption under the whole figure."""
    import matplotlib.image     # heavy (~0.4 s to import): only when a figure is drawn
    plt = pyplot()
    pictures = [matplotlib.image.imread(str(i)) if isinstance(i, (str, Path)) else i for i in images]
    count = len(pictures)
    columns = columns or count
    rows = -(-count // columns)
    h, w = pictures[0].shape[:2]
    panel_w = 3.2
    fig, axes = plt.subplots(rows, columns, figsize=(panel_w * columns, panel_w * h / w * rows + 0.9 * rows),
                             squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for i, picture in enumerate(pictures):
        ax = axes.flat[i]
        ax.imshow(picture, interpolation="nearest")
        ax.set_title(labels[i], fontsize=11, fontweight="bold")
        if details and details[i]:
            ax.text(0.5, -0.03, details[i], transform=ax.transAxes, ha="center", va="top", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=13)
    if caption:
        fig.text(0.5, -0.02, caption, ha="center", va="top", fontsize=9, wrap=True)
    fig.tight_layout()
    return save(fig, png, formats)


def loglog(png: Path, series: list, xlabel: str, ylabel: str, title: str = "", references=(),
           formats=("svg",)) -> list[Path]:
    """Log-log lines: ``series`` = [(label, xs, ys)] or [(label, xs, ys, style)] (a matplotlib format:
    ``"s"`` draws points only), ``references`` = [(label, xs, ys)] dashed."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, xs, ys, *style in series:
        ax.loglog(xs, ys, style[0] if style else "o-", label=label)
    for label, xs, ys in references:
        ax.loglog(xs, ys, "--", color="0.4", label=label)
    ax.set_xlabel(xlabel, fontsize=11)
    ax.set_ylabel(ylabel, fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9)
    if title:
        ax.set_title(title, fontsize=11)
    return save(fig, png, formats)


def irradiance(png: Path, distance: tuple, angle: tuple, formats=("svg",)) -> list[Path]:
    """Two panels: measured E·(normalisation) against d with 1/d², and against θ with cos θ.

    ``distance`` = (d, E/E(d0)), ``angle`` = (θ in degrees, E d² / I)."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    d, e = distance
    dd = np.linspace(min(d), max(d), 100)
    a.loglog(d, e, "o", ms=7, label="measured (local, lit-plane)")
    a.loglog(dd, (d[0] / dd) ** 2, "-", color="0.3", label="1/d²")
    a.set_xlabel("distance d of the light (height above the plane)", fontsize=10)
    a.set_ylabel("irradiance E, relative to E(d₀)", fontsize=10)
    # plain ticks at the measured heights and at (d₀/d)² (log axes' default 6×10⁻¹ labels collide)
    a.set_xticks(list(d), [f"{x:g}" for x in d])
    a.set_yticks([(d[0] / x) ** 2 for x in d], [_fraction((d[0] / x) ** 2) for x in d])
    a.minorticks_off()
    a.legend(fontsize=9)
    a.grid(True, which="both", alpha=0.3)
    theta, ratio = angle
    tt = np.linspace(0, max(theta), 100)
    b.plot(theta, ratio, "o", ms=4, label="measured E·d²/I")
    b.plot(tt, np.cos(np.radians(tt)), "-", color="0.3", label="cos θ")
    b.set_xlabel("angle θ between the normal and the light (degrees)", fontsize=10)
    b.set_ylabel("E · d² / I", fontsize=10)
    b.legend(fontsize=9)
    b.grid(True, alpha=0.3)
    return save(fig, png, formats)


def _fraction(value: float) -> str:
    """``value`` as 1/k when k is a whole number (1/4, 1/16), else as a plain number."""
    k = 1.0 / value if value else 0.0
    return "1" if abs(value - 1) < 1e-9 else f"1/{k:.0f}" if value < 1 and abs(k - round(k)) < 1e-9 else f"{value:g}"


def spectra(png: Path, surfaces: dict, lamps: dict, marks=(), formats=("svg",)) -> list[Path]:
    """Two panels against wavelength: ``surfaces`` = {label: reflectance} (colour-science
    SpectralDistributions) on a 0–1 axis, and ``lamps`` = {label: SPD}, each divided by its maximum
    (relative power); ``marks`` = [(nm, label)] drawn as vertical lines on both."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    for name, sd in surfaces.items():
        a.plot(sd.wavelengths, sd.values, lw=2, label=name)
    a.set_ylim(0, 1.05)
    a.set_ylabel("reflectance", fontsize=10)
    for name, sd in lamps.items():
        # a line lamp (most of its power in a few nm) drawn thick and on top: a spike of another lamp hides it
        narrow = np.sum(sd.values > 0.5 * sd.values.max()) < 0.02 * sd.values.size
        b.plot(sd.wavelengths, sd.values / sd.values.max(), lw=2.5 if narrow else 1.5, label=name,
               zorder=3 if narrow else 2, ls="--" if narrow else "-")
    b.set_ylabel("relative spectral power (each lamp's peak = 1)", fontsize=10)
    for ax in (a, b):
        for nm, text in marks:
            ax.axvline(nm, color="0.5", lw=0.8, ls=":")
            ax.text(nm, 1.02, text, rotation=90, fontsize=7, ha="right", va="top", color="0.35")
        ax.set_xlabel("wavelength λ (nm)", fontsize=10)
        ax.grid(True, alpha=0.3)
        # below the axes, out of the data (inside it covered FL2's and HP1's curves between 450 and 600 nm)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    return save(fig, png, formats)


def tone_curves(png: Path, curves: dict, marks=(), formats=("svg",)) -> list[Path]:
    """Each tone curve as a curve: radiance (times 2^EV, log axis) → linear display value in [0, 1].
    ``curves`` = {name: function}; ``marks`` = [(radiance, label)] drawn as vertical lines (a scene's
    percentiles, so that the reader sees where its pixels fall on the curves)."""
    plt = pyplot()
    x = np.logspace(-2, 2, 400)
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for name, curve in curves.items():
        ax.semilogx(x, curve(x), label=name, lw=2)
    for value, text in marks:
        ax.axvline(value, color="0.6", lw=0.8, ls=":")
        ax.text(value, 1.02, text, rotation=90, fontsize=7, ha="center", va="bottom", color="0.35")
    ax.set_xlabel("radiance × 2^EV (log scale)", fontsize=10)
    ax.set_ylabel("display value (linear, before sRGB)", fontsize=10)
    ax.set_ylim(0, 1.05)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9, loc="upper left")
    return save(fig, png, formats)


def bars(png: Path, labels: list, values: list, ylabel: str, title: str = "", formats=("svg",)) -> list[Path]:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    ax.bar(range(len(values)), values, color="#3b6ea8")
    ax.set_xticks(range(len(values)), labels, fontsize=9)
    for i, v in enumerate(values):
        ax.text(i, v, f"{v:.1f}", ha="center", va="bottom", fontsize=9)
    ax.set_ylabel(ylabel, fontsize=10)
    if title:
        ax.set_title(title, fontsize=11)
    return save(fig, png, formats)


def colourbar_map(png: Path, values: np.ndarray, label: str, cmap: str, vmin: float, vmax: float,
                  title: str = "", formats=("svg",)) -> list[Path]:
    """A false-colour map with a legible, labelled colour bar."""
    plt = pyplot()
    h, w = values.shape[:2]
    fig, ax = plt.subplots(figsize=(5.5, 5.0 * h / w + 0.6))
    im = ax.imshow(values, cmap=cmap, vmin=vmin, vmax=vmax, interpolation="nearest")
    ax.axis("off")
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
    bar.set_label(label, fontsize=11)
    bar.ax.tick_params(labelsize=10)
    if title:
        ax.set_title(title, fontsize=11)
    return save(fig, png, formats)


def signed_colour(reference: np.ndarray, test: np.ndarray, exposure: float = 0.0) -> tuple:
    """Signed error that keeps colour: (test − reference) per channel, shown as 0.5 + diff/(2 limit)
    in each channel, so a missing red bounce shows cyan-ish (red too low) and a grey miss stays grey.
    Returns (sRGB-like display array in [0, 1], limit)."""
    diff = np.nan_to_num(np.asarray(test, np.float64) - reference) * 2.0 ** exposure
    limit = float(np.percentile(np.abs(diff), 99.0)) or 1e-6
    return np.clip(0.5 + diff / (2.0 * limit), 0.0, 1.0), limit
