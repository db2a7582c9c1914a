"""Section 9's furnace as a chart: the measured mean radiance after each bounce against the series
L_e(1 − ρ^k)/(1 − ρ) and its limit L_e/(1 − ρ).

Every image of the furnace is one uniform grey (every point sees the same glowing walls), so the
lesson is in the numbers, not the pictures: this draws them as bars, the analytic series as marks.
"""

from __future__ import annotations

from pathlib import Path

from ..image.plots import pyplot
from .figures import save

__all__ = ["bounce_series", "draw", "series_numbers"]


def bounce_series(le: float, rho: float, k: int) -> float:
    """L_e(1 + ρ + … + ρ^(k−1)) = L_e(1 − ρ^k)/(1 − ρ): the furnace's radiance with paths of at most k
    segments (max_depth k: the wall's own glow and k − 1 bounces)."""
    return le * (1.0 - rho ** k) / (1.0 - rho)


def series_numbers(depth_means: list, path_mean: float, le: float, rho: float) -> dict:
    """What the chart shows, measured: each bounce's added light over the one before (ρ, if energy is
    conserved bounce by bounce), the largest relative error of a bar against the series, and path's
    mean against the limit L_e/(1 − ρ)."""
    added = [b - a for a, b in zip(depth_means, depth_means[1:])]
    ratios = [b / a for a, b in zip(added, added[1:]) if a > 0]
    errors = [abs(m - bounce_series(le, rho, k)) / bounce_series(le, rho, k)
              for k, m in enumerate(depth_means, start=1)]
    return {"added": added, "ratios": ratios, "largest bar error": max(errors) if errors else float("nan"),
            "path": path_mean, "limit": le / (1.0 - rho)}


def draw(png: Path, depth_means: list, local_mean: float, path_mean: float, le: float, rho: float,
         formats=("svg",)) -> list[Path]:
    """Bars: local, max_depth 1…K, path (measured means); black marks: the series at each depth and
    the limit L_e/(1 − ρ) as a dashed line."""
    plt = pyplot()
    labels = ["local"] + [f"max_depth\n{k}" for k in range(1, len(depth_means) + 1)] + ["path\n(∞)"]
    values = [local_mean, *depth_means, path_mean]
    colours = ["#a0a0a0"] + ["#3b6ea8"] * len(depth_means) + ["#2a8a4a"]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.bar(range(len(values)), values, color=colours)
    for i, v in enumerate(values):
        ax.text(i, v - 0.06, f"{v:.3f}", ha="center", va="top", fontsize=8, color="white")
    ks = range(1, len(depth_means) + 1)
    ax.plot(list(ks), [bounce_series(le, rho, k) for k in ks], "k_", ms=22, mew=2,
            label="L_e(1 − ρ^k)/(1 − ρ)")
    limit = le / (1.0 - rho)
    ax.axhline(limit, color="k", ls="--", lw=1, label=f"L_e/(1 − ρ) = {limit:g}")
    ax.set_xticks(range(len(values)), labels, fontsize=8)
    ax.set_ylabel("mean radiance of the image", fontsize=10)
    ax.set_ylim(0, 1.2 * max(max(values), limit))
    ax.set_title(f"The furnace (ρ = {rho:g}, L_e = {le:g}): each bounce adds ρ times the one before", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    return save(fig, png, formats)
