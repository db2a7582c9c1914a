"""Metrics on linear radiance: MSE, RMSE, MAE, relMSE, MAPE, SMAPE, the missing energy and the missing
reflected light."""

from __future__ import annotations

import math

import numpy as np

from local_shading.errors import InputError

from ..image.pixels import luminance
from .registry import METRICS, RELMSE_EPSILON, Undefined, masked_mean, registered

__all__ = ["mae", "mape", "missing_energy", "missing_reflected", "mse", "relmse", "rmse", "smape"]


@registered("lower", "radiance²", "mean squared error")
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
    return masked_mean((test.astype(np.float64) - reference) ** 2, mask)


@registered("lower", "radiance", "root mean squared error")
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


@registered("lower", "radiance", "mean absolute error")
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
    return masked_mean(np.abs(test.astype(np.float64) - reference), mask)


@registered("lower", "", f"relative MSE, (t−r)²/(r²+ε), ε={RELMSE_EPSILON}")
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
    return masked_mean((test - r) ** 2 / (r * r + epsilon), mask)


@registered("lower", "", f"mean absolute percentage error, |t−r|/(r+ε), ε={RELMSE_EPSILON}")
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
    return masked_mean(np.abs(test - r) / (r + epsilon), mask)


@registered("lower", "", "symmetric MAPE, 2|t−r|/(|t|+|r|)")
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
    return masked_mean(ratio, mask)


@registered("lower", "", "1 − ΣY(test)/ΣY(reference)")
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




@registered("lower", "", "1 − ΣY(test)/ΣY(reference) over the pixels whose first hit is no emitter")
def missing_reflected(reference, test, mask=None, emitters=None) -> float:
    """Fraction of the light *reflected by surfaces* that the test lacks: :func:`missing_energy` over the
    pixels whose camera ray first hits a surface that is not an emitter.

    lightgap's own definition. :func:`missing_energy` counts the lamp's own pixels, which every method
    renders alike (a lamp seen directly is emitted light, not lighting): on the Cornell box they are
    0.6 % of the pixels and half of the light, so it halves the gap local illumination leaves. This
    metric leaves them out: it is the share of the light that surfaces send to the eye which the test
    does not compute. ``emitters`` says which pixels to leave out; the report and ``lightgap compare``
    take it from the scene's emission alone (:func:`compare.studies.analysis.emitter_mask`: Mitsuba's
    ``path`` with ``max_depth`` 1, whose only light is what the camera ray hits first — a lamp, an area
    light or the sky — so a pixel with any luminance there sees an emitter first).

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    mask : array_like of bool, optional
        HxW: the pixels to sum over (then also without the emitters').
    emitters : array_like of bool, optional
        HxW, True where the camera's first hit is an emitter. Without it the value is
        :class:`Undefined` (the images alone cannot say which light was reflected).

    Returns
    -------
    float
        Missing reflected light, a fraction ({unit}, at most 1); :class:`Undefined` without
        ``emitters``, when every pixel is an emitter's, or when the reflected light sums to 0.

    References
    ----------
    lightgap's own; the luminance weights are ITU-R BT.709-6's.

    Examples
    --------
    >>> reference = np.full((2, 2, 3), 0.5); reference[0, 0] = 10.0        # the lamp's pixel
    >>> test = np.full((2, 2, 3), 0.2); test[0, 0] = 10.0
    >>> lamp = np.zeros((2, 2), bool); lamp[0, 0] = True
    >>> round(missing_energy(reference, test), 4), round(missing_reflected(reference, test, emitters=lamp), 4)
    (0.0783, 0.6)
    >>> missing_reflected(reference, test)
    Undefined('missing reflected light: no first-hit emitter mask was given')
    """
    if emitters is None:
        return Undefined("missing reflected light: no first-hit emitter mask was given")
    emitters = np.asarray(emitters, dtype=bool)
    if emitters.shape != reference.shape[:2]:
        raise InputError(f"emitter mask is {emitters.shape[::-1]}, images are "
                         f"{reference.shape[1]}x{reference.shape[0]}")
    surfaces = ~emitters if mask is None else (~emitters & mask)
    if not surfaces.any():
        return Undefined("missing reflected light: every pixel sees an emitter first")
    value = METRICS["missing_energy"].unchecked(reference, test, surfaces)
    if isinstance(value, Undefined):
        return Undefined("missing reflected light: the surfaces' reflected light sums to 0")
    return value
