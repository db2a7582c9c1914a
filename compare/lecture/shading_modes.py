"""Section 8. Shading: flat, Gouraud, Phong on a coarse and a smooth sphere."""

from __future__ import annotations

import functools

import mitsuba_scenes

from .. import metrics
from .claims import claim, fmt
from .common import ball, command, erode, lum, panel, plane, shadow_mask
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "COARSE", "FLOOR_CELLS", "SCENE"]

SCENE = "shading-modes"
COARSE = ((-1.2, 0.9, 0.0), 0.9)
SMOOTH = ((1.2, 0.9, 0.0), 0.9)
FLOOR_CELLS = 64          # the scene's floor=grid (mitsuba_scenes/data/floor_grid_64.obj)


def self_shadowed(shadowed, unshadowed, mask) -> float:
    """The share of ``mask``'s pixels that their shadow rays darken below half of the same pixel without
    shadow rays (on a sphere lit by one point light and nothing between: the sphere shadowing itself)."""
    if not mask.any():
        return float("nan")
    y, y_free = metrics.luminance(shadowed), metrics.luminance(unshadowed)
    return float(((y < 0.5 * y_free) & (y_free > 0))[mask].mean())


def _terminator(ctx, s, renders, free, p) -> None:
    """The shadow-terminator notches: interpolated normals light a pixel whose flat facet the light cannot see."""
    above = p[..., 1] > 0.03                   # the sphere's own pixels, not the floor it shadows around its foot
    spheres = {"coarse": ball(p, *COARSE, margin=0.08) & above, "smooth": ball(p, *SMOOTH, margin=0.08) & above}
    v = {f"{m} {k}": self_shadowed(renders[m].image, free[m].image, mask)
         for m in ("flat", "gouraud", "phong") for k, mask in spheres.items()}
    s.claims.append(claim(
        f"The black jagged notches on the lower, lit side of the coarse sphere under Gouraud and Phong shading are "
        f"the shadow-terminator artefact, not a property of the shading: the interpolated normal says the point "
        f"faces the light, but the shadow ray leaves the flat facet, which the sphere's own facets hide from the "
        f"light. Shadow rays darken {100 * v['phong coarse']:.1f} % of the coarse sphere's pixels under Phong "
        f"shading ({100 * v['gouraud coarse']:.1f} % Gouraud) against {100 * v['flat coarse']:.1f} % under flat "
        f"shading, whose face normal agrees with its facet, and {100 * v['phong smooth']:.1f} % of the finer "
        "smooth sphere's under Phong shading.",
        "share of a sphere's pixels under half their brightness without shadow rays: coarse Phong > 2 × coarse "
        "flat and > 2 × smooth Phong", v,
        lambda x: x["phong coarse"] > 2 * x["flat coarse"] and x["phong coarse"] > 2 * x["phong smooth"],
        otherwise=f"Black notches on a coarse sphere under Gouraud and Phong shading are the shadow-terminator "
                  f"artefact (the shadow ray leaves the flat facet, the normal is interpolated); at this image size "
                  f"they are too few to measure: shadow rays darken {100 * v['phong coarse']:.1f} % of the coarse "
                  f"sphere's pixels under Phong shading, {100 * v['flat coarse']:.1f} % under flat shading."))
    s.values["terminator"] = v


def _costs(ctx, renders) -> list:
    """What each mode costs here: a ray caster shades every pixel once (flat: at its triangle's centroid) or
    three times (Gouraud: at its triangle's three vertices), so the rasterizer's order (faces < vertices <
    pixels) does not hold; the counts beside the seconds say why."""
    faces, vertices = mesh_counts(SCENE)
    pixels = int(renders["phong"].image.shape[0] * renders["phong"].image.shape[1])
    per_pixel = {"flat": 1, "gouraud": 3, "phong": 1}
    raster = {"flat": f"{faces} faces", "gouraud": f"{vertices} vertices", "phong": f"{pixels} pixels"}
    return [(f"{m}: lighting evaluations", f"{per_pixel[m] * pixels}",
             f"ray caster: {per_pixel[m]} per pixel × {pixels} pixels; a rasterizer would light {raster[m]}; "
             f"render {fmt(getattr(renders[m], 'seconds', float('nan')))} s") for m in ("flat", "gouraud", "phong")]


@functools.cache
def mesh_counts(scene: str) -> tuple[int, int]:
    """(faces, vertices) of ``scene``'s triangle meshes, read from their OBJ files (once a process: the dry pass
    and the real one count the same files)."""
    faces = vertices = 0
    for shape in mitsuba_scenes.build(scene).values():
        if isinstance(shape, dict) and shape.get("type") == "obj":
            with open(shape["filename"]) as f:
                for line in f:
                    faces += line.startswith("f ")
                    vertices += line.startswith("v ")
    return faces, vertices


def build(ctx) -> Section:
    s = Section("shading", 8, "Shading: flat, Gouraud, Phong", [
        "Flat shading lights each triangle once, with its face normal: facets show. Gouraud shading lights the "
        "vertices and interpolates the colours: smooth, but a highlight that falls between vertices is smeared "
        "or lost. Phong shading interpolates the normals and lights every pixel: the highlight is round again.",
        "Shadow rays start where the lighting is evaluated: at each pixel in Phong shading, but at the triangle "
        "centroids (flat) or vertices (Gouraud) otherwise — which decides whether a large, coarse triangle keeps "
        "a shadow. The floor here is a fine grid of small triangles, so all three modes light it alike; a floor of "
        "two triangles (--set floor=quad) would be lit at two centroids or four far corners, and lose its shadow.",
        "The lecture's cost order (flat per face < Gouraud per vertex < Phong per pixel) is a rasterizer's. This "
        "renderer is a ray caster: it finds each pixel's triangle first, then lights it once at that pixel (Phong), "
        "once at its triangle's centroid (flat) or three times at its vertices (Gouraud): per pixel, Phong is "
        "no dearer than flat, and Gouraud evaluates three times as often. The seconds under the figure do not "
        "follow either order: tracing the rays and compiling Mitsuba's kernels cost more than the lighting. The "
        "table counts the lighting evaluations of both."])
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
    _terminator(ctx, s, renders, free, p)
    _floor_alike(s, renders, floor, modes)
    s.numbers = [(f"{m}: coarse-sphere peak", fmt(peaks[m]), "luminance") for m in modes]
    s.numbers += _costs(ctx, renders)
    s.commands = [command(f"render {SCENE} --method local:shading=flat -o flat.exr"),
                  command(f"render {SCENE} --method local:shading=gouraud -o gouraud.exr"),
                  command(f"render {SCENE} --method local -o phong.exr")]
    return s


def _floor_alike(s, renders, floor, modes) -> None:
    """The fine floor grid is lit alike by the three modes: its mean brightness, checked."""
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
