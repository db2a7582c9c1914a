r"""CIEDE2000 colour difference of display-clipped linear sRGB images, in planar float64 numpy.

colour-science's ``RGB_to_XYZ → XYZ_to_Lab → delta_E(method="CIE 2000")`` computes the
same numbers (tests/test_metrics.py checks them to 1e-9 ΔE per pixel) but, written for any
array shape, it spends most of its time on ``np.select``, ``%``, ``np.hypot`` and six
sines and cosines per pixel: about 0.2 s of CPU for a 512x512 pair, half of the default
metric suite without FLIP. This module follows colour's own sequence of operations on
contiguous L*, a*, b* planes, with changes that only move the last bits: branches by
in-place masked adds instead of ``np.select`` and ``%``; ``np.cbrt`` for ``x ** (1/3)``;
√(a² + b²) for ``np.hypot``; the four cosines of the weighting function T from one
cosine and one sine of h̄' (angle-addition formulas); the 3x3 colour matrix by
``np.einsum``, never BLAS (see :func:`lab_planes`). The constants of the colour spaces are
colour-science's, written here (a test compares them).

It exists for speed, and is kept while ``bench/bench_ciede2000.py`` shows it is worth its lines
(target ≥ 1.9x). Measured (``make bench QUICK=1``, 2 cores at load 8-12): linear sRGB → ΔE00 map
2.7x faster than colour-science's ``delta_E_CIE2000(XYZ_to_Lab(RGB_to_XYZ(...)))`` at 256x256 and
3.4x at 512x512 (medians of 7 interleaved pairs; [0.9, 3.1] and [2.4, 3.8] over the pairs); the ΔE00
step alone from L*a*b*, 2.2x and 1.7x. The two maps agree to 2e-13 ΔE.

References
----------
G. Sharma, W. Wu and E. N. Dalal, "The CIEDE2000 color-difference formula:
implementation notes, supplementary test data, and mathematical observations",
Color Res. Appl. 30(1), 2005; CIE 015:2004, *Colorimetry*, 3rd ed. (CIE L*a*b*).

Examples
--------
>>> import numpy as np
>>> white, black = lab_planes(np.ones((1, 2, 3))), lab_planes(np.zeros((1, 2, 3)))
>>> white[0].tolist(), delta_e2000(white, black).round(6).tolist()
([[100.0, 100.0]], [[100.0, 100.0]])
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["delta_e2000", "lab_planes"]

# CIE 1976: the cube root holds above (6/29)^3, a line below (as colour writes them)
_LAB_EPSILON = (24 / 116) ** 3
_LAB_SLOPE = 841 / 108
_LAB_OFFSET = 16 / 116
_25_POW_7 = 25.0 ** 7                  # CIEDE2000's chroma constant, 25^7
# T = 1 − 0.17 cos(h̄ − 30°) + 0.24 cos 2h̄ + 0.32 cos(3h̄ + 6°) − 0.20 cos(4h̄ − 63°), as
# coefficient · (cos kh̄ · cos φ − sin kh̄ · sin φ) for each term's phase φ
_T_TERMS = ((1, -0.17, -30.0), (2, 0.24, 0.0), (3, 0.32, 6.0), (4, -0.20, -63.0))


# Linear sRGB -> XYZ (IEC 61966-2-1) as colour-science's RGB_to_XYZ(·, "sRGB") gives it: its chromatic
# adaptation from sRGB's white to D65 is the identity up to rounding, which leaves 0.1805 one ulp low.
# tests/test_metrics.py checks both constants against colour-science bit for bit (importing colour
# costs about a second: too much for every `lightgap compare`).
_SRGB_TO_XYZ = np.array([[0.4124, 0.3576, 0.18049999999999997],
                         [0.2126, 0.7152, 0.0722],
                         [0.0193, 0.1192, 0.9505]], dtype=np.float64)
# D65, the white of L*a*b*: XYZ = (x/y, 1, (1 - x - y)/y) of its chromaticity x, y (CIE 1931 2°)
_D65_XY = (0.3127, 0.3290)
_D65_XYZ = np.array([_D65_XY[0] / _D65_XY[1], 1.0, (1 - _D65_XY[0] - _D65_XY[1]) / _D65_XY[1]], dtype=np.float64)


def _srgb_to_lab_constants() -> tuple[np.ndarray, np.ndarray]:
    """The linear sRGB → XYZ matrix and D65's XYZ, the white of L*a*b*."""
    return _SRGB_TO_XYZ, _D65_XYZ


def lab_planes(image) -> np.ndarray:
    """CIE L*a*b* (D65) of linear sRGB clipped to [0, 1], as a 3xHxW float64 array (L*, a*, b*).

    Parameters
    ----------
    image : array_like
        HxWx3 linear sRGB.

    Returns
    -------
    numpy.ndarray
        3xHxW: L* in [0, 100], a*, b*; equal to
        ``colour.XYZ_to_Lab(colour.RGB_to_XYZ(np.clip(image, 0, 1), "sRGB"))`` moved to
        the first axis, to a few ulps.

    Examples
    --------
    >>> lab_planes(np.full((1, 1, 3), 0.5))[:, 0, 0].round(4).tolist()
    [76.0693, 0.0, 0.0]
    """
    matrix, white = _srgb_to_lab_constants()
    image = np.asarray(image)
    h, w = image.shape[:2]
    rgb = np.clip(image, 0.0, 1.0, out=np.empty(image.shape, dtype=np.float64)).reshape(-1, 3)
    # 3xN, one contiguous plane per X, Y, Z; einsum, not matmul: a BLAS call wakes its
    # threads, which on a busy machine costs more than the product (50 ms against 4 ms)
    xyz = np.einsum("ij,nj->in", matrix, rgb)
    xyz /= white[:, None]
    f = np.cbrt(xyz)
    dark = xyz <= _LAB_EPSILON
    if dark.any():
        np.copyto(f, _LAB_SLOPE * xyz + _LAB_OFFSET, where=dark)
    f_X, f_Y, f_Z = f
    lab = np.empty((3, h * w))
    np.multiply(116.0, f_Y, out=lab[0])
    lab[0] -= 16.0
    np.subtract(f_X, f_Y, out=lab[1])
    lab[1] *= 500.0
    np.subtract(f_Y, f_Z, out=lab[2])
    lab[2] *= 200.0
    return lab.reshape(3, h, w)


def _chroma(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """√(a² + b²): ``np.hypot`` to an ulp, without its guard against overflow (|a|, |b| < 10^3 here)."""
    return np.sqrt(a * a + b * b)


def _hue_degrees(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """h' = atan2(b, a') in degrees, in [0, 360); 0 where a' = b = 0 (atan2 gives ±0 there)."""
    h = np.degrees(np.arctan2(b, a))
    np.add(h, 360.0, out=h, where=h < 0)
    return h


def delta_e2000(lab_1: np.ndarray, lab_2: np.ndarray) -> np.ndarray:
    """CIEDE2000 ΔE00 per pixel between two 3x... L*a*b* arrays (k_L = k_C = k_H = 1).

    Parameters
    ----------
    lab_1, lab_2 : numpy.ndarray
        3x... float64: L*, a*, b* planes (as :func:`lab_planes` returns).

    Returns
    -------
    numpy.ndarray
        ΔE00 (about 1: just noticeable), of the shape of one plane.

    References
    ----------
    Sharma, Wu and Dalal 2005, equations (1)-(17); the branch conventions (h' = 0 where
    a' = b = 0; h̄' = h'_1 + h'_2 where C'_1 C'_2 = 0) are theirs and colour-science's.

    Examples
    --------
    >>> grey = np.array([[50.0], [0.0], [0.0]])
    >>> delta_e2000(grey, grey + np.array([[1.0], [0.0], [0.0]])).round(6).tolist()
    [1.0]
    """
    L_1, a_1, b_1 = lab_1
    L_2, a_2, b_2 = lab_2
    C_bar_7 = ((_chroma(a_1, b_1) + _chroma(a_2, b_2)) / 2) ** 7
    G_1 = 1 + 0.5 * (1 - np.sqrt(C_bar_7 / (C_bar_7 + _25_POW_7)))       # 1 + G
    a_p_1, a_p_2 = G_1 * a_1, G_1 * a_2                                   # a'
    C_p_1, C_p_2 = _chroma(a_p_1, b_1), _chroma(a_p_2, b_2)             # C'
    h_p_1, h_p_2 = _hue_degrees(b_1, a_p_1), _hue_degrees(b_2, a_p_2)     # h'
    C_p_product = C_p_1 * C_p_2
    achromatic = C_p_product == 0

    delta_h_p = h_p_2 - h_p_1                                             # Δh', into [−180, 180]
    np.subtract(delta_h_p, 360.0, out=delta_h_p, where=delta_h_p > 180)
    np.add(delta_h_p, 360.0, out=delta_h_p, where=delta_h_p < -180)
    # ΔH' = 2 √(C'1 C'2) sin(Δh'/2): 0 for an achromatic pair whatever Δh' is
    delta_H_p = 2 * np.sqrt(C_p_product) * np.sin(np.deg2rad(delta_h_p / 2))

    h_bar_p = h_p_1 + h_p_2                                               # h̄'
    far = np.abs(h_p_1 - h_p_2) > 180
    far &= ~achromatic
    below = h_bar_p < 360                                                 # both masks before either add
    np.add(h_bar_p, 360.0, out=h_bar_p, where=far & below)
    np.subtract(h_bar_p, 360.0, out=h_bar_p, where=far & ~below)
    h_bar_p *= np.where(achromatic, 1.0, 0.5)                             # the sum itself if achromatic

    T = _weighting_T(np.deg2rad(h_bar_p))
    delta_theta = 30 * np.exp(-(((h_bar_p - 275) / 25) ** 2))             # Δθ, degrees
    C_bar_p = (C_p_1 + C_p_2) / 2                                         # C̄'
    C_bar_p_7 = C_bar_p ** 7
    R_C = 2 * np.sqrt(C_bar_p_7 / (C_bar_p_7 + _25_POW_7))
    L_bar_p_2 = ((L_1 + L_2) / 2 - 50) ** 2                               # (L̄' − 50)²
    S_L = 1 + ((0.015 * L_bar_p_2) / np.sqrt(20 + L_bar_p_2))
    S_C = 1 + 0.045 * C_bar_p
    S_H = 1 + 0.015 * C_bar_p * T
    R_T = -np.sin(np.deg2rad(2 * delta_theta)) * R_C

    lightness = (L_2 - L_1) / S_L                                         # ΔL' / S_L
    chroma = (C_p_2 - C_p_1) / S_C                                        # ΔC' / S_C
    hue = delta_H_p / S_H                                                 # ΔH' / S_H
    return np.sqrt(lightness ** 2 + chroma ** 2 + hue ** 2 + R_T * chroma * hue)


def _weighting_T(h: np.ndarray) -> np.ndarray:
    """T(h̄') of CIEDE2000 for h̄' in radians: cos kh̄ and sin kh̄ (k = 1..4) by angle addition."""
    cos_1, sin_1 = np.cos(h), np.sin(h)
    cos_2, sin_2 = 2 * cos_1 * cos_1 - 1, 2 * sin_1 * cos_1
    cosines = {1: cos_1, 2: cos_2, 3: cos_1 * cos_2 - sin_1 * sin_2, 4: 2 * cos_2 * cos_2 - 1}
    sines = {1: sin_1, 2: sin_2, 3: sin_1 * cos_2 + cos_1 * sin_2, 4: 2 * sin_2 * cos_2}
    T = np.ones_like(h)
    for k, weight, phase in _T_TERMS:
        phi = math.radians(phase)
        T += weight * math.cos(phi) * cosines[k]
        if phase:
            T -= weight * math.sin(phi) * sines[k]
    return T
