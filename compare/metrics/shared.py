"""Images derived from a pair once and shared by the metrics of one :func:`compute` (or of several,
inside :func:`sharing`): the display-referred sRGB encoding and the CIE L*a*b* planes."""

from __future__ import annotations

import contextlib
import contextvars
from typing import Callable

import numpy as np

from . import ciede2000

__all__ = ["SRGB_LINEAR_LIMIT", "display_srgb", "shared_lab", "shared_srgb", "sharing"]

# the sRGB OETF (IEC 61966-2-1) as colour-science writes it: 12.92 x up to this, then 1.055 x^(1/2.4) − 0.055
SRGB_LINEAR_LIMIT = 0.0031308


def display_srgb(image: np.ndarray) -> np.ndarray:
    """What the display-referred metrics see: ``image`` clipped to [0, 1], sRGB-encoded, float32.

    :func:`compare.image.io.srgb` at 0 EV (colour-science's ``cctf_encoding``, in float64)
    to 3e-7, in float32 throughout: about a third of its time on a 512x512 image.

    Examples
    --------
    >>> display_srgb(np.array([[[0.0, 0.002, 1.0]]], dtype=np.float32)).round(5).tolist()
    [[[0.0, 0.02584, 1.0]]]
    """
    linear = np.clip(np.asarray(image, dtype=np.float32), 0, 1)
    encoded = np.power(linear, np.float32(1 / 2.4))
    encoded *= np.float32(1.055)
    encoded -= np.float32(0.055)
    np.multiply(linear, np.float32(12.92), out=encoded, where=linear <= SRGB_LINEAR_LIMIT)
    return encoded


_SHARED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("lightgap_metrics_shared", default=None)


@contextlib.contextmanager
def sharing():
    """While open, :func:`_derived` computes each derived image of an input once: within one
    :func:`compute` (which opens its own) and, when a caller opens it around several, across
    them, e.g. a reference and its two halves measured against every method of a scene. A
    scope opened inside another is the outer one. Hold no image you change in place while open.
    """
    if _SHARED.get() is not None:
        yield
        return
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)


def _derived(kind: str, image: np.ndarray, make: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """``make(image)``, computed once per image inside :func:`sharing`. Keyed by the pixels'
    memory (address, shape, strides, type), not the array object: :func:`check_pair` hands
    each call a new view of the same pixels. The entry holds the image, so that memory cannot
    be freed and reused for another image while the entry exists."""
    shared = _SHARED.get()
    if shared is None:
        return make(image)
    key = (kind, image.__array_interface__["data"][0], image.shape, image.strides, image.dtype.str)
    if key not in shared:
        shared[key] = (image, make(image))
    return shared[key][1]


def shared_srgb(image):
    return _derived("srgb", image, display_srgb)


def shared_lab(image):
    return _derived("lab", image, ciede2000.lab_planes)


