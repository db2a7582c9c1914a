"""Section 5. The Phong model term by term; n and k_s; Phong vs Blinn-Phong; classic vs normalized; ambient."""

from __future__ import annotations

import math

import numpy as np

from mitsuba_scenes.lecture import GRID_EXPONENTS, GRID_SPECULAR, grid_centre

from .. import metrics
from ..engine.render import Render
from ..studies import analysis
from . import diagrams
from .claims import claim, fmt
from .common import ball, clipped_share, command, label, panel, shadow_mask, unclipped_ev
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["AMBIENT", "build", "TERMS_SCENE"]

TERMS_SCENE = "phong-spheres"
AMBIENT = 0.15
CLASSIC = "phong-classic"      # the lecture's formula as written, where the page teaches it (local only)


# phong-spheres' middle sphere (n = 64), its light and its camera (mitsuba_scenes.objects.phong_spheres)
SPHERE_CENTRE, SPHERE_RADIUS, LIGHT, EYE, SPHERE_N = (0.0, 1.0, 0.0), 1.0, (-3.0, 6.0, 6.0), (0.0, 2.0, 11.0), 64.0


def add_diagrams(ctx, s) -> None:
    """The vectors of the formula at a point of the scene, and Blinn against Phong at a grazing light."""
    c = np.asarray(SPHERE_CENTRE)
    to_light, to_eye = (np.subtract(v, c) / np.linalg.norm(np.subtract(v, c)) for v in (LIGHT, EYE))
    normal = 0.8 * to_light + 1.2 * to_eye           # a point beside the highlight: α is not 0
    normal /= np.linalg.norm(normal)
    png = ctx.path("vectors.png")
    geometry = diagrams.vectors(png, c + SPHERE_RADIUS * normal, normal, LIGHT, EYE, SPHERE_N) if not ctx.dry else {}
    s.figures.append(Figure("vectors", "N, L, R, E, H at a point of the middle sphere", plot=ctx.rel(png),
                            plot_svg=ctx.rel(png.with_suffix(".svg")), compare=False,
                            alt="Vector diagram: the normal N, the direction L to the light, its mirror direction R "
                                "= 2N(N·L) − L, the direction E to the eye and the half vector H, with the angles θ "
                                "and α, at a point of the scene's middle sphere.",
                            caption="Computed from phong-spheres' own light, camera and middle sphere: θ is the angle "
                                    "between N and L (diffuse: cos θ), α between R and E (Phong: cos^n α); Blinn uses "
                                    "the angle between N and H instead."))
    png = ctx.path("blinn-grazing.png")
    match = diagrams.blinn_match(png, 16.0) if not ctx.dry else {20.0: {"ratio": 4.0}, 80.0: {"ratio": 4.0}}
    near, grazing = match[20.0]["ratio"], match[80.0]["ratio"]
    s.figures.append(Figure("blinn-grazing", "Phong (n = 16) against Blinn-Phong (n′ = 4n and fitted), light at 20° "
                            "and at 80°", plot=ctx.rel(png), plot_svg=ctx.rel(png.with_suffix(".svg")), compare=False,
                            alt="Two plots of the specular lobe against the view angle: Phong with n = 16, Blinn-Phong "
                                "with n′ = 64 and with the best-fitting n′, for a light near the normal and a grazing "
                                "light.",
                            caption=f"The exponent that makes Blinn's lobe closest to Phong's (least squares over every "
                                    f"view direction of the hemisphere): {near:.1f} n with the light at 20°, {grazing:.1f} n at 80°. The "
                                    "“4n” rule holds near the normal; at grazing light the two lobes differ in shape, "
                                    "not only in width."))
    s.values.update({"vectors": geometry, "blinn_ratio_near": near, "blinn_ratio_grazing": grazing})
    s.claims.append(claim(
        f"Near the normal Blinn-Phong matches Phong with n′ ≈ 4n (measured: {near:.1f} n); at a grazing light the "
        f"best n′ is {grazing:.1f} n, so the rule fails where the two differ most.",
        "fitted n′/n at 20° within 3–5, and at 80° differs from it by more than 10 %",
        {"near": near, "grazing": grazing},
        lambda v: 3 <= v["near"] <= 5 and abs(v["grazing"] - v["near"]) > 0.1 * v["near"]))


def grid_clipping(ctx, side: int, renders, ev: float) -> list:
    """Per sphere of phong-grid and per render: the share of its highlight pixels (specular AOV above
    10 % of that sphere's peak) that clip at ``ev``."""
    p, _ = ctx.positions("phong-grid", long_side=side)
    shares = []
    for row in range(len(GRID_SPECULAR)):
        for column in range(len(GRID_EXPONENTS)):
            sphere = ball(p, grid_centre(row, column), 0.45)
            for render in renders:
                y = metrics.luminance(_aov(render, "specular"))
                peak = float(y[sphere].max()) if sphere.any() else 0.0
                highlight = sphere & (y > 0.1 * peak) if peak > 0 else sphere & False
                shares.append(clipped_share(render.image, ev, highlight))
    return shares


def _fit_numbers(ctx, reference, off, fitted) -> dict:
    if ctx.dry:
        return {"relmse off": 0.0, "relmse fitted": 0.0, "mse off": 0.0, "mse fitted": 0.0}
    return {"relmse off": ctx.metric("relmse", reference, off), "relmse fitted": ctx.metric("relmse", reference, fitted),
            "mse off": ctx.metric("mse", reference, off), "mse fitted": ctx.metric("mse", reference, fitted)}


def ambient_fit_words(ctx, reference, off, fitted) -> str:
    """What the fitted ambient does to the errors, in a sentence built from the measured numbers."""
    v = _fit_numbers(ctx, reference, off, fitted)
    mse = f"MSE {fmt(v['mse off'])} → {fmt(v['mse fitted'])}"
    rel = f"relMSE {fmt(v['relmse off'])} → {fmt(v['relmse fitted'])}"
    if v["relmse fitted"] > v["relmse off"]:
        return (f"The fit lowers the squared error it minimizes ({mse}) but makes the relative error worse "
                f"({rel}): one constant over-lights the dark pixels, where relMSE weighs each error by 1/r², and "
                "under-lights the bright ones.")
    return f"The fit lowers both errors ({mse}; {rel})."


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

    add_diagrams(ctx, s)

    # the term strip from local's AOVs, with the lecture's own (classic, unnormalized) formula
    r = ctx.render(TERMS_SCENE, {"name": "local", "ambient": AMBIENT, "aovs": "ambient,diffuse,specular"},
                   material=CLASSIC)
    ambient, diffuse, specular = AMBIENT * _aov(r, "ambient"), _aov(r, "diffuse"), _aov(r, "specular")
    total = ambient + diffuse + specular
    ev = unclipped_ev(r.image)
    s.figures.append(Figure("terms", f"ambient | diffuse | specular | sum (local's AOVs; the lecture's classic formula, "
                                     f"{ev:+g} EV: no pixel clips)", [
        Panel(ctx.image("term-ambient", ambient, ev), f"ambient k_a I_a (I_a = {AMBIENT})"),
        Panel(ctx.image("term-diffuse", diffuse, ev), "diffuse I_d k_d max(L·N, 0)"),
        Panel(ctx.image("term-specular", specular, ev), "specular I_s k_s max(R·E, 0)^n"),
        Panel(ctx.image("term-sum", r.image, ev), "sum = the rendered image", f"{r.spp} spp · {r.seconds:.2f} s")],
        exposure=ev, caption=f"Rendered with material={CLASSIC}: the lecture's formula as written, k_d max(L·N, 0) + "
                             f"k_s max(R·E, 0)^n with no 1/π and no (n+2)/2π."))
    error = float(np.abs(total - r.image).max()) if not ctx.dry else 0.0
    s.claims.append(claim("The three terms add up to the rendered image.",
                          "max |ambient + diffuse + specular − image| < 1e-4 × max(image) + 1e-6",
                          {"max difference": error, "max image": float(r.image.max())},
                          lambda v: v["max difference"] <= 1e-4 * v["max image"] + 1e-6))

    # n across, k_s down; and Phong against Blinn-Phong on the same grid: the lecture's classic formula,
    # whose highlight peaks at k_s I_s whatever n, so that the k_s rows differ and n only sharpens
    side = ctx.quality.long_side
    phong = ctx.render("phong-grid", "local:aovs=specular", long_side=side, material=CLASSIC)
    blinn = ctx.render("phong-grid", "local:aovs=specular", long_side=side, lobe="blinn", material=CLASSIC)
    grid_ev = unclipped_ev(phong.image, blinn.image)
    clipped = grid_clipping(ctx, side, (phong, blinn), grid_ev)
    s.figures.append(Figure("grid", "n = 4, 16, 64, 256 left to right; k_s = 0.6, 0.3, 0.1 top to bottom", [
        panel(ctx, "grid-phong", phong, "Phong: max(R·E, 0)^n", grid_ev),
        panel(ctx, "grid-blinn", blinn, "Blinn-Phong: max(N·H, 0)^n", grid_ev)], exposure=grid_ev,
        caption=f"The lecture's classic formula (material={CLASSIC}), written at {grid_ev:+g} EV so that no "
                f"highlight clips (the most clipped sphere: {100 * max(clipped):.1f} % of its highlight): the "
                "k_s rows dim the highlight, n only narrows it. With the same n, Blinn-Phong's highlight is wider: "
                "the angle between N and H is about half the angle between R and E (n ≈ 4× as large gives about "
                "the same highlight)."))
    s.claims.append(claim(
        "Every sphere's highlight is shown unclipped, so the three k_s rows are told apart by brightness.",
        "largest share of a sphere's highlight pixels (specular > 10 % of that sphere's peak) above display white "
        "≤ 3 %", {"most clipped sphere": max(clipped), "EV": grid_ev}, lambda v: v["most clipped sphere"] <= 0.03))
    def highlight(render):
        y = metrics.luminance(_aov(render, "specular"))
        return float((y > 0.1 * y.max()).sum()) if y.max() > 0 else 0.0
    bright_p, bright_b = highlight(phong), highlight(blinn)
    s.claims.append(claim("At the same exponent, Blinn-Phong's highlights cover more pixels than Phong's.",
                          "pixels whose specular term exceeds 10 % of its maximum: Blinn > Phong",
                          {"Phong pixels": bright_p, "Blinn pixels": bright_b}, lambda v: v["Blinn pixels"] > v["Phong pixels"]))

    # classic against normalized: a white-ish diffuse plane under a point light
    normalized = ctx.render("lit-plane", "local")
    classic = ctx.render("lit-plane", "local", material="phong-classic")
    ratio = float(classic.image.mean() / normalized.image.mean()) if normalized.image.mean() > 0 else float("nan")
    s.claims.append(claim(
        "The classic formula makes the plane π times brighter than the energy-conserving one: its diffuse albedo "
        "is π k_d, more light out than in for k_d > 1/π, which is why a path tracer cannot use it.",
        "classic / normalized = π within 1 %", {"ratio": ratio, "π": math.pi},
        lambda v: abs(v["ratio"] - math.pi) < 0.01 * math.pi))
    ev = unclipped_ev(normalized.image, classic.image)
    plane_clipped = max(clipped_share(normalized.image, ev), clipped_share(classic.image, ev))
    s.figures.append(Figure("classic", f"The lit plane: normalized | classic (both at {ev:+g} EV)", [
        panel(ctx, "plane-normalized", normalized, "normalized k_d/π", ev),
        panel(ctx, "plane-classic", classic, "classic k_d (no 1/π)", ev)], exposure=ev,
        caption=f"Both written at {ev:+g} EV, the exposure at which the brighter (classic) plane does not clip: "
                f"{100 * plane_clipped:.1f} % of the pixels clip."))
    s.claims.append(claim(f"At {ev:+g} EV neither plane clips, so the two brightnesses can be compared by eye.",
                          "share of either plane's pixels above display white at that EV = 0",
                          {"clipped share": plane_clipped, "EV": ev}, lambda v: v["clipped share"] == 0))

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
                "the path-traced reference of this scene (the same render shown on the right). " +
                ambient_fit_words(ctx, reference.image, off.image, fitted["image"])))
    shadows = shadow_mask(off.image, free.image, 0.9)
    s.claims.append(claim(
        "Without the ambient term the shadows are black; with it they take the colour k_a I_a.",
        "mean luminance in the shadows: off < 1e-4, on > 1e-3",
        {"off": float(metrics.luminance(off.image)[shadows].mean()) if shadows.any() else 0.0,
         "on": float(metrics.luminance(on.image)[shadows].mean()) if shadows.any() else 0.0,
         "shadow pixels": float(shadows.sum())},
        lambda v: v["shadow pixels"] > 0 and v["off"] < 1e-4 and v["on"] > 1e-3))
    s.values.update({"classic_ratio": ratio, "fitted_ambient": fitted["ambient"], "grid_ev": grid_ev,
                     "grid_clipped": clipped, "plane_ev": ev, "plane_clipped": plane_clipped,
                     "ambient_fit": _fit_numbers(ctx, reference.image, off.image, fitted["image"])})
    s.numbers = [("classic / normalized brightness", fmt(ratio, 4), "π = 3.142"),
                 ("fitted I_a", fmt(fitted["ambient"]), f"against path at {reference.spp} spp")]
    s.commands = [command(f"render {TERMS_SCENE} --method local:ambient={AMBIENT},aovs=specular -o terms.exr"),
                  command("render phong-grid --method local --set lobe=blinn -o blinn.exr"),
                  command("render lit-plane --method local --set material=phong-classic -o classic.exr"),
                  command(f"compare {scene}")]
    return s
