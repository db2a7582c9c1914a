"""Statistical comparison of Monte Carlo images: per-pixel z-tests with a Šidák correction."""

import numpy as np
from scipy import stats


def mean_and_stderr(images):
    """Per-pixel mean and standard error of independent renders (K, H, W, 3)."""
    stack = np.asarray(images, dtype=np.float64)
    return stack.mean(axis=0), stack.std(axis=0, ddof=1) / np.sqrt(len(stack))


def pixel_ztest(images_a, images_b, alpha=0.01, rel_floor=1e-5):
    """Fraction of pixel channels where the two estimators agree.

    Each set holds K independent renders (different seeds). A channel fails when
    |mean_a − mean_b| exceeds z_crit · sqrt(se_a² + se_b²) (+ a relative floor for
    channels that are deterministic in both). z_crit is the two-sided critical
    value at the Šidák-corrected level 1 − (1 − alpha)^(1/N), N the number of
    channels, so that under the null hypothesis *every* channel passes with
    probability 1 − alpha."""
    mean_a, se_a = mean_and_stderr(images_a)
    mean_b, se_b = mean_and_stderr(images_b)
    n = mean_a.size
    alpha_each = 1.0 - (1.0 - alpha) ** (1.0 / n)
    z_crit = stats.norm.isf(alpha_each / 2.0)
    bound = z_crit * np.sqrt(se_a ** 2 + se_b ** 2) + rel_floor * np.maximum(np.abs(mean_a), np.abs(mean_b)) + 1e-7
    passed = np.abs(mean_a - mean_b) <= bound
    return passed.mean(), z_crit
