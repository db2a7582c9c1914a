"""A scene's images on disk: full renders, insets, error maps, and the figure grid for papers.

Every picture of a scene goes through one display (:func:`compare.image.display.encode`, the
``--exposure``/``--tonemap`` of the run), so an inset PNG is a crop of the full PNG's
8-bit pixels, magnified (:func:`compare.research.insets.magnify`). Error maps are
|t − r| (mean over channels) in viridis on one scale per scene (the 99th percentile over
all its methods, stated on the page), so that maps of one scene compare by colour; FLIP
maps (the per-pixel error whose mean is the table's ``flip``) in magma on FLIP's [0, 1].
The grid (:func:`grid`) is reference and methods in a row with the inset drawn as a
rectangle, their insets below, their error maps below that: PDF and PNG (matplotlib), the
mosaic placed pixel for pixel (never resampled) in a layout fixed in pixels, one draw per
format. The caller encodes each image once (``shown``) for its PNGs and the grid.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from local_shading import atomic

from ..image.io import PNG_LEVELS, png_levels, write_exr, write_png
from ..image.plots import pyplot
from ..metrics import maps
from . import insets as insets_mod

__all__ = ["DPI", "ERROR_CMAP", "ERROR_PERCENTILE", "error_scale", "false_colour", "FLIP_CMAP", "grid",
           "INSET_COLOUR", "MARGIN_PX", "MIN_GRID_PX", "mosaic", "PNG_LEVEL", "write_images"]

ERROR_PERCENTILE = 99.0
ERROR_CMAP = "viridis"
FLIP_CMAP = maps.COLOUR_MAPS["flip"]     # magma, as FLIP's own tool and lightgap compare draw it
INSET_COLOUR = "#ff3b30"
DPI = 100                    # the grid's pixels per inch: the PDF's page size for the PNG's pixels
MIN_GRID_PX = 800            # a mosaic narrower than this is magnified by a whole factor
PNG_LEVEL = 1                # zlib level of every PNG here: lossless, ~2x faster than 6 for ~7 % more bytes
MARGIN_PX = {"left": 8, "right": 96, "top": 40, "bottom": 8}   # title and labels above, colour bar right


def error_scale(errors: list) -> float:
    """The scene's error-map scale: the 99th percentile of |t − r| over all its methods' pixels."""
    if not errors:
        return 1.0
    return float(np.percentile(np.concatenate([e.ravel() for e in errors]), ERROR_PERCENTILE)) or 1e-6


def false_colour(values: np.ndarray, vmax: float, cmap: str = ERROR_CMAP) -> np.ndarray:
    """HxW values in [0, vmax] as HxWx3 colours in [0, 1] (viridis, or ``cmap``); above vmax: the top colour."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    return matplotlib.colormaps[cmap](np.clip(values / vmax, 0.0, 1.0))[:, :, :3].astype(np.float32)


def write_images(folder: Path, slug: str, image: np.ndarray, shown: np.ndarray, inset, magnification: int,
                 error: np.ndarray | None = None, coloured: np.ndarray | None = None,
                 flip: np.ndarray | None = None) -> dict:
    """``slug``.exr/.png, ``slug``.inset.png; with its ``error`` map (``coloured``: its
    :func:`false_colour`), ``slug``.error.png + .exr; with its ``flip`` map, ``slug``.flip.png
    (magma on [0, 1], FLIP's own) + .exr: {"image", "inset", "exr", "error", "flip", "flip_exr"}
    file names relative to ``folder``. ``shown`` is ``image`` through the display (display.encode)."""
    write_exr(folder / f"{slug}.exr", image)
    write_png(folder / f"{slug}.png", shown, encoded=True, compress_level=PNG_LEVEL)
    write_png(folder / f"{slug}.inset.png", insets_mod.magnify(insets_mod.crop(shown, inset), magnification),
              encoded=True, compress_level=PNG_LEVEL)
    files = {"image": f"{slug}.png", "inset": f"{slug}.inset.png", "exr": f"{slug}.exr"}
    if error is not None:
        write_exr(folder / f"{slug}.error.exr", np.repeat(error[:, :, None], 3, axis=2))
        write_png(folder / f"{slug}.error.png", coloured, encoded=True, compress_level=PNG_LEVEL)
        files["error"] = f"{slug}.error.png"
    if flip is not None:
        write_exr(folder / f"{slug}.flip.exr", np.repeat(flip[:, :, None], 3, axis=2))
        write_png(folder / f"{slug}.flip.png", false_colour(flip, 1.0, FLIP_CMAP), encoded=True,
                  compress_level=PNG_LEVEL)
        files.update(flip=f"{slug}.flip.png", flip_exr=f"{slug}.flip.exr")
    return files


def _rectangle(ax, x, y, w, h, colour=INSET_COLOUR):
    # pixel centres are at integers in the overlay: a pixel's box runs from i - 0.5 to i + 0.5
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    ax.add_patch(matplotlib.patches.Rectangle((x - 0.5, y - 0.5), w, h, fill=False, edgecolor=colour, linewidth=1.0))


def mosaic(panels: list, inset) -> tuple[np.ndarray, list]:
    """The grid as one picture (so that it draws as one image, not 3 × N axes): full images in
    the top row, insets magnified below (nearest neighbour), error maps at the bottom (white
    under the reference). ``panels`` = [(label, displayed image, coloured error map or None)].
    Returns (HxWx3 in [0, 1], [(label, x of the column)])."""
    h, w = panels[0][1].shape[:2]
    gap = max(2, w // 32)
    times = max(1, min(w // inset[2], h // inset[3]))
    cells_h = [h, inset[3] * times, h]
    height = sum(cells_h) + 2 * gap
    width = len(panels) * w + (len(panels) - 1) * gap
    out = np.ones((height, width, 3), dtype=np.float32)
    columns = []
    for i, (label, shown, coloured) in enumerate(panels):
        x0 = i * (w + gap)
        out[:h, x0:x0 + w] = shown
        zoom = insets_mod.magnify(insets_mod.crop(shown, inset), times)
        y1, dx = h + gap, (w - zoom.shape[1]) // 2
        out[y1:y1 + zoom.shape[0], x0 + dx:x0 + dx + zoom.shape[1]] = zoom
        if coloured is not None:
            y2 = h + gap + cells_h[1] + gap
            out[y2:y2 + h, x0:x0 + w] = coloured
        columns.append((label, x0))
    return out, columns


def grid(path_png: Path, title: str, panels: list, inset, vmax: float) -> list[Path]:
    """The scene's figure: ``panels`` = [(label, displayed image, coloured error map or None)],
    reference first, as PNG and PDF, with the inset's rectangle on every full image.

    The mosaic is placed pixel for pixel (never resampled; a small one is first magnified by a
    whole factor, each pixel a block) in a figure laid out in pixels around it, so nothing is
    measured for a tight bounding box: each format is one draw. In the PDF it is a ``figimage``;
    in the PNG its 8-bit levels are copied into Agg's buffer and the rectangles drawn over them."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    picture, columns = mosaic(panels, inset)
    k = max(1, math.ceil(MIN_GRID_PX / picture.shape[1]))     # small renders: bigger pixels
    picture = insets_mod.magnify(picture, k)
    height, width = picture.shape[:2]
    fig_w, fig_h = width + MARGIN_PX["left"] + MARGIN_PX["right"], height + MARGIN_PX["top"] + MARGIN_PX["bottom"]
    fig = pyplot().figure(figsize=(fig_w / DPI, fig_h / DPI), dpi=DPI)
    try:
        # 8-bit RGBA: the PNG's own levels, which the PDF embeds as they are
        levels = np.empty((height, width, 4), dtype=np.uint8)
        levels[:, :, :3] = png_levels(picture)
        levels[:, :, 3] = PNG_LEVELS
        picture_artist = fig.figimage(levels, MARGIN_PX["left"], MARGIN_PX["bottom"], origin="upper")
        # an empty axes over the mosaic, in its pixel coordinates: rectangles and labels only
        ax = fig.add_axes((MARGIN_PX["left"] / fig_w, MARGIN_PX["bottom"] / fig_h, width / fig_w, height / fig_h))
        ax.set_xlim(-0.5, width / k - 0.5)
        ax.set_ylim(height / k - 0.5, -0.5)
        ax.set_axis_off()
        ax.set_zorder(1)                      # above the figure's image
        x, y, w, h = inset
        for label, x0 in columns:
            _rectangle(ax, x0 + x, y, w, h)
            ax.text(x0 - 0.5, -0.5, label, fontsize=7, va="bottom", clip_on=False)
        bar_h = min(0.25 * fig_h, height)
        bar = fig.add_axes(((fig_w - MARGIN_PX["right"] + 12) / fig_w, MARGIN_PX["bottom"] / fig_h,
                            12 / fig_w, bar_h / fig_h))
        fig.colorbar(matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(0.0, vmax), ERROR_CMAP),
                     cax=bar).set_label("|t − r|", fontsize=7)
        bar.tick_params(labelsize=6)
        fig.text(MARGIN_PX["left"] / fig_w, 1 - 8 / fig_h, f"{title}: inset {w}×{h} at ({x}, {y})", fontsize=9,
                 va="top")
        path_png = Path(path_png)
        pdf = path_png.with_suffix(".pdf")
        # Agg: everything but the mosaic, then its levels copied in and the rectangles drawn over
        # them (what drawing the image would give, without Agg compositing a megapixel)
        picture_artist.set_visible(False)
        fig.canvas.draw()
        pixels = np.asarray(fig.canvas.buffer_rgba())
        pixels[MARGIN_PX["top"]:MARGIN_PX["top"] + height, MARGIN_PX["left"]:MARGIN_PX["left"] + width] = levels
        renderer = fig.canvas.get_renderer()
        for rectangle in ax.patches:
            rectangle.draw(renderer)
        picture_artist.set_visible(True)
        write_png(path_png, pixels[:, :, :3] / np.float32(PNG_LEVELS), encoded=True, compress_level=PNG_LEVEL)
        with atomic.target(pdf) as tmp:
            fig.savefig(tmp, format="pdf", dpi=DPI)
    finally:
        pyplot().close(fig)
    return [path_png, pdf]
