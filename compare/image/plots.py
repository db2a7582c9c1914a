"""Every figure lightgap draws: maps (with Pillow), ladders and curves (with matplotlib's file-only backend).

- :func:`map_png`, :func:`signed_png`: a false-colour HxW map with a titled, labelled colour bar
  (the error maps of :mod:`compare.metrics.maps`), drawn with Pillow through matplotlib's colour tables
  (:mod:`compare.image.colourmaps`): a ``lightgap compare`` draws eight of them and need not import
  matplotlib;
- :func:`ladder_png`: the light each bounce adds, as bars (the report's bounce ladder);
- :func:`convergence_png`: error against spp and seconds, log-log (``lightgap converge``).

A sweep's plots are :mod:`compare.sweep.plots`'.

Each writes its PNG atomically (:mod:`local_shading.atomic`) and closes the figure. Every module that
draws takes matplotlib from :func:`pyplot`.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import io
import pickle
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from local_shading import atomic

from . import colourmaps

__all__ = ["convergence_png", "DIRECT_COLOUR", "DPI", "figure_digest", "INDIRECT_COLOUR", "ladder_png", "MAP_FONT", "map_png",
           "MAP_MAX_TICKS", "MAP_SIDE", "matplotlib_settings", "MAP_TITLE_FONT", "pyplot", "save_figure", "SIGNED_PERCENTILE", "signed_png"]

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


def figure_digest(fig) -> str | None:
    """A digest of everything ``fig`` would draw, computed without drawing it; None if it cannot be pickled.

    Drawing (text layout, rasterising, SVG paths) is what a figure costs: a warm report drew the same
    figures again for ~20 s. The figure's pickle holds its artists, data and styles. Two things in it differ
    between processes that build the same figure and are left out: the transforms' tables of their parents
    (keyed by ``id()``; each parent holds its children, so the graph is still all there) and pyplot's figure
    number (how many figures were open). matplotlib's version and its settings (``rcParams``: fonts,
    styles) are part of the key.

    Examples
    --------
    >>> plt = pyplot()
    >>> def drawn(y):
    ...     fig, ax = plt.subplots()
    ...     ax.plot([0, 1], [0, y])
    ...     return figure_digest(fig)
    >>> drawn(1) == drawn(1), drawn(1) == drawn(2)
    (True, False)
    """
    buffer = io.BytesIO()
    try:
        _ContentPickler(buffer, protocol=4).dump(fig)
    except Exception:       # an artist that does not pickle: the figure is drawn every time
        return None
    h = hashlib.blake2b(matplotlib_settings().encode(), digest_size=32)
    h.update(buffer.getvalue())
    return h.hexdigest()


def matplotlib_settings() -> str:
    """matplotlib's version and every setting (``rcParams``) as text, for keys of what it draws. The stored
    values are read as they are: ``rcParams[...]`` would resolve the backend (~50 ms) on each read."""
    import matplotlib
    params = matplotlib.rcParams
    return f"{matplotlib.__version__}\n{sorted((k, dict.__getitem__(params, k)) for k in params.keys())!r}\n"


class _ContentPickler(pickle.Pickler):
    """A figure's pickle without the state that differs between two processes drawing the same figure."""
    _VARYING = ("_parents", "_number")

    def reducer_override(self, obj):
        from matplotlib.figure import Figure
        from matplotlib.transforms import TransformNode
        if not isinstance(obj, (TransformNode, Figure)):
            return NotImplemented
        reduced = obj.__reduce_ex__(4)
        state = {k: v for k, v in reduced[2].items() if k not in self._VARYING}
        return (*reduced[:2], state, *reduced[3:])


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


MAP_SIDE = 310                  # the longest side of a map's image, in pixels (as matplotlib laid it out)
MAP_FONT, MAP_TITLE_FONT = 12, 14   # pixels: matplotlib's 9 and 10 points at DPI
MAP_MAX_TICKS = 9


@functools.cache
def _font(size: int):
    """DejaVu Sans, matplotlib's own font (read from its data folder, matplotlib not imported: it has the
    "−" of the labels), else Pillow's default."""
    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.submodule_search_locations:
        font = Path(spec.submodule_search_locations[0]) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if font.is_file():
            return ImageFont.truetype(str(font), size)
    return ImageFont.load_default(size)


def _ticks(vmin: float, vmax: float) -> list[float]:
    """Round values in [vmin, vmax], a step of 1, 2, 2.5 or 5 times a power of ten, at most MAP_MAX_TICKS."""
    span = vmax - vmin
    if not span > 0:
        return [vmin]
    power = 10.0 ** np.floor(np.log10(span / MAP_MAX_TICKS))
    step = next(power * m for m in (1, 2, 2.5, 5, 10, 20) if span / (power * m) < MAP_MAX_TICKS)
    first = np.ceil(vmin / step - 1e-9)
    return [float(round(k * step, 12)) + 0.0 for k in np.arange(first, np.floor(vmax / step + 1e-9) + 1)]


def _tick_text(value: float, step: float) -> str:
    """A tick's label with the decimals its step needs (0.0, 0.1, ...; −0.02 with a true minus)."""
    decimals = next(d for d in range(1, 12) if abs(round(step, d) - step) <= 1e-9 * step)
    return f"{value:.{decimals}f}".replace("-", "\u2212")


def map_png(path, values: np.ndarray, title: str, label: str, cmap: str = "viridis",
            vmin=None, vmax=None) -> Path:
    """A false-colour PNG of an HxW map: the map (each value one block of pixels, no smoothing), its
    title above, a colour bar with MAP_TICKS labelled values and ``label`` on the right."""
    values = np.asarray(values)
    vmin = float(np.min(values)) if vmin is None else float(vmin)
    vmax = float(np.max(values)) if vmax is None else float(vmax)
    h, w = values.shape
    scale = MAP_SIDE / max(h, w)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    picture = Image.fromarray(colourmaps.apply(values, cmap, vmin, vmax)).resize(size, Image.Resampling.NEAREST)
    font, title_font = _font(MAP_FONT), _font(MAP_TITLE_FONT)
    values_at = _ticks(vmin, vmax)
    step = values_at[1] - values_at[0] if len(values_at) > 1 else 1.0
    ticks = [_tick_text(t, step) for t in values_at]
    tick_width = max(font.getbbox(t)[2] for t in ticks)
    margin, bar, top = 10, 18, MAP_TITLE_FONT + 16
    width = margin + size[0] + 2 * margin + bar + 6 + tick_width + 8 + MAP_FONT + 4 + margin
    canvas = Image.new("RGB", (max(width, title_font.getbbox(title)[2] + 2 * margin), top + size[1] + margin),
                       "white")
    canvas.paste(picture, (margin, top))
    draw = ImageDraw.Draw(canvas)
    draw.text((margin + size[0] // 2, top // 2), title, fill="black", font=title_font, anchor="mm")
    x0 = margin + size[0] + 2 * margin
    ramp = colourmaps.lut(cmap)[::-1][np.linspace(0, colourmaps.SIZE - 1, size[1]).round().astype(int)]
    canvas.paste(Image.fromarray(np.repeat(ramp[:, None, :], bar, axis=1)), (x0, top))
    draw.rectangle((x0, top, x0 + bar - 1, top + size[1] - 1), outline="black")
    for value, text in zip(values_at, ticks):
        y = top + (size[1] - 1) * (1 - (value - vmin) / ((vmax - vmin) or 1.0))
        draw.line((x0 + bar, y, x0 + bar + 4, y), fill="black")
        draw.text((x0 + bar + 6, y), text, fill="black", font=font, anchor="lm")
    caption = Image.new("RGB", (size[1], MAP_FONT + 4), "white")
    ImageDraw.Draw(caption).text((size[1] // 2, (MAP_FONT + 4) // 2), label, fill="black", font=font, anchor="mm")
    canvas.paste(caption.rotate(90, expand=True), (x0 + bar + 6 + tick_width + 8, top))
    path = Path(path)
    with atomic.target(path) as tmp:
        canvas.save(tmp, format="PNG")
    return path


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
