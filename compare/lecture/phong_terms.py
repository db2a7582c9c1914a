"""Section 5. The Phong model term by term; n and k_s; Phong vs Blinn-Phong; classic vs normalized; ambient."""

from __future__ import annotations

import math

import numpy as np

from .. import metrics
from ..engine.render import Render
from ..studies import analysis
from .claims import claim, fmt
from .common import command, label, panel, shadow_mask
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["AMBIENT", "build", "TERMS_SCENE"]

TERMS_SCENE = "phong-spheres"
AMBIENT = 0.15


def _aov(render, name):
    return np.stack([render.aovs[f"{name}.{c}"] for c in "RGB"], axis=2)


def build(ctx) -> Section:
    s = Section("phong", 5, "The Phong model, term by term", [
        "The lecture's model adds three terms: ambient (a constant stand-in for all indirect light), diffuse "
        "(Lambert) and specular (a highlight around the mirror direction R, sharpened by the exponent n).",
        "Blinn-Phong measures the highlight with the half vector H instead of R. The lecture's classic formula "
        "reflects more light than it receives (a white diffuse surface returns π times the light), so only the "
        "energy-normalized version can be path traced fairly.",
        "The ambient term decides the colour of shadows: without it they are black."])
    s.formulas = [("Phong", svg(r"I = k_a I_a + \sum_i \left[ I_d k_d \max(L_i\cdot N,0) + I_s k_s \max(R_i\cdot E,0)^n \right]")),
                  ("mirror direction", svg(r"R = 2N(N\cdot L) - L")),
                  ("Blinn-Phong", svg(r"H = \frac{L+E}{|L+E|},\;\; k_s \max(N\cdot H, 0)^n")),
                  ("normalized", svg(r"f_r = \frac{k_d}{\pi} + k_s\frac{n+2}{2\pi}\cos^n\alpha"))]

    # the term strip from local's AOVs
    r = ctx.render(TERMS_SCENE, {"name": "local", "ambient": AMBIENT, "aovs": "ambient,diffuse,specular"})
    ambient, diffuse, specular = AMBIENT * _aov(r, "ambient"), _aov(r, "diffuse"), _aov(r, "specular")
    total = ambient + diffuse + specular
    ev = 0.0
    s.figures.append(Figure("terms", "ambient | diffuse | specular | sum (local's AOVs)", [
        Panel(ctx.image("term-ambient", ambient, ev), f"ambient k_a I_a (I_a = {AMBIENT})"),
        Panel(ctx.image("term-diffuse", diffuse, ev), "diffuse I_d k_d max(L·N, 0)"),
        Panel(ctx.image("term-specular", specular, ev), "specular I_s k_s max(R·E, 0)^n"),
        Panel(ctx.image("term-sum", r.image, ev), "sum = the rendered image", f"{r.spp} spp · {r.seconds:.2f} s")]))
    error = float(np.abs(total - r.image).max()) if not ctx.dry else 0.0
    s.claims.append(claim("The three terms add up to the rendered image.",
                          "max |ambient + diffuse + specular − image| < 1e-4 × max(image) + 1e-6",
                          {"max difference": error, "max image": float(r.image.max())},
                          lambda v: v["max difference"] <= 1e-4 * v["max image"] + 1e-6))

    # n across, k_s down; and Phong against Blinn-Phong on the same grid
    side = max(ctx.quality.long_side, 96)
    phong = ctx.render("phong-grid", "local:aovs=specular", long_side=side)
    blinn = ctx.render("phong-grid", "local:aovs=specular", long_side=side, lobe="blinn")
    s.figures.append(Figure("grid", "n = 4, 16, 64, 256 left to right; k_s = 0.6, 0.3, 0.1 top to bottom", [
        panel(ctx, "grid-phong", phong, "Phong: max(R·E, 0)^n"),
        panel(ctx, "grid-blinn", blinn, "Blinn-Phong: max(N·H, 0)^n")],
        caption="With the same n, Blinn-Phong's highlight is wider: the angle between N and H is about half "
                "the angle between R and E (n ≈ 4× as large gives about the same highlight)."))
    def highlight(render):
        y = metrics.luminance(_aov(render, "specular"))
        return float((y > 0.1 * y.max()).sum()) if y.max() > 0 else 0.0
    bright_p, bright_b = highlight(phong), highlight(blinn)
    s.claims.append(claim("At the same exponent, Blinn-Phong's highlights cover more pixels than Phong's.",
                          "pixels whose specular term exceeds 10 % of its maximum: Blinn > Phong",
                          {"Phong pixels": bright_p, "Blinn pixels": bright_b}, lambda v: v["Blinn pixels"] > v["Phong pixels"]))

    # classic against normalized: a white-ish diffuse plane under a point light
    normalized = ctx.render("lit-plane", "local", long_side=32)
    classic = ctx.render("lit-plane", "local", long_side=32, material="phong-classic")
    ratio = float(classic.image.mean() / normalized.image.mean()) if normalized.image.mean() > 0 else float("nan")
    s.claims.append(claim(
        "The classic formula makes the plane π times brighter than the energy-conserving one: its diffuse albedo "
        "is π k_d, more light out than in for k_d > 1/π, which is why a path tracer cannot use it.",
        "classic / normalized = π within 1 %", {"ratio": ratio, "π": math.pi},
        lambda v: abs(v["ratio"] - math.pi) < 0.01 * math.pi))
    ev = -2.0
    s.figures.append(Figure("classic", "The lit plane: normalized | classic (both at −2 EV)", [
        panel(ctx, "plane-normalized", normalized, "normalized k_d/π", ev),
        panel(ctx, "plane-classic", classic, "classic k_d (no 1/π)", ev)], exposure=ev))

    # the ambient term: off, on, fitted to the path-traced reference
    scene = "cornell-box-point"
    reference, _ = ctx.reference(scene)
    off = ctx.render(scene, "local:aovs=ambient")
    on = ctx.render(scene, "local:ambient=0.2")
    free = ctx.render(scene, "local:shadows=false")
    fitted = (analysis.fit_ambient(reference.image, off.image, _aov(off, "ambient")) if not ctx.dry
              else {"ambient": 0.0, "image": off.image})
    fitted_render = Render(fitted["image"], {}, off.seconds, off.spp, off.seed, {})
    s.figures.append(Figure("ambient", f"{scene}: ambient off | on (I_a = 0.2) | fitted | path", [
        panel(ctx, "ambient-off", off, "local, no ambient"),
        panel(ctx, "ambient-on", on, "local, I_a = 0.2"),
        panel(ctx, "ambient-fitted", fitted_render, f"local, I_a = {fitted['ambient']:.3g} fitted to path"),
        panel(ctx, "ambient-path", reference, label("path"))],
        caption="The fitted I_a is the least-squares best single ambient radiance for local's own image against "
                "the path-traced reference of this scene (the same render shown on the right)."))
    shadows = shadow_mask(off.image, free.image, 0.9)
    s.claims.append(claim(
        "Without the ambient term the shadows are black; with it they take the colour k_a I_a.",
        "mean luminance in the shadows: off < 1e-4, on > 1e-3",
        {"off": float(metrics.luminance(off.image)[shadows].mean()) if shadows.any() else 0.0,
         "on": float(metrics.luminance(on.image)[shadows].mean()) if shadows.any() else 0.0,
         "shadow pixels": float(shadows.sum())},
        lambda v: v["shadow pixels"] > 0 and v["off"] < 1e-4 and v["on"] > 1e-3))
    s.values.update({"classic_ratio": ratio, "fitted_ambient": fitted["ambient"]})
    s.numbers = [("classic / normalized brightness", fmt(ratio, 4), "π = 3.142"),
                 ("fitted I_a", fmt(fitted["ambient"]), f"against path at {reference.spp} spp")]
    s.commands = [command(f"render {TERMS_SCENE} --method local:ambient={AMBIENT},aovs=specular -o terms.exr"),
                  command("render phong-grid --method local --set lobe=blinn -o blinn.exr"),
                  command("render lit-plane --method local --set material=phong-classic -o classic.exr"),
                  command(f"compare {scene}")]
    return s
