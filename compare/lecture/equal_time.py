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
(relMSE ∝ 1/N), so relMSE(T) = relMSE(t) · t / T, stated as scaled.

Examples
--------
>>> a, b = cost([(1, 1.03), (4, 1.12), (16, 1.48)])
>>> round(a, 3), round(b, 3)
(1.0, 0.03)
>>> spp_for(b, 0.6)
20
>>> error_at(0.2, 0.3, 0.6)
0.1
"""

from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["cost", "cpu_seconds", "error_at", "MAX_SPP", "spp_for", "within"]

MAX_SPP = 1 << 14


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
