"""A scene's images on disk: full renders, insets, error maps, and the figure grid for papers.

Every picture of a scene goes through one display (:func:`compare.display.encode`, the
``--exposure``/``--tonemap`` of the run), so an inset PNG is a crop of the full PNG's
8-bit pixels, magnified (:func:`compare.research.insets.magnify`). Error maps are
|t − r| (mean over channels) in viridis on one scale per scene (the 99th percentile over
all its methods, stated on the page), so that maps of one scene compare by colour.
The grid (:func:`grid`) is reference and methods in a row with the inset drawn as a
rectangle, their insets below, their error maps below that: PDF and PNG (matplotlib).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

from .. import display
from ..images import write_exr, write_png
from ..plots import pyplot, save_figure
from . import insets as insets_mod

ERROR_PERCENTILE = 99.0
ERROR_CMAP = "viridis"
INSET_COLOUR = "#ff3b30"
PANEL_IN = 2.2               # inches per panel of the grid


def error_scale(errors: list) -> float:
    """The scene's error-map scale: the 99th percentile of |t − r| over all its methods' pixels."""
    if not errors:
        return 1.0
    return float(np.percentile(np.concatenate([e.ravel() for e in errors]), ERROR_PERCENTILE)) or 1e-6


def false_colour(values: np.ndarray, vmax: float) -> np.ndarray:
    """HxW values in [0, vmax] as HxWx3 colours in [0, 1] (viridis); above vmax: the top colour."""
    return matplotlib.colormaps[ERROR_CMAP](np.clip(values / vmax, 0.0, 1.0))[:, :, :3].astype(np.float32)


def write_images(folder: Path, slug: str, image: np.ndarray, inset, magnification: int,
                 error: np.ndarray | None = None, vmax: float = 1.0) -> dict:
    """``slug``.exr/.png, ``slug``.inset.png and, with its ``error`` map, ``slug``.error.png + .exr:
    {"image", "inset", "exr", "error"} file names relative to ``folder``."""
    shown = display.encode(image)
    write_exr(folder / f"{slug}.exr", image)
    write_png(folder / f"{slug}.png", shown, encoded=True)
    write_png(folder / f"{slug}.inset.png", insets_mod.magnify(insets_mod.crop(shown, inset), magnification),
              encoded=True)
    files = {"image": f"{slug}.png", "inset": f"{slug}.inset.png", "exr": f"{slug}.exr"}
    if error is not None:
        write_exr(folder / f"{slug}.error.exr", np.repeat(error[:, :, None], 3, axis=2))
        write_png(folder / f"{slug}.error.png", false_colour(error, vmax), encoded=True)
        files["error"] = f"{slug}.error.png"
    return files


def _rectangle(ax, x, y, w, h, colour=INSET_COLOUR):
    # pixel centres are at integers in imshow: a pixel's box runs from i - 0.5 to i + 0.5
    ax.add_patch(matplotlib.patches.Rectangle((x - 0.5, y - 0.5), w, h, fill=False, edgecolor=colour, linewidth=1.0))


def mosaic(panels: list, inset, vmax: float) -> tuple[np.ndarray, list]:
    """The grid as one picture (so that it draws as one image, not 3 × N axes): full images in
    the top row, insets magnified below (nearest neighbour), error maps at the bottom (white
    under the reference). Returns (HxWx3 in [0, 1], [(label, x of the column)])."""
    h, w = panels[0][1].shape[:2]
    gap = max(2, w // 32)
    times = max(1, min(w // inset[2], h // inset[3]))
    cells_h = [h, inset[3] * times, h]
    height = sum(cells_h) + 2 * gap
    width = len(panels) * w + (len(panels) - 1) * gap
    out = np.ones((height, width, 3), dtype=np.float32)
    columns = []
    for i, (label, image, error) in enumerate(panels):
        x0 = i * (w + gap)
        shown = display.encode(image)
        out[:h, x0:x0 + w] = shown
        zoom = insets_mod.magnify(insets_mod.crop(shown, inset), times)
        y1, dx = h + gap, (w - zoom.shape[1]) // 2
        out[y1:y1 + zoom.shape[0], x0 + dx:x0 + dx + zoom.shape[1]] = zoom
        if error is not None:
            y2 = h + gap + cells_h[1] + gap
            out[y2:y2 + h, x0:x0 + w] = false_colour(error, vmax)
        columns.append((label, x0))
    return out, columns


def grid(path_png: Path, title: str, panels: list, inset, vmax: float) -> list[Path]:
    """The scene's figure: ``panels`` = [(label, linear image, error map or None)], reference
    first, as PNG and PDF, with the inset's rectangle on every full image."""
    picture, columns = mosaic(panels, inset, vmax)
    height, width = picture.shape[:2]
    scale = max(1.0, 800.0 / width)          # small renders: bigger pixels, still one pixel per block
    fig = pyplot().figure(figsize=(width * scale / 100.0 + 1.0, height * scale / 100.0 + 0.6))
    ax = fig.add_axes((0.02, 0.02, 0.86, 0.9))
    ax.imshow(picture, interpolation="nearest")
    ax.set_axis_off()
    x, y, w, h = inset
    for label, x0 in columns:
        _rectangle(ax, x0 + x, y, w, h)
        ax.text(x0, -2, label, fontsize=7, va="bottom")
    bar = fig.add_axes((0.9, 0.04, 0.015, 0.25))
    fig.colorbar(matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(0.0, vmax), ERROR_CMAP),
                 cax=bar).set_label("|t − r|", fontsize=7)
    fig.suptitle(f"{title}: inset {w}×{h} at ({x}, {y})", fontsize=9)
    save_figure(fig, path_png, formats=("png", "pdf"))
    return [Path(path_png), Path(path_png).with_suffix(".pdf")]
