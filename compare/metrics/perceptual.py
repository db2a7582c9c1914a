"""Metrics on display values (the sRGB-encoded, clipped pictures): PSNR, SSIM and CIEDE2000."""

from __future__ import annotations

import math

import numpy as np

from local_shading.errors import InputError

from . import ciede2000
from .registry import check_pair, masked_mean, registered
from .shared import shared_lab, shared_srgb

__all__ = ["SSIM_WINDOW", "delta_e2000", "delta_e2000_map", "psnr", "ssim", "ssim_map"]

# SSIM's window (scikit-image's default, 7x7): smaller images have no SSIM
SSIM_WINDOW = 7


@registered("higher", "dB", "PSNR of sRGB images, peak 1")
def psnr(reference, test, mask=None) -> float:
    """Peak signal-to-noise ratio of the sRGB-encoded images, peak 1: 10 log10(1 / MSE).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images; each is encoded as :func:`compare.image.io.srgb` does.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        PSNR in {unit}; identical images give +inf.

    References
    ----------
    Z. Wang and A. C. Bovik, "Mean squared error: love it or leave it?", IEEE Signal
    Processing Magazine 26(1), 2009.

    Examples
    --------
    >>> psnr(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.5))
    inf
    >>> round(psnr(np.zeros((2, 2, 3)), np.ones((2, 2, 3))), 6)
    0.0
    """
    err = masked_mean((shared_srgb(test).astype(np.float64) - shared_srgb(reference)) ** 2, mask)
    return math.inf if err == 0 else 10.0 * math.log10(1.0 / err)


def ssim_map(reference, test) -> np.ndarray:
    """Per-pixel SSIM (mean over channels) of the sRGB-encoded images, data range 1.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images, at least 7x7 pixels.

    Returns
    -------
    numpy.ndarray
        HxW SSIM in [−1, 1], unitless (1: identical).

    References
    ----------
    Z. Wang, A. C. Bovik, H. R. Sheikh and E. P. Simoncelli, "Image quality assessment:
    from error visibility to structural similarity", IEEE TIP 13(4), 2004 (computed by
    scikit-image, 7x7 window).

    Examples
    --------
    >>> ssim_map(np.full((8, 8, 3), 0.5), np.full((8, 8, 3), 0.5)).shape
    (8, 8)
    """
    r, t, _ = check_pair(reference, test)
    return _ssim_map(r, t)


def _ssim_map(reference, test) -> np.ndarray:
    from skimage.metrics import structural_similarity     # heavy (scikit-image, ~0.5 s): only when SSIM is measured
    _check_ssim_size(reference)
    _, full = structural_similarity(shared_srgb(reference), shared_srgb(test), channel_axis=-1, data_range=1.0, full=True)
    return full.mean(axis=2)


def _check_ssim_size(image) -> None:
    if min(image.shape[:2]) < SSIM_WINDOW:
        raise InputError(f"SSIM needs images of at least {SSIM_WINDOW}x{SSIM_WINDOW} pixels, "
                         f"got {image.shape[1]}x{image.shape[0]}")


@registered("higher", "", "SSIM of sRGB images")
def ssim(reference, test, mask=None) -> float:
    """Mean SSIM of the sRGB-encoded images (1: identical; lower is worse).

    Without a mask this is scikit-image's mean SSIM (which leaves out a border of
    half a window); with one, the mean of :func:`ssim_map` over the mask.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images, at least 7x7 pixels.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        Mean SSIM in [−1, 1], {unit}.

    References
    ----------
    As :func:`ssim_map`.

    Examples
    --------
    >>> ssim(np.full((8, 8, 3), 0.5), np.full((8, 8, 3), 0.5))
    1.0
    """
    from skimage.metrics import structural_similarity     # heavy (scikit-image, ~0.5 s): only when SSIM is measured
    if mask is not None:
        return masked_mean(_ssim_map(reference, test), mask)
    _check_ssim_size(reference)
    return float(structural_similarity(shared_srgb(reference), shared_srgb(test), channel_axis=-1, data_range=1.0))


def delta_e2000_map(reference, test) -> np.ndarray:
    """Per-pixel CIEDE2000 colour difference of the display-clipped images (HxW).

    Linear sRGB clipped to [0, 1] → CIE XYZ (D65) → CIE L*a*b* → ΔE00, by
    :mod:`compare.metrics.ciede2000`: colour-science's ``delta_E(method="CIE 2000")`` of its
    ``XYZ_to_Lab(RGB_to_XYZ(...))`` to 1e-9 ΔE, 2.7x (256²) to 3.4x (512²) faster
    (``bench/bench_ciede2000.py``).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.

    Returns
    -------
    numpy.ndarray
        HxW ΔE00, in ΔE units (about 1: just noticeable).

    References
    ----------
    G. Sharma, W. Wu and E. N. Dalal, "The CIEDE2000 color-difference formula:
    implementation notes, supplementary test data, and mathematical observations",
    Color Res. Appl. 30(1), 2005.

    Examples
    --------
    >>> delta_e2000_map(np.ones((1, 2, 3)), np.zeros((1, 2, 3))).round(3).tolist()
    [[100.0, 100.0]]
    """
    r, t, _ = check_pair(reference, test)
    return _delta_e2000_map(r, t)


def _delta_e2000_map(reference, test) -> np.ndarray:
    return ciede2000.delta_e2000(shared_lab(reference), shared_lab(test))


@registered("lower", "ΔE", "mean CIEDE2000")
def delta_e2000(reference, test, mask=None) -> float:
    """Mean CIEDE2000 colour difference over pixels (about 1: just noticeable; > 10: other colours).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        Mean ΔE00, in {unit} units.

    References
    ----------
    As :func:`delta_e2000_map`.

    Examples
    --------
    >>> round(delta_e2000(np.ones((2, 2, 3)), np.zeros((2, 2, 3))), 3)
    100.0
    """
    return masked_mean(_delta_e2000_map(reference, test), mask)


