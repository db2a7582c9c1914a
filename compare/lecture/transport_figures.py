"""Figures of section 10: ray diagrams of the three directions, and the strategy pyramid of bdpt.

:func:`directions` draws one labelled diagram per direction in the same room (a cross-section: floor,
walls, a lamp in the ceiling, the eye): the eye subpath of backward tracing, the light subpath of
forward tracing, and both joined by a connection. :func:`pyramid` lays out bdpt's per-strategy
images (its ``strategies=true`` AOVs): one row per path length k = s + t − 1, one column per s.
:func:`equal_time_claim` and :func:`fixed_cost_note` are the section's sentences on what equal time measured.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..image.plots import pyplot
from . import equal_time
from .claims import claim, fmt
from .figures import save

__all__ = ["directions", "equal_time_claim", "fixed_cost_note", "pyramid"]

EYE, LAMP = (0.35, 1.3), (2.6, 1.96)                 # the pinhole, the lamp's centre on the ceiling
EYE_PATH = [EYE, (1.5, 0.0), (3.6, 1.2)]            # x0 (eye), x1 on the floor, x2 on the right wall
LIGHT_PATH = [LAMP, (1.4, 0.0), (0.0, 0.6)]          # y0 (lamp), y1 on the floor, y2 on the left wall
JOINED = ([EYE, (1.1, 0.0)], [LAMP, (3.6, 0.8)])    # bidirectional: eye subpath x0 x1, light subpath y0 y1
EYE_COLOUR, LIGHT_COLOUR, JOIN_COLOUR = "#2b6cb0", "#c05621", "0.15"


def _room(ax, title: str) -> None:
    ax.plot([0, 3.6, 3.6, 0, 0], [0, 0, 2, 2, 0], color="0.55", lw=1.5)
    ax.plot([LAMP[0] - 0.3, LAMP[0] + 0.3], [1.99, 1.99], color="#d69e2e", lw=5, solid_capstyle="butt")
    ax.text(LAMP[0], 2.07, "lamp", ha="center", va="bottom", fontsize=9)
    ax.plot(*EYE, marker="o", ms=7, color="k")
    ax.text(EYE[0] - 0.05, EYE[1] + 0.1, "eye", ha="center", va="bottom", fontsize=9)
    ax.set_title(title, fontsize=11, fontweight="bold")
    ax.set_xlim(-0.2, 3.8)
    ax.set_ylim(-0.35, 2.35)
    ax.set_aspect("equal")
    ax.axis("off")


def _walk(ax, points, colour, names, label, ha="left") -> None:
    """A subpath: arrows from vertex to vertex, each vertex named."""
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.8, shrinkA=3, shrinkB=3))
    for (x, y), name in zip(points[1:], names):
        ax.plot(x, y, "o", ms=5, color=colour)
        ax.text(x + 0.08, y + 0.08, name, fontsize=10, color=colour)
    mid = np.mean(points[:2], axis=0)
    ax.text(mid[0] + (0.1 if ha == "left" else -0.1), mid[1] - 0.05, label, fontsize=9, color=colour, ha=ha,
            va="top")


def _join(ax, a, b, label, offset=(0.0, 0.1), ha="center") -> None:
    ax.plot([a[0], b[0]], [a[1], b[1]], ls="--", color=JOIN_COLOUR, lw=1.5)
    mid = (np.array(a) + np.array(b)) / 2
    ax.text(mid[0] + offset[0], mid[1] + offset[1], label, fontsize=9, color=JOIN_COLOUR, ha=ha, va="bottom")


def directions(png: Path, formats=("svg",)) -> list[Path]:
    """Three ray diagrams: backward (eye subpath + a light sample), forward (light subpath + a join to the
    eye), bidirectional (both subpaths + one connection between their ends)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.6))
    _room(axes[0], "backward: path tracing")
    _walk(axes[0], EYE_PATH, EYE_COLOUR, ["x₁", "x₂"], "eye subpath")
    _join(axes[0], EYE_PATH[-1], LAMP, "light sample (s = 1)", (0.1, 0.0), "left")
    _room(axes[1], "forward: light tracing")
    _walk(axes[1], LIGHT_PATH, LIGHT_COLOUR, ["y₁", "y₂"], "light subpath")
    _join(axes[1], LIGHT_PATH[-1], EYE, "join to eye (t = 1)", (0.25, -0.1), "left")
    _room(axes[2], "bidirectional")
    _walk(axes[2], JOINED[0], EYE_COLOUR, ["x₁"], "eye subpath")
    _walk(axes[2], JOINED[1], LIGHT_COLOUR, ["y₁"], "light subpath", "right")
    _join(axes[2], JOINED[0][1], JOINED[1][1], "connection", (0.35, -0.3))
    axes[2].text(1.8, -0.3, "connection: a shadow ray; s = 2 light vertices, t = 2 eye vertices", ha="center", fontsize=9)
    fig.tight_layout()
    return save(fig, png, formats)


def pyramid(png: Path, images: dict, max_depth: int, title: str, formats=("svg",)) -> list[Path]:
    """(s, t) → display image (sRGB in [0, 1]) laid out as Veach's pyramid: row k = s + t − 1 (segments),
    column s (light vertices); missing strategies (s = 0, t = 1) stay blank."""
    plt = pyplot()
    fig, axes = plt.subplots(max_depth, max_depth + 1, figsize=(1.5 * (max_depth + 1), 1.6 * max_depth),
                             squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for (s, t), picture in images.items():
        ax = axes[s + t - 2, s]
        ax.imshow(picture, interpolation="nearest")
        ax.set_title(f"s={s}, t={t}", fontsize=8)
    for k in range(1, max_depth + 1):
        axes[k - 1, 0].text(-0.15, 0.5, f"k = {k}", transform=axes[k - 1, 0].transAxes, ha="right",
                            va="center", fontsize=9)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save(fig, png, formats)


def equal_time_claim(scene: str, sampled: dict, models: dict, budget_s: float, factor: float):
    """The claim that the three images had the same sampling time b·N (within ``factor`` of ``budget_s``); when a
    method's single sample costs more than the budget, the sentence says so and that its error was scaled."""
    values = {f"{m} sampling s": t for m, t in sampled.items()}
    over = {m: t for m, t in sampled.items() if not equal_time.within(t, budget_s, factor)}
    costs = ", ".join(f"{m} {fmt(1e3 * b)} ms per sample + {fmt(a)} s fixed" for m, (a, b) in models.items())
    text = (f"On {scene} the three images had the same sampling time, {budget_s:g} s within {factor:g}× (CPU "
            f"time per sample × spp, measured on this machine in this run: {costs}).")
    missed = "; ".join(f"{m}'s one sample takes {fmt(t)} s" if t > budget_s else f"{m} took {fmt(t)} s"
                       for m, t in over.items())
    return claim(text, f"every image's sampling time b·N within {factor:g}× of {budget_s:g} s", values,
                 lambda v: all(equal_time.within(t, budget_s, factor) for t in v.values()),
                 otherwise=f"On {scene} the sampling times are not all {budget_s:g} s within {factor:g}×: "
                           f"{missed}; the relMSE of {'each' if len(over) > 1 else 'that one'} is scaled to "
                           f"{budget_s:g} s by relMSE · t = const ({costs}).")


def fixed_cost_note(scenes: dict, budget_s: float) -> str:
    """One line: each method's fixed cost per render (apart from equal time) and the cost per sample."""
    parts = []
    for method in next(iter(scenes.values()))["time_model"]:
        fixed = [e["time_model"][method]["fixed_s"] for e in scenes.values()]
        per = [1e3 * e["time_model"][method]["per_spp_s"] for e in scenes.values()]
        parts.append(f"{method} {fmt(min(fixed))}–{fmt(max(fixed))} s fixed, {fmt(min(per))}–{fmt(max(per))} ms "
                     "per sample")
    return (f"Equal time counts the samples only ({budget_s:g} CPU s of them per image). Each render also pays a "
            "fixed cost once, however many samples follow (tracing and compiling the kernel; bdpt traces one per "
            "strategy), measured apart on the same renders: " + "; ".join(parts) + ". With the fixed cost counted, "
            "a short budget favours the methods whose fixed cost is small; the longer the budget, the less it "
            "matters.")
