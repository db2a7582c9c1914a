"""A sweep's plots: each metric against each swept parameter, and a heat map for a two-parameter grid.

Both read ``summary.csv``'s rows (:func:`compare.sweep.results.summarise`): per point, method
and metric the mean over the repeats and its 95 % interval.

- ``plots/SCENE-KEY.png``: one panel per metric, the metric against KEY, a line per method;
  with other swept parameters each marker is the mean over their values (a main effect), and
  the error bar is the mean 95 % half-interval over the repeats (none with one repeat);
- ``plots/SCENE-heatmap-METRIC.png``: for two crossed parameters, a panel per method, colour =
  the mean of METRIC at each grid point, each cell labelled with its value.

Matplotlib runs on its Agg backend (no display needed).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..image.plots import pyplot, save_figure

__all__ = ["write"]


def _x(value: str):
    """A plotted position for a table cell: a number, the mean of [r, g, b], or the text itself."""
    try:
        return float(value)
    except ValueError:
        pass
    try:
        v = json.loads(value)
        if isinstance(v, list) and v:
            return sum(map(float, v)) / len(v)
    except (ValueError, TypeError):
        pass
    return value


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)


def _label(scene: str) -> str:
    return Path(scene).stem if scene.endswith(".xml") else scene


def _float(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def write(out_dir, summary: list[dict], keys: list, methods: list, metrics: list, axes: list) -> list[Path]:
    """Every plot of a sweep into ``out_dir/plots``; returns the files."""
    plots = Path(out_dir) / "plots"
    files = []
    scenes = list(dict.fromkeys(r["scene"] for r in summary))
    for scene in scenes:
        rows = [r for r in summary if r["scene"] == scene]
        for key in keys:
            fig = _against(rows, key, keys, methods, metrics, _label(scene))
            files.append(save_figure(fig, plots / f"{_slug(_label(scene))}-{_slug(key)}.png"))
        crossed = [a for a in axes if len(a.keys) == 1]
        if len(keys) == 2 and len(crossed) == 2:
            for metric in metrics:
                fig = _heatmap(rows, keys, methods, metric, _label(scene))
                files.append(save_figure(fig, plots / f"{_slug(_label(scene))}-heatmap-{_slug(metric)}.png"))
    return files


def _against(rows, key, keys, methods, metrics, title):
    plt = pyplot()
    others = [k for k in keys if k != key]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.4 * len(metrics), 3.3), squeeze=False)
    fig.subplots_adjust(wspace=0.42, bottom=0.2, top=0.82)
    values = list(dict.fromkeys(r[key] for r in rows))
    xs = [_x(v) for v in values]
    categorical = any(isinstance(x, str) for x in xs)
    positions = list(range(len(xs))) if categorical else xs
    for ax, metric in zip(axes[0], metrics):
        for method in methods:
            means, bars = [], []
            for v in values:
                cells = [r for r in rows if r[key] == v and r["method"] == method and r["metric"] == metric]
                m = [_float(c["mean"]) for c in cells]
                half = [(_float(c["ci95_high"]) - _float(c["ci95_low"])) / 2 for c in cells]
                means.append(sum(m) / len(m) if m else float("nan"))
                finite = [h for h in half if math.isfinite(h)]
                bars.append(sum(finite) / len(finite) if finite else 0.0)
            ax.errorbar(positions, means, yerr=bars if any(bars) else None, marker="o", capsize=3,
                        label=method)
        if categorical:
            ax.set_xticks(positions)
            ax.set_xticklabels(values, rotation=20, fontsize=7)
        elif min(xs) > 0 and max(xs) / min(xs) >= 50:
            ax.set_xscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(metric)
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    note = f"; mean over {', '.join(others)}" if others else ""
    fig.suptitle(f"{title}: {', '.join(metrics)} against {key}{note}", fontsize=9)
    return fig


def _heatmap(rows, keys, methods, metric, title):
    plt = pyplot()
    kx, ky = keys
    vx = list(dict.fromkeys(r[kx] for r in rows))
    vy = list(dict.fromkeys(r[ky] for r in rows))
    fig, axes = plt.subplots(1, len(methods), figsize=(3.9 * len(methods), 3.4), squeeze=False)
    fig.subplots_adjust(wspace=0.5, bottom=0.18, top=0.84)
    for ax, method in zip(axes[0], methods):
        grid = np.full((len(vy), len(vx)), np.nan)
        for r in rows:
            if r["method"] == method and r["metric"] == metric:
                grid[vy.index(r[ky]), vx.index(r[kx])] = _float(r["mean"])
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        for (i, j), value in np.ndenumerate(grid):
            ax.text(j, i, f"{value:.3g}", ha="center", va="center", fontsize=6,
                    color="white" if value < np.nanmean(grid) else "black")
        ax.set_xticks(range(len(vx)))
        ax.set_xticklabels(vx, rotation=30, fontsize=7)
        ax.set_yticks(range(len(vy)))
        ax.set_yticklabels(vy, fontsize=7)
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        ax.set_title(method, fontsize=9)
        fig.colorbar(image, ax=ax, fraction=0.05)
    fig.suptitle(f"{title}: {metric} (mean over repeats)", fontsize=9)
    return fig
