"""Image metrics: one function per metric, numpy in, a float out.

Every metric has the signature ``metric(reference, test, mask=None, **options)``:

- ``reference``, ``test``: float32 HxWx3 linear RGB radiance (checked: same
  shape, finite, non-negative — NaN never averages silently);
- ``mask``: optional HxW boolean array; the metric is then computed over those
  pixels only (a per-region metric);
- returns a Python float.

Metrics on *display* values (PSNR, SSIM, FLIP-LDR, ΔE2000) first apply
:func:`compare.images.srgb` (clip to [0, 1], sRGB OETF), as a viewer would.
Metrics on *radiance* (MSE, RMSE, MAE, relMSE, MAPE, SMAPE, FLIP-HDR, missing
energy) use the linear values.

:data:`METRICS` is the registry; :func:`compute` evaluates several at once.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Callable

import numpy as np

from local_shading.errors import InputError

from .images import as_image, srgb

RELMSE_EPSILON = 0.01
MAX_FLIP_EXPOSURES = 24
REC709_LUMINANCE = np.array([0.2126, 0.7152, 0.0722], dtype=np.float64)


def luminance(image: np.ndarray) -> np.ndarray:
    """Relative luminance Y of linear Rec. 709 / sRGB primaries (ITU-R BT.709-6), HxW float64."""
    return np.asarray(image, dtype=np.float64) @ REC709_LUMINANCE


def check_pair(reference, test, mask=None):
    """Validate an image pair (and mask); returns float32 reference, test and a boolean mask or None."""
    ref = as_image(reference, "reference")
    tst = as_image(test, "test")
    if ref.shape != tst.shape:
        raise InputError(f"image sizes differ: reference is {ref.shape[1]}x{ref.shape[0]}, "
                         f"test is {tst.shape[1]}x{tst.shape[0]}")
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != ref.shape[:2]:
            raise InputError(f"mask is {mask.shape[::-1]}, images are {ref.shape[1]}x{ref.shape[0]}")
        if not mask.any():
            raise InputError("mask selects no pixel")
    return ref, tst, mask


def _mean(per_pixel: np.ndarray, mask) -> float:
    """Mean of an HxW or HxWxC map over all pixels (and channels), or over ``mask``."""
    values = per_pixel if mask is None else per_pixel[mask]
    return float(np.mean(values, dtype=np.float64))


# -- radiance errors ------------------------------------------------------------------

def mse(reference, test, mask=None) -> float:
    """Mean squared error, mean over pixels and channels of (t − r)². Units: radiance²."""
    r, t, mask = check_pair(reference, test, mask)
    return _mean((t.astype(np.float64) - r) ** 2, mask)


def rmse(reference, test, mask=None) -> float:
    """Root mean squared error, sqrt(MSE). Units: radiance."""
    return math.sqrt(mse(reference, test, mask))


def mae(reference, test, mask=None) -> float:
    """Mean absolute error, mean of |t − r|. Units: radiance."""
    r, t, mask = check_pair(reference, test, mask)
    return _mean(np.abs(t.astype(np.float64) - r), mask)


def relmse(reference, test, mask=None, epsilon: float = RELMSE_EPSILON) -> float:
    """Relative MSE, mean of (t − r)² / (r² + ε), ε = 0.01 by default. Unitless.

    The ε convention of tev and SimpleImageIO; other papers use ε = 1e-2 on the
    mean or 1e-3 — state ε with the number. Reference: Rousselle, Knaus and
    Zwicker, "Adaptive sampling and reconstruction using greedy error
    minimization", SIGGRAPH Asia 2011."""
    r, t, mask = check_pair(reference, test, mask)
    r = r.astype(np.float64)
    return _mean((t - r) ** 2 / (r * r + epsilon), mask)


def mape(reference, test, mask=None, epsilon: float = RELMSE_EPSILON) -> float:
    """Mean absolute percentage error, mean of |t − r| / (r + ε), as a fraction (not ×100)."""
    r, t, mask = check_pair(reference, test, mask)
    r = r.astype(np.float64)
    return _mean(np.abs(t - r) / (r + epsilon), mask)


def smape(reference, test, mask=None) -> float:
    """Symmetric MAPE, mean of 2|t − r| / (|t| + |r|), in [0, 2]; a pixel black in both counts 0."""
    r, t, mask = check_pair(reference, test, mask)
    r, t = r.astype(np.float64), t.astype(np.float64)
    denominator = np.abs(t) + np.abs(r)
    ratio = np.divide(2.0 * np.abs(t - r), denominator, out=np.zeros_like(r), where=denominator > 0)
    return _mean(ratio, mask)


def missing_energy(reference, test, mask=None) -> float:
    """Fraction of the reference's light the test lacks: 1 − Σ Y(test) / Σ Y(reference).

    Y is Rec. 709 luminance. 0: same total light; 0.4: the test misses 40 % of
    it (what local illumination leaves out); negative: the test has more."""
    r, t, mask = check_pair(reference, test, mask)
    y_ref, y_test = luminance(r), luminance(t)
    if mask is not None:
        y_ref, y_test = y_ref[mask], y_test[mask]
    total = y_ref.sum()
    if total <= 0:
        raise InputError("missing energy: the reference is black (its luminance sums to 0)")
    return float(1.0 - y_test.sum() / total)


# -- display-referred errors ----------------------------------------------------------

def psnr(reference, test, mask=None) -> float:
    """Peak signal-to-noise ratio in dB of the sRGB-encoded images, peak 1: 10 log10(1 / MSE).

    Identical images give +inf."""
    r, t, mask = check_pair(reference, test, mask)
    err = _mean((srgb(t).astype(np.float64) - srgb(r)) ** 2, mask)
    return math.inf if err == 0 else 10.0 * math.log10(1.0 / err)


def ssim_map(reference, test) -> np.ndarray:
    """Per-pixel SSIM (mean over channels) of the sRGB-encoded images, data range 1.

    Reference: Wang, Bovik, Sheikh and Simoncelli, "Image quality assessment:
    from error visibility to structural similarity", IEEE TIP 13(4), 2004
    (computed by scikit-image, 7x7 window)."""
    from skimage.metrics import structural_similarity
    r, t, _ = check_pair(reference, test)
    if min(r.shape[:2]) < 7:
        raise InputError(f"SSIM needs images of at least 7x7 pixels, got {r.shape[1]}x{r.shape[0]}")
    _, full = structural_similarity(srgb(r), srgb(t), channel_axis=-1, data_range=1.0, full=True)
    return full.mean(axis=2)


def ssim(reference, test, mask=None) -> float:
    """Mean SSIM of the sRGB-encoded images (1: identical; lower is worse).

    Without a mask this is scikit-image's mean SSIM (which leaves out a border of
    half a window); with one, the mean of :func:`ssim_map` over the mask."""
    from skimage.metrics import structural_similarity
    r, t, mask = check_pair(reference, test, mask)
    if mask is not None:
        return _mean(ssim_map(r, t), mask)
    if min(r.shape[:2]) < 7:
        raise InputError(f"SSIM needs images of at least 7x7 pixels, got {r.shape[1]}x{r.shape[0]}")
    return float(structural_similarity(srgb(r), srgb(t), channel_axis=-1, data_range=1.0))


@functools.lru_cache(maxsize=1)
def _flip_exposure_constant() -> float:
    """log2 of FLIP's x_max for its ACES tone mapper: start exposure = K − log2(Y_max).

    Read off FLIP itself on a grey image, so the guarded path below matches what
    FLIP would compute on a healthy image."""
    import flip_evaluator
    grey = np.full((8, 8, 3), 0.5, dtype=np.float32)
    _, _, params = flip_evaluator.evaluate(grey, grey, "HDR", applyMagma=False)
    return params["startExposure"] + math.log2(0.5)


def flip_map(reference, test, mode: str = "HDR") -> np.ndarray:
    """Per-pixel FLIP error in [0, 1] (HxW float32), HDR on linear values or LDR on sRGB.

    Guarded: FLIP's C++ side exits the interpreter on a bad mode or a degenerate
    reference, so those are checked here. A reference whose median luminance is 0
    (mostly black) gets exposures from the median of its lit pixels instead, and the
    number of exposures is capped at 24 (FLIP runs one LDR-FLIP per exposure; an
    image spanning 1e-30..1e30 would otherwise take hundreds). Other images get
    exactly FLIP's own parameters.
    Reference: Andersson et al., "FLIP: A difference evaluator for alternating
    images", HPG 2020; "Visualizing errors in rendered high dynamic range images",
    Eurographics 2021."""
    import flip_evaluator
    r, t, _ = check_pair(reference, test)
    mode = mode.upper()
    if mode not in ("HDR", "LDR"):
        raise InputError(f"FLIP mode must be HDR or LDR, got {mode!r}")
    if mode == "LDR":
        flip, _, _ = flip_evaluator.evaluate(srgb(r), srgb(t), "LDR", applyMagma=False)
    else:
        y = luminance(r)
        y_max = float(y.max())
        if y_max <= 0:
            raise InputError("FLIP (HDR): the reference is black; FLIP's exposure range is undefined")
        median = float(np.median(y))
        degenerate = median <= 1e-6 * y_max
        if degenerate:
            median = float(np.median(y[y > 1e-6 * y_max]))
        k = _flip_exposure_constant()
        start, stop = k - math.log2(y_max), k - math.log2(median)
        exposures = max(2, math.ceil(stop - start))
        params = {}
        if degenerate or exposures > MAX_FLIP_EXPOSURES:
            # FLIP's own choice would be undefined (median 0) or take minutes (one LDR-FLIP per exposure)
            params = {"startExposure": start, "stopExposure": max(stop, start),
                      "numExposures": int(min(MAX_FLIP_EXPOSURES, exposures))}
        flip, _, _ = flip_evaluator.evaluate(r, t, "HDR", applyMagma=False, parameters=params)
    flip = np.asarray(flip, dtype=np.float32)
    return flip[:, :, 0] if flip.ndim == 3 else flip


def flip(reference, test, mask=None, mode: str = "HDR") -> float:
    """Mean FLIP error (0: indistinguishable when flipping between the images; 1: maximal)."""
    r, t, mask = check_pair(reference, test, mask)
    return _mean(flip_map(r, t, mode), mask)


def flip_ldr(reference, test, mask=None) -> float:
    """Mean FLIP error of the sRGB-encoded images (FLIP's LDR mode)."""
    return flip(reference, test, mask, mode="LDR")


def delta_e2000_map(reference, test) -> np.ndarray:
    """Per-pixel CIEDE2000 colour difference of the display-clipped images (HxW, ΔE units).

    Linear sRGB clipped to [0, 1] → CIE XYZ (D65) → CIE L*a*b* → ΔE00 (Sharma,
    Wu and Dalal, "The CIEDE2000 color-difference formula", Color Res. Appl. 30(1),
    2005), computed by colour-science."""
    import colour
    r, t, _ = check_pair(reference, test)

    def lab(img):
        xyz = colour.RGB_to_XYZ(np.clip(img.astype(np.float64), 0, 1), "sRGB")
        return colour.XYZ_to_Lab(xyz)

    return np.asarray(colour.delta_E(lab(r), lab(t), method="CIE 2000"), dtype=np.float64)


def delta_e2000(reference, test, mask=None) -> float:
    """Mean CIEDE2000 ΔE over pixels (about 1: just noticeable; > 10: different colours)."""
    r, t, mask = check_pair(reference, test, mask)
    return _mean(delta_e2000_map(r, t), mask)


# -- the registry ---------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Metric:
    name: str
    function: Callable[..., float]
    better: str           # "lower" or "higher"
    unit: str
    summary: str


METRICS: dict[str, Metric] = {m.name: m for m in [
    Metric("mse", mse, "lower", "radiance²", "mean squared error"),
    Metric("rmse", rmse, "lower", "radiance", "root mean squared error"),
    Metric("mae", mae, "lower", "radiance", "mean absolute error"),
    Metric("relmse", relmse, "lower", "", f"relative MSE, (t−r)²/(r²+ε), ε={RELMSE_EPSILON}"),
    Metric("mape", mape, "lower", "", f"mean absolute percentage error, |t−r|/(r+ε), ε={RELMSE_EPSILON}"),
    Metric("smape", smape, "lower", "", "symmetric MAPE, 2|t−r|/(|t|+|r|)"),
    Metric("psnr", psnr, "higher", "dB", "PSNR of sRGB images, peak 1"),
    Metric("ssim", ssim, "higher", "", "SSIM of sRGB images"),
    Metric("flip", flip, "lower", "", "FLIP, HDR"),
    Metric("flip_ldr", flip_ldr, "lower", "", "FLIP, LDR on sRGB images"),
    Metric("delta_e2000", delta_e2000, "lower", "ΔE", "mean CIEDE2000"),
    Metric("missing_energy", missing_energy, "lower", "", "1 − ΣY(test)/ΣY(reference)"),
]}

DEFAULT_METRICS = ("mse", "relmse", "psnr", "ssim", "flip", "delta_e2000", "missing_energy")
EPSILON_METRICS = ("relmse", "mape")


def parse_names(names) -> list[str]:
    """Metric names from a list or a comma-separated string; ``all`` means every metric."""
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


def compute(reference, test, names=DEFAULT_METRICS, mask=None,
            epsilon: float = RELMSE_EPSILON, flip_map_out: dict | None = None) -> dict[str, float]:
    """Evaluate the named metrics on one pair; returns {name: value} in the order asked.

    With ``flip_map_out`` (a dict), the HDR FLIP map computed for ``flip`` is left in it
    under "flip", for a caller that also draws it: FLIP is computed once, not twice."""
    reference, test, mask = check_pair(reference, test, mask)
    if not epsilon > 0:
        raise InputError(f"epsilon of relMSE and MAPE must be positive, got {epsilon}")
    out = {}
    for name in parse_names(names):
        if name == "flip" and flip_map_out is not None:
            values = flip_map(reference, test, "HDR")
            flip_map_out["flip"] = values
            out[name] = _mean(values, mask)
            continue
        options = {"epsilon": epsilon} if name in EPSILON_METRICS else {}
        out[name] = METRICS[name].function(reference, test, mask=mask, **options)
    return out
