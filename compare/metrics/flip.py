"""FLIP (Andersson et al. 2020): HDR-FLIP on radiance with the reference's exposure range, LDR-FLIP on the
sRGB pictures, and FLIP-LDR after each display's tone curve (:func:`flip_after_display`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from local_shading.errors import InputError

from ..image import display
from ..image.pixels import REC709_LUMINANCE, as_image, luminance
from . import memo
from .registry import METRICS, Metric, Undefined, check_pair, masked_mean, registered
from .shared import shared_srgb

__all__ = ["FLIP_DARK_MEDIAN", "FLIP_EXPOSURE_CONSTANT", "FlipExposures", "MAX_FLIP_EXPOSURES", "flip", "flip_after_display", "flip_exposures",
           "flip_ldr", "flip_map"]

# FLIP runs one LDR-FLIP per exposure; an image spanning 1e-30..1e30 would ask for hundreds
MAX_FLIP_EXPOSURES = 24
# a reference whose median luminance is at most this fraction of its maximum is "mostly black"
# for FLIP: its own exposure choice (stop exposure from the median) would be undefined
FLIP_DARK_MEDIAN = 1e-6


class FlipExposures(NamedTuple):
    """The exposures HDR-FLIP tone-maps at: ``count`` stops from ``start`` to ``stop``."""
    start: float
    stop: float
    count: int


# log2 of FLIP's x_max for its ACES tone mapper: start exposure = K − log2(Y_max). Read off FLIP itself
# (its startExposure on a grey image of Y = 0.5, plus log2 0.5), written here because one FLIP evaluation,
# however small the image, costs a few tenths of a second; tests/test_metrics.py reads it off FLIP again.
FLIP_EXPOSURE_CONSTANT = 1.0832972526550293


def _flip_exposure_constant() -> float:
    """K of :data:`FLIP_EXPOSURE_CONSTANT`, so that :func:`flip_exposures` matches what FLIP computes
    on a healthy image."""
    return FLIP_EXPOSURE_CONSTANT


def flip_exposures(reference) -> FlipExposures | Undefined:
    """FLIP's own exposure choice for ``reference``: the same for every test image compared with it.

    FLIP (HDR) starts at the exposure that maps the reference's largest luminance to
    the tone mapper's knee and stops at the one that does so for its median (FLIP
    takes the upper median of float32 luminance; so does this). Computing it once per
    reference and passing it to :func:`flip` as ``exposures`` gives every test the
    same start and stop, as FLIP's maintainers advise. Two guards where FLIP's own
    choice breaks: a reference whose median luminance is (almost) 0 takes the median
    of its lit pixels, and the count is capped at 24.

    Parameters
    ----------
    reference : array_like
        HxWx3 linear RGB.

    Returns
    -------
    FlipExposures or Undefined
        Start and stop exposures in stops (log2 of a scale factor) and their count;
        :class:`Undefined` for a black reference.

    References
    ----------
    P. Andersson, J. Nilsson, P. Shirley and T. Akenine-Möller, "Visualizing errors in
    rendered high dynamic range images", Eurographics 2021 (short paper).

    Examples
    --------
    >>> flip_exposures(np.full((4, 4, 3), 0.5, dtype=np.float32)).count
    2
    >>> flip_exposures(np.zeros((4, 4, 3), dtype=np.float32))
    Undefined('FLIP (HDR): the reference is black; its exposure range is undefined')
    """
    return _flip_exposures(as_image(reference, "reference"))


def _flip_exposures(r: np.ndarray) -> FlipExposures | Undefined:
    """:func:`flip_exposures` of a checked float32 reference."""
    y = (r[..., 0] * np.float32(REC709_LUMINANCE[0]) + r[..., 1] * np.float32(REC709_LUMINANCE[1])
         + r[..., 2] * np.float32(REC709_LUMINANCE[2])).ravel()
    y_max = float(y.max()) if y.size else 0.0
    if not y_max > 0:
        return Undefined("FLIP (HDR): the reference is black; its exposure range is undefined")
    median = float(_upper_median(y))
    if not median > FLIP_DARK_MEDIAN * y_max:           # mostly black: the median of the lit pixels
        median = float(_upper_median(y[y > FLIP_DARK_MEDIAN * y_max]))
    k = _flip_exposure_constant()
    start, stop = k - math.log2(y_max), k - math.log2(median)
    return FlipExposures(start, stop, int(min(MAX_FLIP_EXPOSURES, max(2, math.ceil(stop - start)))))


def _upper_median(values: np.ndarray):
    return np.partition(values, values.size // 2)[values.size // 2]


def _flip_map(reference, test, mode: str, exposures) -> np.ndarray | Undefined:
    """FLIP's per-pixel error on checked inputs, or :class:`Undefined` (HDR, black reference).

    Every case where FLIP's C++ side would exit the interpreter (a bad mode, a black or
    degenerate reference) is decided here, before it is called."""
    import flip_evaluator     # heavy (a compiled extension): only when FLIP is measured
    mode = str(mode).upper()
    if mode not in ("HDR", "LDR"):
        raise InputError(f"FLIP mode must be HDR or LDR, got {mode!r}")
    if mode == "LDR":
        values, _, _ = flip_evaluator.evaluate(shared_srgb(reference), shared_srgb(test), "LDR", applyMagma=False,
                                               computeMeanError=False)
    else:
        exposures = _flip_exposures(reference) if exposures is None else exposures
        if isinstance(exposures, Undefined):
            return exposures
        start, stop, count = _checked_exposures(exposures)
        params = {"startExposure": start, "stopExposure": stop, "numExposures": count}
        # the mean is ours (it may be over a mask): FLIP need not compute its own
        values, _, _ = flip_evaluator.evaluate(reference, test, "HDR", applyMagma=False, computeMeanError=False,
                                               parameters=params)
    values = np.asarray(values, dtype=np.float32)
    return values[:, :, 0] if values.ndim == 3 else values


def _checked_exposures(exposures) -> FlipExposures:
    """``exposures`` as FLIP may take them: finite, start ≤ stop, 2 to 24 of them (else it may exit())."""
    try:
        start, stop, count = (float(v) for v in exposures)
    except (TypeError, ValueError):
        raise InputError(f"FLIP exposures must be (start, stop, count), got {exposures!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop) and count == int(count)
            and 2 <= count <= MAX_FLIP_EXPOSURES):
        raise InputError(f"FLIP exposures must be finite with 2 to {MAX_FLIP_EXPOSURES} of them, got {exposures!r}")
    return FlipExposures(start, max(stop, start), int(count))


def flip_map(reference, test, mode: str = "HDR", exposures: FlipExposures | None = None) -> np.ndarray:
    """Per-pixel FLIP error in [0, 1] (HxW float32), HDR on linear values or LDR on sRGB.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mode : {"HDR", "LDR"}, optional
        HDR-FLIP on radiance (default) or LDR-FLIP on the sRGB-encoded images.
    exposures : FlipExposures, optional
        HDR only: from :func:`flip_exposures` of this reference (default: computed).

    Returns
    -------
    numpy.ndarray
        HxW FLIP error, unitless.

    Raises
    ------
    InputError
        HDR against a black reference: there is no map.

    References
    ----------
    P. Andersson, J. Nilsson, T. Akenine-Möller, M. Oskarsson, K. Åström and
    M. D. Fairchild, "FLIP: A difference evaluator for alternating images", Proc. ACM
    Comput. Graph. Interact. Tech. 3(2) (HPG), 2020; and :func:`flip_exposures`.

    Examples
    --------
    >>> flip_map(np.full((4, 4, 3), 0.5), np.full((4, 4, 3), 0.5)).max()
    0.0
    """
    r, t, _ = check_pair(reference, test)
    values = _flip_map(r, t, mode, exposures)
    if isinstance(values, Undefined):
        raise InputError(values.reason)
    return values


@registered("lower", "", "FLIP, HDR")
def flip(reference, test, mask=None, mode: str = "HDR", exposures: FlipExposures | None = None,
         return_map: bool = False):
    """Mean FLIP error: 0 when flipping between the images shows nothing, 1 at most.

    HDR-FLIP tone-maps both images at several exposures (FLIP's own choice, from the
    reference: :func:`flip_exposures`) and keeps the worst LDR-FLIP error per pixel.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.
    mode : {"HDR", "LDR"}, optional
        HDR-FLIP on radiance (default) or LDR-FLIP on the sRGB-encoded images.
    exposures : FlipExposures, optional
        HDR only: :func:`flip_exposures` of this reference, to compute once and reuse
        for every test compared with it (default: computed here; the same value).
    return_map : bool, optional
        Also return the per-pixel map the mean was taken over (as pbrt returns an
        error image with its metric), so that a caller that draws it computes FLIP once.

    Returns
    -------
    float or (float, numpy.ndarray or None)
        Mean FLIP error in [0, 1], {unit}; :class:`Undefined` (NaN, with the reason)
        in HDR against a black reference. With ``return_map``: the value and the HxW
        map (None where the value is undefined).

    References
    ----------
    As :func:`flip_map`.

    Examples
    --------
    >>> r = np.full((4, 4, 3), 0.5, dtype=np.float32)
    >>> flip(r, r)
    0.0
    >>> value, error_map = flip(r, r * 0.5, return_map=True)
    >>> 0 < value < 1, error_map.shape
    (True, (4, 4))
    >>> flip(np.zeros_like(r), r)
    Undefined('FLIP (HDR): the reference is black; its exposure range is undefined')
    """
    values = _flip_map(reference, test, mode, exposures)
    if isinstance(values, Undefined):
        return (values, None) if return_map else values
    value = masked_mean(values, mask)
    return (value, values) if return_map else value


def flip_after_display(reference, test, displays=None) -> list[dict]:
    """The perceived gap after each display: FLIP-LDR of the two *displayed* pictures,
    next to HDR-FLIP of the radiance (which tries every exposure itself).

    Parameters
    ----------
    reference, test : HxWx3 linear radiance.
    displays : iterable of :class:`compare.image.display.Display` (default: 0 EV under each tone curve).

    Returns
    -------
    list of dict ``{"display", "exposure", "tonemap", "flip_ldr"}`` and a last row
    ``{"display": "HDR-FLIP", "flip_hdr": ...}``.
    """
    r, t, _ = check_pair(reference, test)
    displays = list(displays) if displays is not None else [display.Display(0.0, c) for c in display.TONEMAPS]
    rows = []
    for d in displays:           # each value remembered inside memo.remembering (a warm lecture build)
        value = memo.evaluate(_DISPLAYED_FLIP, r, t, None, {"exposure": d.exposure, "tonemap": d.tonemap}, False)
        rows.append({"display": d.label, "exposure": d.exposure, "tonemap": d.tonemap, "flip_ldr": float(value)})
    rows.append({"display": "HDR-FLIP", "flip_hdr": memo.evaluate(METRICS["flip"], r, t, None, {}, False)})
    return rows


def _displayed_flip_ldr(reference, test, mask=None, exposure: float = 0.0, tonemap: str = "clip") -> float:
    """FLIP-LDR of the two pictures shown at ``exposure`` EV with ``tonemap`` (checked inputs; no mask)."""
    import flip_evaluator     # heavy (a compiled extension): loaded by the metric that needs it
    shown = display.Display(exposure, tonemap)
    return float(flip_evaluator.evaluate(display.encode(reference, shown), display.encode(test, shown), "LDR",
                                         applyMagma=False)[1])


# a row of flip_after_display, in the form the memo keys (not in METRICS: not a metric of the tables)
_DISPLAYED_FLIP = Metric("flip_after_display", _displayed_flip_ldr, "lower", "",
                         "FLIP, LDR on the pictures a display shows", _displayed_flip_ldr)


@registered("lower", "", "FLIP, LDR on sRGB images")
def flip_ldr(reference, test, mask=None) -> float:
    """Mean FLIP error of the sRGB-encoded images (FLIP's LDR mode).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images; each is encoded as :func:`compare.image.io.srgb` does.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        Mean LDR-FLIP error in [0, 1], {unit}.

    References
    ----------
    As :func:`flip_map`.

    Examples
    --------
    >>> flip_ldr(np.zeros((4, 4, 3)), np.zeros((4, 4, 3)))
    0.0
    """
    return METRICS["flip"].unchecked(reference, test, mask, mode="LDR")


