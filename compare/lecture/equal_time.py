"""Equal time, measured honestly: each method's cost per sample, its fixed cost apart, and its error at one time.

A render of N samples per pixel costs ``t(N) = a + b·N``: ``a`` is paid once per render (tracing the
kernel, for bdpt the kernel of every strategy), ``b`` per sample. :func:`cost` measures both from a
method's own renders in one run: ``b`` is the median of the slopes between every pair of its renders
(Theil–Sen: one stalled render moves it little), ``a`` the median of ``t − b·N``. Times are CPU seconds
of the process (:func:`cpu_seconds`), so a busy machine's other processes do not count.

Equal time is then *sampling* time, ``b·N``, the fixed cost stated apart: each method's spp is
:func:`spp_for` ``T / b``, and every point of its convergence curve sits at ``b·N`` (monotone in N, unlike
a noisy clock). Where a method's single sample costs more than ``T`` (N cannot go below 1), its error at
``T`` is :func:`error_at` the time ``T``: relMSE · t is constant for an unbiased Monte Carlo estimator
(relMSE ∝ 1/N), so relMSE(T) = relMSE(t) · t / T. Every image's relMSE is scaled so, to exactly
``T`` (its b·N misses T by the rounding of N to a whole number and by the refit of b): one number per
image, the one the page compares.

Each number's own uncertainty: the render's (:func:`relmse_error`: from its pixels, or from a second render
at the same spp and another seed, whichever is larger) and the timing's (:func:`cost_error`: the jackknife
of b over the renders it was fitted on), added in quadrature (:func:`errors_at_budget`). :func:`tile_mean`
is a region's mean with the standard error from the sums of :data:`TILE` × :data:`TILE` tiles. Two methods whose difference is within :data:`TIE_Z` standard
errors of that difference tie (:func:`ranked`).

Examples
--------
>>> a, b = cost([(1, 1.03), (4, 1.12), (16, 1.48)])
>>> round(a, 3), round(b, 3)
(1.0, 0.03)
>>> spp_for(b, 0.6)
20
>>> error_at(0.2, 0.3, 0.6)
0.1
>>> ranked({"path": 0.0256, "bdpt": 0.0268, "ptracer": 0.039}, {("bdpt", "path"): 0.002, ("path", "ptracer"): 0.002})
(['path', 'bdpt'], ['path', 'bdpt', 'ptracer'])
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .. import metrics

__all__ = ["cost", "cost_error", "cpu_seconds", "error_at", "MAX_SPP", "paired_error", "ranked", "relmse_error", "relmse_map", "errors_at_budget",
           "spp_for", "tile_mean", "TIE_Z", "TILE", "within"]

MAX_SPP = 1 << 14
TILE = 4            # pixels per side of the tiles whose sums make a mean's standard error
TIE_Z = 2.0         # a difference within this many of its standard errors is a tie (two-sided α ≈ 0.05)


def cpu_seconds(render) -> float:
    """The CPU seconds of ``render`` (its provenance's ``cpu_seconds``; wall ``seconds`` for a render stored
    before CPU time was recorded)."""
    return float(render.provenance.get("cpu_seconds", render.seconds))


def cost(points) -> tuple[float, float]:
    """(a, b) of ``t = a + b·N`` from (N, t) points: b the median pairwise slope, a the median of t − b·N (≥ 0).

    When no pair of renders has a positive slope (timer noise swamps the samples), the fixed cost cannot be
    told apart: a = 0 and b = t/N of the largest render, an upper bound on the cost per sample."""
    points = [(float(n), float(t)) for n, t in points]
    slopes = [(t2 - t1) / (n2 - n1) for (n1, t1), (n2, t2) in itertools.combinations(points, 2) if n2 != n1]
    b = float(np.median(slopes)) if slopes else 0.0
    if b <= 0:
        n, t = max(points)
        return 0.0, max(t, 1e-9) / n
    a = float(np.median([t - b * n for n, t in points]))
    return max(a, 0.0), b


def spp_for(per_sample: float, seconds: float, max_spp: int = MAX_SPP) -> int:
    """The spp whose sampling time ``per_sample · N`` is ``seconds``: at least 1, at most ``max_spp``."""
    return int(min(max_spp, max(1, round(seconds / per_sample))))


def error_at(error: float, seconds: float, target: float) -> float:
    """relMSE at ``target`` seconds of an unbiased estimator that has ``error`` at ``seconds``: relMSE · t
    is constant (relMSE ∝ 1/N)."""
    return error * seconds / target


def within(seconds: float, target: float, factor: float) -> bool:
    """Whether ``seconds`` is within ``factor`` of ``target`` either way."""
    return abs(math.log(max(seconds, 1e-12) / target)) <= math.log(factor)


def paired_error(a: np.ndarray, b: np.ndarray, mask=None, tile: int = TILE) -> float:
    """The standard error of ``a``'s mean over ``mask`` (H×W maps), from ``b``, an independent copy with the same
    expectation (a render at another seed): the tiles' sums of a − b, whose variance is twice that of a's, so
    the image's own pattern (the light that varies across the region) does not count as noise."""
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    inside = np.ones(d.shape, bool) if mask is None else np.asarray(mask, bool)
    h, w = d.shape
    pad = ((0, -h % tile), (0, -w % tile))
    v = np.pad(np.where(inside, d, 0.0), pad)
    shape = (v.shape[0] // tile, tile, v.shape[1] // tile, tile)
    n = int(inside.sum())
    return float(math.sqrt((v.reshape(shape).sum(axis=(1, 3)) ** 2).sum() / 2.0) / n) if n else float("nan")


def cost_error(points) -> float:
    """The standard error of :func:`cost`'s b over ``points``: the jackknife (b refitted without each point in
    turn); 0 with fewer than three points."""
    n = len(points)
    if n < 3:
        return 0.0
    b = np.array([cost(points[:i] + points[i + 1:])[1] for i in range(n)])
    return float(math.sqrt((n - 1) / n * ((b - b.mean()) ** 2).sum()))


def relmse_map(reference, image, epsilon: float = metrics.RELMSE_EPSILON) -> np.ndarray:
    """H×W: each pixel's relMSE term (t − r)² / (r² + ε), the mean over channels; its mean is
    :func:`compare.metrics.relmse`."""
    r = np.asarray(reference, np.float64)
    return ((np.asarray(image, np.float64) - r) ** 2 / (r * r + epsilon)).mean(axis=2)


def tile_mean(values: np.ndarray, mask=None, tile: int = TILE) -> tuple[float, float]:
    """(mean, standard error) of an H×W map over ``mask`` (all pixels by default). The error is a cluster
    one: the tiles' sums (tile × tile pixels, the mask's pixels in each) are the independent draws, so pixels
    that share samples (a reconstruction filter's, a light tracer's splats) are not counted as independent;
    within a single tile, its pixels are."""
    values = np.asarray(values, np.float64)
    inside = np.ones(values.shape, bool) if mask is None else np.asarray(mask, bool)
    h, w = values.shape
    pad = ((0, -h % tile), (0, -w % tile))
    v = np.pad(np.where(inside, values, 0.0), pad)
    c = np.pad(inside.astype(np.float64), pad)
    shape = (v.shape[0] // tile, tile, v.shape[1] // tile, tile)
    sums, counts = v.reshape(shape).sum(axis=(1, 3)).ravel(), c.reshape(shape).sum(axis=(1, 3)).ravel()
    sums, counts = sums[counts > 0], counts[counts > 0]
    n, k = counts.sum(), len(counts)
    if n == 0:
        return float("nan"), float("nan")
    mean = float(sums.sum() / n)
    if k < 2:           # one tile: its pixels as independent draws (an underestimate where they share samples)
        x = values[inside]
        return mean, float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else float("inf")
    return mean, float(math.sqrt(k / (k - 1) * ((sums - mean * counts) ** 2).sum()) / n)


def relmse_error(terms: np.ndarray, again: np.ndarray) -> float:
    """The standard error of the relMSE ``terms.mean()`` (:func:`relmse_map` of one render), from what one run
    has: the pixels' (√Σ t² / n: independent pixels, Var t ≤ E t²) or, when larger, the spread between this
    render and ``again``, another at the same spp and another seed (|r₁ − r₂| / √2). The pixels' estimate alone
    misses fireflies the image did not draw; the two renders' alone is one difference, often small by chance."""
    n = terms.size
    pixels = math.sqrt(float((terms.astype(np.float64) ** 2).sum())) / n
    return max(pixels, abs(float(terms.mean()) - float(again.mean())) / math.sqrt(2.0))


def errors_at_budget(reference, images: dict, again: dict, scale: dict, timing: dict) -> tuple[dict, dict, dict]:
    """Each image's relMSE scaled to the budget, its standard error, and the standard error of each pair's
    difference: ({method: relMSE(T)}, {method: SE}, {(m1, m2) sorted: SE of relMSE(T)₁ − relMSE(T)₂}).

    ``again``: method -> a second render at the same spp, another seed (:func:`relmse_error`); ``scale``:
    method -> b·N / T (its sampling time over the budget); ``timing``: method -> σ_b / b, the relative error
    of its cost per sample (:func:`cost_error`), which the scale inherits. Two methods' renders are independent,
    so a difference's error is theirs in quadrature."""
    value, se = {}, {}
    for m, image in images.items():
        terms = relmse_map(reference, image)
        value[m] = float(terms.mean()) * scale[m]
        pixels = relmse_error(terms, relmse_map(reference, again[m])) * scale[m]
        se[m] = math.hypot(pixels, value[m] * timing[m])
    pair = {(m1, m2): math.hypot(se[m1], se[m2]) for m1, m2 in itertools.combinations(sorted(images), 2)}
    return value, se, pair


def ranked(errors: dict, pair_se: dict) -> tuple[list, list]:
    """(the methods tied for the lowest error, all methods from lowest to highest). ``pair_se``: (m1, m2) with
    m1 < m2 -> the standard error of ``errors[m1] − errors[m2]``; a method ties with the best when the
    difference is within :data:`TIE_Z` of it."""
    order = sorted(errors, key=errors.get)
    best = order[0]
    tied = [m for m in order
            if m == best or abs(errors[m] - errors[best]) <= TIE_Z * pair_se[tuple(sorted((m, best)))]]
    return tied, order
