"""The light-path class fit (compare/studies/light_paths.explained) on synthetic class images whose truth we know:
a method that renders every class (e_c = 1) is estimated at 1 on average, and the stated standard errors are
the spread of the estimates over independent draws."""

import numpy as np
import pytest

from compare.studies import light_paths as lp
from global_shading.lightpaths import classes as classes_mod

NAMES = [c.name for c in classes_mod.DEFAULT]
H = W = 40


def _room():
    """A room whose light is mostly indirect: direct light on half the image, indirect light everywhere."""
    yy, xx = np.mgrid[0:H, 0:W] / float(H)
    base = {n: np.zeros((H, W)) for n in NAMES}
    base["direct"] = 0.05 + 0.3 * (xx > 0.5)
    base["indirect"] = 0.4 + 0.3 * yy
    return base


def _noisy(rng, c, k):
    """k-sample Monte Carlo-like draws with mean c (gamma), the same in a pixel's three channels (they share
    its paths)."""
    g = np.where(c > 0, rng.gamma(k, 1.0 / k, c.shape) * c, 0.0)
    return np.repeat(g[..., None], 3, axis=2).astype(np.float32)


@pytest.fixture(scope="module")
def draws():
    """200 independent (reference halves, method image) draws: the halves at 4 samples, the image at 16."""
    rng = np.random.default_rng(0)
    base = _room()
    fits = []
    for _ in range(200):
        a = {n: _noisy(rng, base[n], 4) for n in NAMES}
        b = {n: _noisy(rng, base[n], 4) for n in NAMES}
        mean = {n: (a[n] + b[n]) / 2 for n in NAMES}
        ref = lp.ClassReference(tuple(classes_mod.DEFAULT), sum(mean.values()), mean, a, b, 8, 0.0)
        image = _noisy(rng, base["direct"], 16) + _noisy(rng, base["indirect"], 16)
        fits.append(lp.explained(ref, image))
    return np.array([[f.fraction["direct"], f.fraction["indirect"]] for f in fits]), \
        np.array([[f.error["direct"], f.error["indirect"]] for f in fits])


def test_a_method_that_renders_every_class_is_fitted_at_one_on_average(draws):
    """Mean e_c over 200 draws within 3 standard errors of the mean of 1 (α ≈ 0.003 each). Weights taken from both
    reference halves (as before) put the indirect e_c at 1.011, 5.6 standard errors off."""
    e, _ = draws
    sem = e.std(axis=0, ddof=1) / np.sqrt(len(e))
    assert np.all(np.abs(e.mean(axis=0) - 1.0) < 3 * sem), (e.mean(axis=0), sem)


def test_the_stated_standard_errors_are_the_spread_of_the_estimates(draws):
    """The root-mean-square stated error within 0.8×–1.25× of the spread over draws (a 200-draw spread is itself
    uncertain by ~5 %). Counting a pixel's R, G, B as three independent observations (as before) stated ~0.6×."""
    e, se = draws
    ratio = np.sqrt((se ** 2).mean(axis=0)) / e.std(axis=0, ddof=1)
    assert np.all((0.8 < ratio) & (ratio < 1.25)), ratio
