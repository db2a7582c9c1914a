"""Statistical comparison of Monte Carlo images: per-pixel Welch t-tests with a Šidák correction."""

from typing import NamedTuple

import numpy as np
from scipy import stats

# A channel that is deterministic in both sets (zero variance) passes when the means agree to
# this relative tolerance (float32 rounding of sums of a few samples) ...
RELATIVE_FLOOR = 1e-5
# ... or to this absolute one (channels that are black, or nearly, in both sets)
ABSOLUTE_FLOOR = 1e-7


class WelchResult(NamedTuple):
    passed_fraction: float      # fraction of pixel channels whose means agree
    max_critical_value: float   # the largest t critical value used (the smallest degrees of freedom)


def mean_and_stderr(images):
    """Per-pixel mean and standard error of independent renders (K, H, W, 3)."""
    stack = np.asarray(images, dtype=np.float64)
    return stack.mean(axis=0), stack.std(axis=0, ddof=1) / np.sqrt(len(stack))


def pixel_welch_test(images_a, images_b, alpha=0.01, rel_floor=RELATIVE_FLOOR) -> WelchResult:
    """Fraction of pixel channels where the two estimators agree, and the largest critical value used.

    Each set holds K independent renders (different seeds); each channel's mean is
    compared with Welch's t-test (the standard errors come from only K renders, so
    the t distribution with Welch–Satterthwaite degrees of freedom, not the normal).
    The per-channel level is Šidák-corrected, 1 − (1 − alpha)^(1/N) for N channels,
    so that under the null hypothesis *every* channel passes with probability
    1 − alpha. A relative floor covers channels that are deterministic in both."""
    mean_a, se_a = mean_and_stderr(images_a)
    mean_b, se_b = mean_and_stderr(images_b)
    count_a, count_b = len(images_a), len(images_b)
    n = mean_a.size
    alpha_each = 1.0 - (1.0 - alpha) ** (1.0 / n)
    va, vb = se_a ** 2, se_b ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        dof = (va + vb) ** 2 / (va ** 2 / (count_a - 1) + vb ** 2 / (count_b - 1))
    dof = np.where(np.isfinite(dof), dof, min(count_a, count_b) - 1)
    t_crit = stats.t.isf(alpha_each / 2.0, dof)
    bound = (t_crit * np.sqrt(va + vb) + rel_floor * np.maximum(np.abs(mean_a), np.abs(mean_b))
             + ABSOLUTE_FLOOR)
    passed = np.abs(mean_a - mean_b) <= bound
    return WelchResult(float(passed.mean()), float(t_crit.max()))
