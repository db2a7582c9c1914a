"""Images as numpy arrays, no I/O: :func:`as_image` (the one check at every image boundary),
:func:`luminance` (Rec. 709 Y) and :func:`srgb_encode` (the sRGB transfer, IEC 61966-2-1).

:mod:`compare.image.io` reads and writes them; :mod:`compare.image.display` turns radiance into
pictures through :func:`srgb_encode`; :mod:`compare.metrics` measures them.
"""

from __future__ import annotations

import numpy as np

from local_shading.errors import InputError

__all__ = ["REC709_LUMINANCE", "as_image", "luminance", "SRGB_GAMMA", "SRGB_LINEAR_LIMIT", "SRGB_OFFSET",
           "SRGB_SCALE", "SRGB_SLOPE", "srgb_encode"]

REC709_LUMINANCE = np.array([0.2126, 0.7152, 0.0722], dtype=np.float64)
_KINDS = {"c": "complex", "b": "boolean", "U": "text", "S": "bytes", "O": "Python objects", "M": "dates",
          "m": "time spans", "V": "records"}
# the sRGB OETF: linear below SRGB_LINEAR_LIMIT, a power curve above (IEC 61966-2-1)
SRGB_LINEAR_LIMIT, SRGB_SLOPE, SRGB_SCALE, SRGB_OFFSET, SRGB_GAMMA = 0.0031308, 12.92, 1.055, 0.055, 2.4


def as_image(array, name: str = "image", allow_negative: bool = False) -> np.ndarray:
    """Return ``array`` as a float32 HxWx3 C-contiguous linear image, or raise :class:`InputError`.

    Rejects other shapes, values that are not real numbers (complex, text, objects, booleans:
    a cast would drop an imaginary part or parse text silently), NaN and ±Inf (which would
    average silently into any metric) and, unless ``allow_negative``, negative values (signed
    maps are the only images that may hold them). The result is always writable (a read-only
    input is copied: FLIP's bindings, for one, take only writable arrays)."""
    img = np.asarray(array)
    if img.dtype.kind not in "fiu":
        raise InputError(f"{name}: pixels must be real numbers, got dtype {img.dtype} "
                         f"({_KINDS.get(img.dtype.kind, 'not a number')})")
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise InputError(f"{name}: expected an HxWx3 RGB image, got shape {img.shape}")
    if img.shape[0] == 0 or img.shape[1] == 0:
        raise InputError(f"{name}: the image is empty ({img.shape[1]}x{img.shape[0]} pixels)")
    img = np.ascontiguousarray(img[:, :, :3], dtype=np.float32)
    if not img.flags.writeable:
        img = img.copy()
    bad = ~np.isfinite(img)
    if bad.any():
        raise InputError(f"{name}: {int(bad.any(axis=2).sum())} pixel(s) are NaN or infinite")
    if not allow_negative and (img < 0).any():
        raise InputError(f"{name}: {int((img < 0).any(axis=2).sum())} pixel(s) are negative "
                         f"(minimum {img.min():g}); radiance images must be >= 0")
    return img


def luminance(image: np.ndarray) -> np.ndarray:
    """Relative luminance Y of linear Rec. 709 / sRGB primaries, HxW float64.

    Parameters
    ----------
    image : array_like
        HxWx3 linear RGB.

    Returns
    -------
    numpy.ndarray
        Y = 0.2126 R + 0.7152 G + 0.0722 B, in the unit of ``image``.

    References
    ----------
    ITU-R BT.709-6, "Parameter values for the HDTV standards for production and
    international programme exchange", 2015.

    Examples
    --------
    >>> luminance(np.ones((1, 2, 3))).tolist()
    [[1.0, 1.0]]
    """
    return np.asarray(image, dtype=np.float64) @ REC709_LUMINANCE


def srgb_encode(linear) -> np.ndarray:
    """The sRGB OETF (IEC 61966-2-1) of display-linear values in [0, 1], float32: V = 12.92 L up to
    L = 0.0031308, else 1.055 L^(1/2.4) − 0.055, in float64 — colour-science's ``cctf_encoding(·, "sRGB")``
    step for step (tests/test_colourmaps.py checks it bit for bit; importing colour costs about a second)."""
    values = np.asarray(linear, dtype=np.float64)
    curve = SRGB_SCALE * (np.sign(values) * np.abs(values) ** (1 / SRGB_GAMMA)) - SRGB_OFFSET
    return np.asarray(np.where(values <= SRGB_LINEAR_LIMIT, values * SRGB_SLOPE, curve), dtype=np.float32)