"""The explorer's pictures, fast and exact: radiance → the very uint8 pixels :func:`compare.image.display.encode`
gives, without evaluating the tone curve and the sRGB encoding per pixel.

Under one display (exposure, tone curve) a channel's 8-bit level is a non-decreasing step function
of its float32 radiance x: level k from the smallest x where the exact pipeline (tone → sRGB →
the PNG's rounding, :func:`compare.image.io.png_levels`) reaches k. Those 255 thresholds are found once per display by bisection on the
float32 bit patterns (which order non-negative floats as their values), and the level of every
pixel is then a table look-up on the top 16 bits of x (the sign, exponent and 7 mantissa bits:
65 536 buckets, the level at each bucket's smallest value) plus one comparison per threshold that
falls strictly inside the bucket (at most a few). About a fifth of the per-pixel pipeline's time
at 256²; the tests check equality with :func:`compare.image.display.encode` pixel for pixel.
"""

from __future__ import annotations

import functools

import numpy as np

from local_shading.errors import InputError

from ..image import display
from ..image.io import PNG_LEVELS, png_levels

__all__ = ["BUCKET_SHIFT", "reference_levels", "to_uint8"]

BUCKET_SHIFT = 16                 # float32 bits >> 16: sign, exponent, 7 mantissa bits


def reference_levels(values: np.ndarray, shown) -> np.ndarray:
    """The exact levels of float32 ``values`` (any shape): the per-pixel pipeline of compare.image.display."""
    flat = np.asarray(values, dtype=np.float32).reshape(-1, 1, 1).repeat(3, axis=2)
    return png_levels(display.encode(flat, shown))[:, 0, 0].reshape(np.shape(values))


@functools.lru_cache(maxsize=16)
def _tables(exposure: float, tonemap: str):
    """(level at each bucket's start, thresholds inside each bucket: rows of +inf-padded float32)."""
    shown = display.Display(exposure, tonemap)
    largest = np.float32(np.finfo(np.float32).max).view(np.int32)
    k = np.arange(1, PNG_LEVELS + 1)
    lo = np.zeros(k.size, np.int64)                  # level(lo) < k ≤ level(hi), as bit patterns
    hi = np.full(k.size, int(largest), np.int64)
    reachable = reference_levels(hi.astype(np.int32).view(np.float32), shown) >= k
    while (hi - lo > 1).any():
        mid = (lo + hi) // 2
        up = reference_levels(mid.astype(np.int32).view(np.float32), shown) >= k
        hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
    thresholds = hi[reachable].astype(np.int32)      # bit patterns; a level never reached has none
    starts = (np.arange(1 << (32 - BUCKET_SHIFT), dtype=np.int64) << BUCKET_SHIFT).astype(np.uint32)
    base = np.zeros(starts.size, np.uint8)
    positive = starts < np.uint32(0x7F800000)        # finite non-negative floats; the rest: level 0
    base[positive] = reference_levels(starts[positive].view(np.float32), shown)
    inside = thresholds[(thresholds & ((1 << BUCKET_SHIFT) - 1)) != 0]      # not at a bucket's start
    buckets = inside >> BUCKET_SHIFT
    depth = int(np.bincount(buckets).max()) if inside.size else 0
    extra = np.full((max(depth, 1), starts.size), np.inf, np.float32)
    for j in range(depth):                            # the j-th threshold inside each bucket
        first = np.unique(buckets, return_index=True)
        extra[j, first[0]] = inside[first[1]].view(np.float32)
        keep = np.ones(inside.size, bool)
        keep[first[1]] = False
        inside, buckets = inside[keep], buckets[keep]
    return base, extra[:depth]


def to_uint8(image: np.ndarray, shown) -> np.ndarray:
    """uint8 pixels of ``image`` (linear radiance, float32) under ``shown``: equal to
    ``compare.image.io.png_levels(compare.image.display.encode(image, shown))``, the levels a PNG of it holds."""
    x = np.ascontiguousarray(image, dtype=np.float32)
    if not np.isfinite(x).all():                       # as compare.image.display: never a silent NaN pixel
        raise InputError(f"display: {int(np.sum(~np.isfinite(x)))} value(s) are NaN or infinite")
    base, extra = _tables(float(shown.exposure), shown.tonemap)
    bucket = x.view(np.uint32) >> BUCKET_SHIFT
    levels = base[bucket]
    for row in extra:
        levels += x >= row[bucket]
    return levels
