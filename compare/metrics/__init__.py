r"""Image metrics: one function per metric, numpy in, a float out.

Every metric has the signature ``metric(reference, test, mask=None, **options)``:

- ``reference``, ``test``: float32 HxWx3 linear RGB radiance (checked once, at the
  public entry: same shape, not empty, finite, non-negative — NaN never averages
  silently);
- ``mask``: optional HxW boolean array; the metric is then computed over those
  pixels only (a per-region metric);
- ``options``: keywords of that metric only (``epsilon`` of relMSE and MAPE, ``mode``
  and ``exposures`` of FLIP); :func:`compute` hands each metric the options its
  signature names, as colour-science's ``filter_kwargs`` does;
- returns a Python float, in the unit the metric is registered with — the one place
  a unit is written: it appears in the metric's docstring (Returns) and in
  ``METRICS[name].unit``. A metric that has no value for a pair (FLIP or missing
  energy against a black reference) returns :class:`Undefined`, a NaN that says why,
  so that every other metric of the pair is still reported.

Metrics on *display* values (PSNR, SSIM, FLIP-LDR, ΔE2000) first clip to [0, 1] and
(all but ΔE2000) apply the sRGB OETF, as a viewer would: :func:`compare.image.io.srgb`,
computed here in float32 (:func:`display_srgb`, equal to it to 3e-7).
Metrics on *radiance* (MSE, RMSE, MAE, relMSE, MAPE, SMAPE, FLIP-HDR, missing
energy) use the linear values; "radiance" is the unit of the images' pixel values.

:func:`compute` derives what several metrics need (the sRGB encoding of each image,
its CIE L*a*b*) once per pair and shares it; a metric called alone derives its own; inside
:func:`sharing` every compute() shares them (a reference measured against many tests).

:data:`METRICS` is the registry; :func:`compute` evaluates several at once.

Examples
--------
>>> import numpy as np
>>> reference = np.full((8, 8, 3), 0.5, dtype=np.float32)
>>> test = np.full((8, 8, 3), 0.4, dtype=np.float32)
>>> values = compute(reference, test, ["mse", "missing_energy"])
>>> {name: round(value, 4) for name, value in values.items()}
{'mse': 0.01, 'missing_energy': 0.2}
>>> METRICS["mse"].unit
'radiance²'
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import inspect
import math
from typing import Callable, NamedTuple

import numpy as np

from local_shading.errors import InputError
from local_shading.params import parse_number

from ..image import display
from ..image.pixels import REC709_LUMINANCE, as_image, luminance
from . import ciede2000

__all__ = ["check_epsilon", "check_pair", "luminance", "compute", "DEFAULT_METRICS", "delta_e2000", "delta_e2000_map",
           "display_srgb", "filter_options", "flip", "flip_after_display", "FLIP_DARK_MEDIAN",
           "flip_exposures", "flip_ldr", "flip_map", "FlipExposures", "mae", "mape", "MAX_FLIP_EXPOSURES",
           "Metric", "METRICS", "missing_energy", "mse", "parse_names", "psnr", "relmse", "RELMSE_EPSILON",
           "rmse", "sharing", "smape", "SRGB_LINEAR_LIMIT", "ssim", "ssim_map", "SSIM_WINDOW", "Undefined"]

RELMSE_EPSILON = 0.01
# FLIP runs one LDR-FLIP per exposure; an image spanning 1e-30..1e30 would ask for hundreds
MAX_FLIP_EXPOSURES = 24
# a reference whose median luminance is at most this fraction of its maximum is "mostly black"
# for FLIP: its own exposure choice (stop exposure from the median) would be undefined
FLIP_DARK_MEDIAN = 1e-6
# SSIM's window (scikit-image's default, 7x7): smaller images have no SSIM
SSIM_WINDOW = 7
# the sRGB OETF (IEC 61966-2-1) as colour-science writes it: 12.92 x up to this, then 1.055 x^(1/2.4) − 0.055
SRGB_LINEAR_LIMIT = 0.0031308


class Undefined(float):
    """A metric value that does not exist for this pair: NaN, with the ``reason`` to show.

    It is a float (NaN), so tables, JSON (``"nan"``) and arithmetic treat it as any
    missing value; ``value.reason`` says why.

    Examples
    --------
    >>> value = Undefined("the reference is black")
    >>> math.isnan(value), value.reason
    (True, 'the reference is black')
    """

    reason: str

    def __new__(cls, reason: str):
        value = super().__new__(cls, math.nan)
        value.reason = reason
        return value

    def __reduce__(self):          # pickles (process pools) with its reason
        return (Undefined, (self.reason,))

    def __repr__(self) -> str:
        return f"Undefined({self.reason!r})"

    __str__ = float.__repr__


def check_pair(reference, test, mask=None):
    """Validate an image pair (and mask); returns float32 reference, test and a boolean mask or None.

    Raises :class:`~local_shading.errors.InputError` with one line for images of
    different sizes, empty images, NaN, infinite or negative pixels, and a mask of
    another size or that selects no pixel.
    """
    ref = as_image(reference, "reference")
    tst = as_image(test, "test")
    if ref.shape != tst.shape:
        raise InputError(f"image sizes differ: reference is {ref.shape[1]}x{ref.shape[0]}, "
                         f"test is {tst.shape[1]}x{tst.shape[0]}")
    if ref.size == 0:
        raise InputError(f"the images are empty ({ref.shape[1]}x{ref.shape[0]} pixels)")
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != ref.shape[:2]:
            raise InputError(f"mask is {mask.shape[::-1]}, images are {ref.shape[1]}x{ref.shape[0]}")
        if not mask.any():
            raise InputError("mask selects no pixel")
    return ref, tst, mask


def check_epsilon(value, what: str = "epsilon of relMSE and MAPE") -> float:
    """ε of relMSE and MAPE (the guard of their denominators): a positive finite number, given as a
    number or as text (a command line's); anything else is one :class:`InputError` naming ``what``.
    The one check of ε: the command line, ``lightgap compare``, research reports and sweeps use it.

    Examples
    --------
    >>> check_epsilon("0.1", "--epsilon")
    0.1
    >>> check_epsilon(0, "--epsilon")
    Traceback (most recent call last):
    ...
    local_shading.errors.InputError: --epsilon must be positive, got 0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, str)):
        raise InputError(f"{what} must be a positive number, got {value!r}")
    number = parse_number(value, what)
    if not number > 0:
        raise InputError(f"{what} must be positive, got {value!r}")
    return float(number)


def _mean(per_pixel: np.ndarray, mask) -> float:
    """Mean of an HxW or HxWxC map over all pixels (and channels), or over ``mask``."""
    values = per_pixel if mask is None else per_pixel[mask]
    return float(np.mean(values, dtype=np.float64))


# -- images derived from a pair, shared by the metrics of one compute() ---------------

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


def _srgb(image):
    return _derived("srgb", image, display_srgb)


def _lab(image):
    return _derived("lab", image, ciede2000.lab_planes)


# -- the registry ---------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Metric:
    name: str
    function: Callable[..., float]     # the public metric: checks its inputs, then measures
    better: str                        # "lower" or "higher"
    unit: str                          # "" for unitless
    summary: str
    unchecked: Callable[..., float]    # the same on inputs already checked by check_pair

    def options(self) -> tuple[str, ...]:
        """The keyword options this metric takes (besides reference, test, mask)."""
        names = inspect.signature(self.unchecked).parameters
        return tuple(n for n in names if n not in ("reference", "test", "mask"))


METRICS: dict[str, Metric] = {}


def _metric(better: str, unit: str, summary: str):
    """Register a metric written on checked inputs; returns its public, checking form.

    The unit is written here only: it replaces ``{unit}`` in the docstring."""
    def register(unchecked):
        @functools.wraps(unchecked)
        def metric(reference, test, mask=None, **options):
            reference, test, mask = check_pair(reference, test, mask)
            if "epsilon" in options:
                options["epsilon"] = check_epsilon(options["epsilon"])
            return unchecked(reference, test, mask, **options)
        metric.__doc__ = unchecked.__doc__.replace("{unit}", unit or "unitless")
        METRICS[unchecked.__name__] = Metric(unchecked.__name__, metric, better, unit, summary, unchecked)
        return metric
    return register


# -- radiance errors ------------------------------------------------------------------

@_metric("lower", "radiance²", "mean squared error")
def mse(reference, test, mask=None) -> float:
    """Mean squared error: the mean over pixels and channels of (t − r)².

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images, r and t.
    mask : array_like of bool, optional
        HxW: the pixels to average over (default: all).

    Returns
    -------
    float
        MSE, in {unit}.

    References
    ----------
    The textbook estimator error; e.g. M. Pharr, W. Jakob and G. Humphreys,
    *Physically Based Rendering*, 4th ed., MIT Press, 2023, ch. 2 (the error of
    Monte Carlo estimators: MSE = variance + bias²).

    Examples
    --------
    >>> round(mse(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.6)), 6)
    0.01
    """
    return _mean((test.astype(np.float64) - reference) ** 2, mask)


@_metric("lower", "radiance", "root mean squared error")
def rmse(reference, test, mask=None) -> float:
    """Root mean squared error, √MSE.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        RMSE, in {unit}.

    References
    ----------
    As :func:`mse`.

    Examples
    --------
    >>> round(rmse(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.6)), 6)
    0.1
    """
    return math.sqrt(METRICS["mse"].unchecked(reference, test, mask))


@_metric("lower", "radiance", "mean absolute error")
def mae(reference, test, mask=None) -> float:
    """Mean absolute error: the mean over pixels and channels of |t − r|.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        MAE, in {unit}.

    References
    ----------
    The L1 error; e.g. C. J. Willmott and K. Matsuura, "Advantages of the mean absolute
    error (MAE) over the root mean square error (RMSE)", Climate Research 30, 2005.

    Examples
    --------
    >>> round(mae(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.25)), 6)
    0.25
    """
    return _mean(np.abs(test.astype(np.float64) - reference), mask)


@_metric("lower", "", f"relative MSE, (t−r)²/(r²+ε), ε={RELMSE_EPSILON}")
def relmse(reference, test, mask=None, epsilon: float = RELMSE_EPSILON) -> float:
    """Relative MSE: the mean of (t − r)² / (r² + ε).

    The ε convention of tev and SimpleImageIO; other papers use ε = 1e-2 on the
    mean or 1e-3 — state ε with the number.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.
    epsilon : float, optional
        ε > 0, in radiance², keeps dark pixels from dominating (default 0.01).

    Returns
    -------
    float
        relMSE, {unit}.

    References
    ----------
    F. Rousselle, C. Knaus and M. Zwicker, "Adaptive sampling and reconstruction
    using greedy error minimization", ACM TOG 30(6) (SIGGRAPH Asia), 2011.

    Examples
    --------
    >>> r, t = np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.6)
    >>> round(relmse(r, t), 6), round(relmse(r, t, epsilon=0.25), 6)
    (0.038462, 0.02)
    """
    r = reference.astype(np.float64)
    return _mean((test - r) ** 2 / (r * r + epsilon), mask)


@_metric("lower", "", f"mean absolute percentage error, |t−r|/(r+ε), ε={RELMSE_EPSILON}")
def mape(reference, test, mask=None, epsilon: float = RELMSE_EPSILON) -> float:
    """Mean absolute percentage error: the mean of |t − r| / (r + ε), as a fraction (not ×100).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.
    epsilon : float, optional
        ε > 0, in radiance, keeps black reference pixels finite (default 0.01).

    Returns
    -------
    float
        MAPE, {unit} (0.1 is 10 %).

    References
    ----------
    A. de Myttenaere, B. Golden, B. Le Grand and F. Rossi, "Mean absolute percentage
    error for regression models", Neurocomputing 192, 2016.

    Examples
    --------
    >>> round(mape(np.full((2, 2, 3), 0.49), np.full((2, 2, 3), 0.539)), 6)
    0.098
    """
    r = reference.astype(np.float64)
    return _mean(np.abs(test - r) / (r + epsilon), mask)


@_metric("lower", "", "symmetric MAPE, 2|t−r|/(|t|+|r|)")
def smape(reference, test, mask=None) -> float:
    """Symmetric MAPE: the mean of 2|t − r| / (|t| + |r|); a pixel black in both counts 0.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to average over.

    Returns
    -------
    float
        SMAPE in [0, 2], {unit}.

    References
    ----------
    J. S. Armstrong, *Long-range forecasting: from crystal ball to computer*, 2nd ed.,
    Wiley, 1985 (the "adjusted MAPE"); S. Makridakis, "Accuracy measures: theoretical
    and practical concerns", Int. J. Forecasting 9(4), 1993.

    Examples
    --------
    >>> smape(np.full((2, 2, 3), 1.0), np.full((2, 2, 3), 3.0))
    1.0
    >>> smape(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))
    0.0
    """
    r, t = reference.astype(np.float64), test.astype(np.float64)
    denominator = np.abs(t) + np.abs(r)
    ratio = np.divide(2.0 * np.abs(t - r), denominator, out=np.zeros_like(r), where=denominator > 0)
    return _mean(ratio, mask)


# -- display-referred errors ----------------------------------------------------------

@_metric("higher", "dB", "PSNR of sRGB images, peak 1")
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
    err = _mean((_srgb(test).astype(np.float64) - _srgb(reference)) ** 2, mask)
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
    _, full = structural_similarity(_srgb(reference), _srgb(test), channel_axis=-1, data_range=1.0, full=True)
    return full.mean(axis=2)


def _check_ssim_size(image) -> None:
    if min(image.shape[:2]) < SSIM_WINDOW:
        raise InputError(f"SSIM needs images of at least {SSIM_WINDOW}x{SSIM_WINDOW} pixels, "
                         f"got {image.shape[1]}x{image.shape[0]}")


@_metric("higher", "", "SSIM of sRGB images")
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
        return _mean(_ssim_map(reference, test), mask)
    _check_ssim_size(reference)
    return float(structural_similarity(_srgb(reference), _srgb(test), channel_axis=-1, data_range=1.0))


class FlipExposures(NamedTuple):
    """The exposures HDR-FLIP tone-maps at: ``count`` stops from ``start`` to ``stop``."""
    start: float
    stop: float
    count: int


@functools.lru_cache(maxsize=1)
def _flip_exposure_constant() -> float:
    """log2 of FLIP's x_max for its ACES tone mapper: start exposure = K − log2(Y_max).

    Read off FLIP itself on a grey image, so that :func:`flip_exposures` matches what
    FLIP computes on a healthy image."""
    import flip_evaluator     # heavy (a compiled extension): only when FLIP is measured
    grey = np.full((8, 8, 3), 0.5, dtype=np.float32)
    _, _, params = flip_evaluator.evaluate(grey, grey, "HDR", applyMagma=False)
    return params["startExposure"] + math.log2(0.5)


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
        values, _, _ = flip_evaluator.evaluate(_srgb(reference), _srgb(test), "LDR", applyMagma=False,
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


@_metric("lower", "", "FLIP, HDR")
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
    value = _mean(values, mask)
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
    import flip_evaluator     # heavy (a compiled extension): loaded by the metric that needs it
    r, t, _ = check_pair(reference, test)
    displays = list(displays) if displays is not None else [display.Display(0.0, c) for c in display.TONEMAPS]
    rows = []
    for d in displays:
        value = flip_evaluator.evaluate(display.encode(r, d), display.encode(t, d), "LDR", applyMagma=False)[1]
        rows.append({"display": d.label, "exposure": d.exposure, "tonemap": d.tonemap,
                     "flip_ldr": float(value)})
    rows.append({"display": "HDR-FLIP", "flip_hdr": flip(r, t)})
    return rows


@_metric("lower", "", "FLIP, LDR on sRGB images")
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


def delta_e2000_map(reference, test) -> np.ndarray:
    """Per-pixel CIEDE2000 colour difference of the display-clipped images (HxW).

    Linear sRGB clipped to [0, 1] → CIE XYZ (D65) → CIE L*a*b* → ΔE00, by
    :mod:`compare.metrics.ciede2000`: colour-science's ``delta_E(method="CIE 2000")`` of its
    ``XYZ_to_Lab(RGB_to_XYZ(...))`` to 1e-9 ΔE, five times faster.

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
    return ciede2000.delta_e2000(_lab(reference), _lab(test))


@_metric("lower", "ΔE", "mean CIEDE2000")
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
    return _mean(_delta_e2000_map(reference, test), mask)


@_metric("lower", "", "1 − ΣY(test)/ΣY(reference)")
def missing_energy(reference, test, mask=None) -> float:
    """Fraction of the reference's light the test lacks: 1 − Σ Y(test) / Σ Y(reference).

    lightgap's own definition (no paper defines it): the share of the reference's
    total luminance Y (Rec. 709, :func:`luminance`) that the test does not have —
    what local illumination leaves out. 0: the same total light; 0.4: the test
    misses 40 % of it; negative: the test has more.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to sum over.

    Returns
    -------
    float
        Missing energy, a fraction ({unit}, at most 1); :class:`Undefined` when the
        reference is black (its luminance sums to 0).

    References
    ----------
    lightgap's own; the luminance weights are ITU-R BT.709-6's.

    Examples
    --------
    >>> round(missing_energy(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.2)), 6)
    0.6
    >>> missing_energy(np.zeros((2, 2, 3)), np.ones((2, 2, 3)))
    Undefined('missing energy: the reference is black (its luminance sums to 0)')
    """
    y_ref, y_test = luminance(reference), luminance(test)
    if mask is not None:
        y_ref, y_test = y_ref[mask], y_test[mask]
    total = y_ref.sum()
    if total <= 0:
        return Undefined("missing energy: the reference is black (its luminance sums to 0)")
    return float(1.0 - y_test.sum() / total)


DEFAULT_METRICS = ("mse", "relmse", "psnr", "ssim", "flip", "delta_e2000", "missing_energy")


def parse_names(names) -> list[str]:
    """Metric names from a list or a comma-separated string; ``all`` means every metric.

    Examples
    --------
    >>> parse_names("mse, flip")
    ['mse', 'flip']
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = list(names)
    if names == ["all"]:
        return list(METRICS)
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise InputError(f"unknown metric {', '.join(unknown)} (valid: {', '.join(METRICS)}, all)")
    if not names:
        raise InputError("no metric named")
    return names


def filter_options(metric: Metric, options: dict) -> dict:
    """The subset of ``options`` that ``metric``'s signature names (colour's ``filter_kwargs``).

    Examples
    --------
    >>> filter_options(METRICS["relmse"], {"epsilon": 0.1, "exposures": None})
    {'epsilon': 0.1}
    >>> filter_options(METRICS["mse"], {"epsilon": 0.1})
    {}
    """
    accepted = metric.options()
    return {k: v for k, v in options.items() if k in accepted}


def compute(reference, test, names=DEFAULT_METRICS, mask=None, return_maps: bool = False,
            **options):
    """Evaluate the named metrics on one pair; returns {name: value} in the order asked.

    The pair is checked once; each metric gets the ``options`` its signature names
    (:func:`filter_options`): ``epsilon`` reaches relMSE and MAPE, ``exposures`` FLIP.
    An option no metric takes is refused.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    names : str or sequence of str, optional
        Metric names, a comma-separated string, or ``"all"`` (default: DEFAULT_METRICS).
    mask : array_like of bool, optional
        HxW: the pixels every metric averages over.
    return_maps : bool, optional
        Also return the per-pixel maps the metrics computed on the way ({"flip": map}
        when ``flip`` is asked for), so that a caller drawing them does not compute
        them again.
    **options
        Keyword options of the metrics, e.g. ``epsilon=0.01``.

    Returns
    -------
    dict or (dict, dict)
        {name: value} in each metric's unit (``METRICS[name].unit``); with
        ``return_maps``, also {name: HxW map or None}.

    Examples
    --------
    >>> r = np.full((8, 8, 3), 0.5, dtype=np.float32)
    >>> values, maps = compute(r, r * 0.5, ["relmse", "flip"], epsilon=0.25, return_maps=True)
    >>> round(values["relmse"], 4), maps["flip"].shape
    (0.125, (8, 8))
    """
    reference, test, mask = check_pair(reference, test, mask)
    chosen = [METRICS[name] for name in parse_names(names)]
    known = {option for metric in METRICS.values() for option in metric.options()} - {"return_map"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise InputError(f"unknown metric option {', '.join(unknown)} (valid: {', '.join(sorted(known))})")
    if "epsilon" in options:
        options["epsilon"] = check_epsilon(options["epsilon"])
    values, maps = {}, {}
    with sharing():
        for metric in chosen:
            own = filter_options(metric, options)
            if return_maps and "return_map" in metric.options():
                values[metric.name], maps[metric.name] = metric.unchecked(reference, test, mask, return_map=True,
                                                                          **own)
            else:
                values[metric.name] = metric.unchecked(reference, test, mask, **own)
    return (values, maps) if return_maps else values
