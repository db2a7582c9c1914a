"""Zoom insets: one crop per scene, shown for every image of it, magnified without resampling.

The crop is the user's (``--inset x,y,w,h``, x and y the top-left pixel) or, by default,
the square window where the methods' error is largest: :func:`worst_window` sums the
absolute error maps of all methods of the scene and picks the window with the largest total
(a summed-area table: every window position, exactly). One crop for all methods, so that
the insets of a scene show the same pixels side by side. :func:`magnify` repeats each
pixel ``factor`` times in both directions (nearest neighbour), so an inset's pixels are the
full image's pixels, only bigger.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AUTO_FRACTION", "auto_size", "crop", "factor", "INSET_TARGET_PX", "magnify", "MIN_AUTO",
           "worst_window"]

AUTO_FRACTION = 4            # an automatic inset is a quarter of the image's short side
MIN_AUTO = 4                 # ... but at least 4 pixels
INSET_TARGET_PX = 192        # a magnified inset is about this wide on the page


def auto_size(width: int, height: int) -> int:
    return max(min(MIN_AUTO, width, height), min(width, height) // AUTO_FRACTION)


def worst_window(error: np.ndarray, size: int) -> tuple[int, int, int, int]:
    """(x, y, size, size): the ``size`` × ``size`` window of ``error`` (HxW) with the largest sum;
    the first such window in reading order on ties (a black image's: the top-left one)."""
    h, w = error.shape
    size = min(size, w, h)
    table = np.zeros((h + 1, w + 1), dtype=np.float64)
    table[1:, 1:] = np.cumsum(np.cumsum(np.nan_to_num(error, nan=0.0), axis=0), axis=1)
    sums = table[size:, size:] - table[:-size, size:] - table[size:, :-size] + table[:-size, :-size]
    y, x = np.unravel_index(int(np.argmax(sums)), sums.shape)
    return int(x), int(y), size, size


def crop(image: np.ndarray, inset) -> np.ndarray:
    x, y, w, h = inset
    return image[y:y + h, x:x + w]


def factor(inset, target: int = INSET_TARGET_PX) -> int:
    """The whole magnification that makes the inset about ``target`` pixels on its long side."""
    return max(1, target // max(inset[2], inset[3]))


def magnify(pixels: np.ndarray, times: int) -> np.ndarray:
    """Each pixel repeated ``times`` × ``times`` (nearest neighbour: no new values).

    >>> magnify(np.array([[1, 2]]), 2).tolist()
    [[1, 1, 2, 2], [1, 1, 2, 2]]
    """
    return np.repeat(np.repeat(pixels, times, axis=0), times, axis=1)
