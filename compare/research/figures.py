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

from .. import display, maps
from ..images import write_exr, write_png
from ..plots import plt, save_figure
from . import insets as insets_mod

ERROR_PERCENTILE = 99.0
ERROR_CMAP = "viridis"
INSET_COLOUR = "#ff3b30"
PANEL_IN = 2.2               # inches per panel of the grid


def error_scale(reference: np.ndarray, images: list) -> float:
    """The scene's error-map scale: the 99th percentile of |t − r| over all its methods' pixels."""
    if not images:
        return 1.0
    values = np.concatenate([maps.absolute_error(reference, image).ravel() for image in images])
    return float(np.percentile(values, ERROR_PERCENTILE)) or 1e-6


def false_colour(values: np.ndarray, vmax: float) -> np.ndarray:
    """HxW values in [0, vmax] as HxWx3 colours in [0, 1] (viridis); above vmax: the top colour."""
    return matplotlib.colormaps[ERROR_CMAP](np.clip(values / vmax, 0.0, 1.0))[:, :, :3].astype(np.float32)


def write_images(folder: Path, slug: str, image: np.ndarray, inset, magnification: int,
                 reference: np.ndarray | None = None, vmax: float = 1.0) -> dict:
    """``slug``.exr/.png, ``slug``.inset.png and (against ``reference``) ``slug``.error.png + .exr:
    {"image", "inset", "error"} file names relative to ``folder``."""
    shown = display.encode(image)
    write_exr(folder / f"{slug}.exr", image)
    write_png(folder / f"{slug}.png", shown, encoded=True)
    write_png(folder / f"{slug}.inset.png", insets_mod.magnify(insets_mod.crop(shown, inset), magnification),
              encoded=True)
    files = {"image": f"{slug}.png", "inset": f"{slug}.inset.png", "exr": f"{slug}.exr"}
    if reference is not None:
        error = maps.absolute_error(reference, image)
        write_exr(folder / f"{slug}.error.exr", np.repeat(error[:, :, None], 3, axis=2))
        write_png(folder / f"{slug}.error.png", false_colour(error, vmax), encoded=True)
        files["error"] = f"{slug}.error.png"
    return files


def _rectangle(ax, inset, colour=INSET_COLOUR):
    x, y, w, h = inset
    # pixel centres are at integers in imshow: a pixel's box runs from i - 0.5 to i + 0.5
    ax.add_patch(matplotlib.patches.Rectangle((x - 0.5, y - 0.5), w, h, fill=False, edgecolor=colour, linewidth=1.2))


def grid(path_png: Path, title: str, panels: list, inset, vmax: float) -> list[Path]:
    """The scene's figure: ``panels`` = [(label, linear image, error map or None)], reference first."""
    columns = len(panels)
    fig, axes = plt.subplots(3, columns, figsize=(PANEL_IN * columns, PANEL_IN * 3 + 0.4), squeeze=False)
    error_image = None
    for i, (label, image, error) in enumerate(panels):
        shown = display.encode(image)
        top, middle, bottom = axes[0][i], axes[1][i], axes[2][i]
        top.imshow(shown, interpolation="nearest")
        _rectangle(top, inset)
        top.set_title(label, fontsize=8)
        middle.imshow(insets_mod.crop(shown, inset), interpolation="nearest")
        if error is not None:
            error_image = bottom.imshow(error, cmap=ERROR_CMAP, vmin=0.0, vmax=vmax, interpolation="nearest")
        for ax in (top, middle, bottom):
            ax.set_xticks([])
            ax.set_yticks([])
        if error is None:
            bottom.axis("off")
    axes[1][0].set_ylabel(f"inset {inset[2]}×{inset[3]} at ({inset[0]}, {inset[1]})", fontsize=7)
    if error_image is not None:
        fig.colorbar(error_image, ax=list(axes[2]), fraction=0.02, pad=0.01).set_label("|t − r|", fontsize=7)
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path_png, formats=("png", "pdf"))
    return [Path(path_png), Path(path_png).with_suffix(".pdf")]
