"""Section 8. Shading: flat, Gouraud, Phong on a coarse and a smooth sphere."""

from __future__ import annotations

import numpy as np

from .. import metrics
from .claims import claim, fmt
from .common import ball, command, erode, lum, panel, plane, shadow_mask
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "COARSE", "SCENE"]

SCENE = "shading-modes"
COARSE = ((-1.2, 0.9, 0.0), 0.9)


def build(ctx) -> Section:
    s = Section("shading", 8, "Shading: flat, Gouraud, Phong", [
        "Flat shading lights each triangle once, with its face normal: facets show. Gouraud shading lights the "
        "vertices and interpolates the colours: smooth, but a highlight that falls between vertices is smeared "
        "or lost. Phong shading interpolates the normals and lights every pixel: the highlight is round again.",
        "Shadow rays start where the lighting is evaluated: at each pixel in Phong shading, but at the triangle "
        "centroids (flat) or vertices (Gouraud) otherwise — which decides whether a large, coarse triangle such "
        "as the floor keeps a shadow."])
    s.formulas = [("Gouraud", svg(r"I(p) = \sum_j b_j\, I(v_j)")),
                  ("Phong shading", svg(r"N(p) = \frac{\sum_j b_j N_j}{|\sum_j b_j N_j|}"))]
    modes = ("flat", "gouraud", "phong")
    renders = {m: ctx.render(SCENE, f"local:shading={m}") if m != "phong" else ctx.render(SCENE, "local") for m in modes}
    s.figures.append(Figure("modes", "Coarse sphere (120 triangles, left) and smooth sphere (right)",
                            [panel(ctx, m, renders[m], f"{m} shading") for m in modes]))
    p, n = ctx.positions(SCENE)
    coarse = ball(p, *COARSE, margin=0.12)
    peaks = {m: float(metrics.luminance(r.image)[coarse].max()) if coarse.any() else 0.0 for m, r in renders.items()}
    lost = 1.0 - peaks["gouraud"] / peaks["phong"] if peaks["phong"] > 0 else float("nan")
    s.claims.append(claim(
        f"On the coarse sphere Gouraud shading loses {100 * lost:.0f} % of the highlight's peak that Phong shading "
        "keeps: no vertex lies under the highlight, so interpolating the vertices' colours cannot make it.",
        "peak luminance on the coarse sphere: Gouraud < 90 % of Phong; the share lost is 1 − Gouraud / Phong",
        {"Gouraud": peaks["gouraud"], "Phong": peaks["phong"], "share lost": lost},
        lambda v: v["Gouraud"] < 0.9 * v["Phong"] and abs(v["share lost"] - (1 - v["Gouraud"] / v["Phong"])) < 1e-9,
        otherwise=f"On the coarse sphere Gouraud keeps most of the highlight's peak here (it loses {100 * lost:.0f} %)."))
    s.values["gouraud_peak_lost"] = lost
    free = {m: ctx.render(SCENE, f"local:shading={m},shadows=false") for m in modes}
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    shade = floor & shadow_mask(renders["phong"].image, free["phong"].image, 0.9)
    ratio = {m: lum(renders[m].image, shade) / max(lum(free[m].image, shade), 1e-12) for m in modes}
    s.claims.append(claim(
        "The floor keeps its shadow in every mode: where shadow rays block the light, the floor is dark in flat, "
        "Gouraud and Phong shading alike.",
        "floor in Phong's umbra < 10 % of the same pixels without shadow rays, in each mode",
        {**{m: ratio[m] for m in modes}, "shadow pixels": float(shade.sum())},
        lambda v: v["shadow pixels"] > 0 and all(v[m] < 0.1 for m in modes),
        otherwise="Only Phong shading keeps the spheres' shadows on the floor. The floor is a two-triangle mesh: flat "
                  "and Gouraud shading light it at its centroids or corners, which nothing shadows, so the shadow "
                  "disappears (a finely tessellated floor would keep it)."))
    y_free = metrics.luminance(free["flat"].image)
    lit = floor & (metrics.luminance(renders["flat"].image) >= 0.99 * y_free) & (y_free > 0)
    y_flat = metrics.luminance(renders["flat"].image)[lit]
    values, counts = np.unique(np.round(y_flat, 4), return_counts=True) if y_flat.size else (np.zeros(0), np.zeros(0))
    top_two = float(np.sort(counts)[-2:].sum() / counts.sum()) if counts.size else float("nan")
    s.claims.append(claim(
        f"In flat mode the floor is lit once per triangle: two values cover {100 * top_two:.0f} % of its fully lit "
        "pixels, like the facets of the coarse sphere.",
        "share of the fully lit floor's pixels (flat mode) taking its two most common values ≥ 90 %",
        {"two-value share": top_two, "distinct values": float(values.size)},
        lambda v: v["two-value share"] >= 0.9,
        otherwise="In flat mode the floor is still shaded per pixel: its brightness varies across it."))
    s.numbers = [(f"{m}: coarse-sphere peak", fmt(peaks[m]), "luminance") for m in modes]
    s.commands = [command(f"render {SCENE} --method local:shading=flat -o flat.exr"),
                  command(f"render {SCENE} --method local:shading=gouraud -o gouraud.exr"),
                  command(f"render {SCENE} --method local -o phong.exr")]
    return s
