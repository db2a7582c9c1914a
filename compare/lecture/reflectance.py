"""Section 4. Surface reflectance: mirror, diffuse (Lambert), glossy; smooth against rough."""

from __future__ import annotations

import math

import numpy as np

from .. import metrics
from .claims import claim, fmt
from .common import ball, clipped_share, command, label, panel
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "EXPONENTS", "SCENE", "SMOOTH"]

SCENE = "shading-modes"
SMOOTH = ((1.2, 0.9, 0.0), 0.9)
EXPONENTS = (4.0, 16.0, 64.0, 256.0, 1024.0)


def build(ctx) -> Section:
    s = Section("reflectance", 4, "Surface reflectance: mirror, diffuse, glossy; smooth and rough", [
        "A mirror sends light one way; a diffuse (Lambertian) surface spreads it evenly, so its brightness "
        "depends only on the angle to the light, cos θ = max(L·N, 0); a glossy surface does something between.",
        "In the Phong model the exponent n sets how smooth the surface looks: the larger n, the smaller and "
        "sharper the highlight. Mitsuba's rough plastic does the same with its roughness α (small α = smooth)."])
    s.formulas = [("Lambert", svg(r"I_d\,k_d\,\cos\theta = I_d\,k_d \max(L\cdot N, 0)")),
                  ("glossy lobe (Phong)", svg(r"k_s \max(R\cdot E, 0)^n")),
                  ("same width in rough plastic", svg(r"\alpha = \sqrt{2/(n+2)}"))]
    p, _ = ctx.positions(SCENE)
    smooth = ball(p, *SMOOTH, margin=0.05)
    local_srcs, path_srcs, peaks, widths, images, highlights = [], [], [], [], [], []
    for n in EXPONENTS:
        r = ctx.render(SCENE, "local", exponent=n)
        g = ctx.render(SCENE, "path", ctx.quality.ref_spp // 4, material="mitsuba", exponent=n)
        local_srcs.append(ctx.image(f"local-n{int(n)}", r.image))
        path_srcs.append(ctx.image(f"roughplastic-n{int(n)}", g.image))
        y = metrics.luminance(r.image)[smooth] if np.any(smooth) else np.zeros(1)
        peaks.append(float(y.max()))
        images.append(r.image)
        highlights.append(smooth & (metrics.luminance(r.image) > 0.5 * y.max()))
        widths.append(float((y > 0.5 * y.max()).mean()) if y.max() > 0 else 0.0)
    values = [f"n = {int(n)} (α = {math.sqrt(2 / (n + 2)):.3f})" for n in EXPONENTS]
    s.figures.append(Figure("exponent", "Smooth and rough: drag through the exponent n (and roughness α)", compare=False,
                            slider={"name": "n", "values": values,
                                    "rows": [{"label": "local, Phong with exponent n", "srcs": local_srcs},
                                             {"label": f"path, rough plastic with α, {ctx.quality.ref_spp // 4} spp",
                                              "srcs": path_srcs}]}))
    s.values.update({"peaks": peaks, "half_max_area": widths})
    clipped = [clipped_share(img, 0.0, peak_region) for img, peak_region in zip(images, highlights)]
    s.values["highlight_clipped"] = clipped
    first_clipped = next((int(n) for n, c in zip(EXPONENTS, clipped) if c > 0.03), None)
    display = ("none of the highlights clips at 0 EV" if first_clipped is None else
               f"from n = {first_clipped} on the display clips the highlight to white (at n = {int(EXPONENTS[-1])}, "
               f"{100 * clipped[-1]:.0f} % of its pixels), so its peak is read from the numbers, not the picture")
    s.claims.append(claim(
        f"As n grows the highlight on the smooth sphere gets smaller; in this energy-normalized lobe (the one the "
        f"path tracer's rough plastic matches) its peak radiance also grows, {fmt(peaks[0])} at n = 4 to "
        f"{fmt(peaks[-1])} at n = {int(EXPONENTS[-1])}: {display}.",
        "peak luminance at the largest n > at n = 4, the area above half the peak shrinks, and the sentence "
        "names the first n whose highlight clips more than 3 % (at 0 EV)",
        {"peak n=4": peaks[0], "peak n=1024": peaks[-1], "area n=4": widths[0], "area n=1024": widths[-1],
         "clipped n=4": clipped[0], "clipped n=1024": clipped[-1]},
        lambda v: v["peak n=1024"] > v["peak n=4"] and v["area n=1024"] < v["area n=4"]))
    s.numbers = [(f"n = {int(n)}", fmt(pk), "peak luminance of the smooth sphere (local)") for n, pk in zip(EXPONENTS, peaks)]
    s.commands = [command(f"render {SCENE} --method local --set exponent=256 -o glossy.exr"),
                  command(f"render {SCENE} --method path --set material=mitsuba --set exponent=256 -o rough.exr")]
    return s
