"""Section 8. Shading: flat, Gouraud, Phong on a coarse and a smooth sphere."""

from __future__ import annotations

from .. import metrics
from .claims import claim, fmt
from .common import ball, command, erode, lum, panel, plane, shadow_mask
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "COARSE", "FLOOR_CELLS", "SCENE"]

SCENE = "shading-modes"
COARSE = ((-1.2, 0.9, 0.0), 0.9)
FLOOR_CELLS = 64          # the scene's floor=grid (mitsuba_scenes/data/floor_grid_64.obj)


def build(ctx) -> Section:
    s = Section("shading", 8, "Shading: flat, Gouraud, Phong", [
        "Flat shading lights each triangle once, with its face normal: facets show. Gouraud shading lights the "
        "vertices and interpolates the colours: smooth, but a highlight that falls between vertices is smeared "
        "or lost. Phong shading interpolates the normals and lights every pixel: the highlight is round again.",
        "Shadow rays start where the lighting is evaluated: at each pixel in Phong shading, but at the triangle "
        "centroids (flat) or vertices (Gouraud) otherwise — which decides whether a large, coarse triangle keeps "
        "a shadow. The floor here is a fine grid of small triangles, so all three modes light it alike; a floor of "
        "two triangles (--set floor=quad) would be lit at two centroids or four far corners, and lose its shadow."])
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
        otherwise="Only Phong shading keeps the spheres' shadows whole on the floor: flat and Gouraud shading test "
                  "the shadow at the floor triangles' centroids or corners, not at the pixels."))
    y = {m: lum(renders[m].image, floor) for m in modes}
    off = {m: abs(y[m] / y["phong"] - 1.0) if y["phong"] > 0 else float("nan") for m in ("flat", "gouraud")}
    s.claims.append(claim(
        f"The floor is a fine grid ({FLOOR_CELLS} × {FLOOR_CELLS} cells), so the three modes light it alike and it "
        f"does not catch the eye: its mean brightness under flat and Gouraud shading is within "
        f"{100 * max(off.values()):.1f} % of Phong's (flat shading still shows the cells, as faint tiles and a stair-stepped shadow edge).",
        "mean floor luminance: flat and Gouraud each within 5 % of Phong's",
        {**{f"floor {m}": y[m] for m in modes}, **{f"off {m}": off[m] for m in off}},
        lambda v: v["off flat"] < 0.05 and v["off gouraud"] < 0.05,
        otherwise=f"The three floors differ in brightness (flat {fmt(y['flat'])}, Gouraud {fmt(y['gouraud'])}, "
                  f"Phong {fmt(y['phong'])}): their triangles are lit at centroids or vertices far from the pixels."))
    s.numbers = [(f"{m}: coarse-sphere peak", fmt(peaks[m]), "luminance") for m in modes]
    s.commands = [command(f"render {SCENE} --method local:shading=flat -o flat.exr"),
                  command(f"render {SCENE} --method local:shading=gouraud -o gouraud.exr"),
                  command(f"render {SCENE} --method local -o phong.exr")]
    return s
