"""Section 5. The Phong model term by term; n and k_s; Phong vs Blinn-Phong; classic vs normalized; ambient."""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from mitsuba_scenes.lecture import GRID_EXPONENTS, GRID_SPECULAR, grid_centre

from .. import metrics
from ..engine.render import Render
from ..studies import analysis
from . import blinn, clamp, diagrams, figures, moving_eye
from .claims import claim, fmt
from .common import ball, clipped_share, command, erode, label, panel, shadow_mask, unclipped_ev
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["AMBIENT", "build", "plugin_blinn_fit", "plugin_lobe_cosines", "TERMS_SCENE"]

TERMS_SCENE = "phong-spheres"
AMBIENT = 0.15
CLASSIC = "phong-classic"      # the lecture's formula as written, where the page teaches it (local only)


# phong-spheres' middle sphere (n = 64), its light and its camera (mitsuba_scenes.objects.phong_spheres)
SPHERE_CENTRE, SPHERE_RADIUS, LIGHT, EYE, SPHERE_N = (0.0, 1.0, 0.0), 1.0, (-3.0, 6.0, 6.0), (0.0, 2.0, 11.0), 64.0
FRONT_INTENSITY = 120.0     # the scene's point light, W/sr
MIDDLE_KS = 0.35
# the camera stays where the scene puts it and narrows to the middle sphere: its radius subtends
# asin(1 / 11.05) = 5.2°, so 12° across (fov_axis smaller: a square's both sides) fills 87 % of the
# frame and leaves the neighbours out (their near edges are 6.2° off the axis)
CLOSE_UP_FOV = 12.0
K_D_RED = 0.3          # the spheres' k_d in red with material=phong-classic (phong_spheres' diffuse)


def add_diagrams(ctx, s) -> None:
    """The vectors of the formula at a point of the scene, and Blinn against Phong at a grazing light."""
    c = np.asarray(SPHERE_CENTRE)
    to_light, to_eye = (np.subtract(v, c) / np.linalg.norm(np.subtract(v, c)) for v in (LIGHT, EYE))
    normal = 0.8 * to_light + 1.2 * to_eye           # a point beside the highlight: α is not 0
    normal /= np.linalg.norm(normal)
    png = ctx.path("vectors.png")
    geometry = ctx.measured(lambda: diagrams.vectors(png, c + SPHERE_RADIUS * normal, normal, LIGHT, EYE, SPHERE_N),
                            dry={})
    s.figures.append(figures.plot_figure(
        ctx, "vectors", "N, L, R, E, H at a point of the middle sphere", png,
        alt="Vector diagram: the normal N, the direction L to the light, its mirror direction R "
            "= 2N(N·L) − L, the direction E to the eye and the half vector H, with the angles θ "
            "and α, at a point of the scene's middle sphere.",
        caption="Computed from phong-spheres' own light, camera and middle sphere: θ is the angle "
                "between N and L (diffuse: cos θ), α between R and E (Phong: cos^n α); Blinn uses "
                "the angle between N and H instead."))
    s.values["vectors"] = geometry
    _blinn_grazing(ctx, s)


def plugin_lobe_cosines(eyes: np.ndarray, light: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two lobes' cos α as the ``phong`` plugin that renders the page computes them: its ``eval``
    with the lecture's classic formula, k_d = 0, k_s = 1 and n = 1 (so f cos θ = cos α), towards every
    direction of ``eyes`` (the local frame, N = z) from a light at ``light``."""
    flat = eyes.reshape(-1, 3).astype(np.float32)
    out = []
    for lobe in ("phong", "blinn"):
        bsdf = mi.load_dict({"type": "phong", "diffuse_reflectance": 0.0, "specular_reflectance": 1.0,
                             "exponent": 1.0, "lobe": lobe, "normalized": False})
        si = dr.zeros(mi.SurfaceInteraction3f, len(flat))
        si.wi = mi.Vector3f(*(mi.Float(flat[:, i]) for i in range(3)))        # E, towards the eye
        value = bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*map(float, light)))
        out.append(np.array(value[0], dtype=np.float64).reshape(eyes.shape[:-1]))
    return out[0], out[1]


def plugin_blinn_fit(theta_light: float, exponent: float) -> float:
    """:func:`compare.lecture.diagrams.lobe_fit` measured on the plugin's lobes instead of the formulas."""
    eyes, weight, light = diagrams.hemisphere(theta_light)
    return diagrams.best_blinn_exponent(weight, *plugin_lobe_cosines(eyes, light), exponent)


def _blinn_grazing(ctx, s) -> None:
    """Blinn against Phong near the normal and at a grazing light: the matched exponent n′ fitted over the
    hemisphere, from the formulas (the plot) and from the plugin's own eval (the BSDF of the renders)."""
    n = 16.0
    png = ctx.path("blinn-grazing.png")
    match = ctx.measured(lambda: diagrams.blinn_match(png, n), dry=blinn.dry_match())
    near, grazing = match[20.0]["ratio"], match[80.0]["ratio"]
    plugin = ctx.measured(lambda: {a: plugin_blinn_fit(a, n) / n for a in (20.0, 80.0)}, dry={20.0: 4.0, 80.0: 4.0})
    s.figures.append(figures.plot_figure(
        ctx, "blinn-grazing", "Phong (n = 16) against Blinn-Phong (n′ = 4n and fitted), light at 20° and at 80°: "
        "in the plane of incidence and across it", png,
        alt="Four plots of the specular lobe: Phong with n = 16, Blinn-Phong with n′ = 64 and with the best-fitting "
            "n′, for a light near the normal and a grazing light; top in the plane of incidence, bottom across it "
            "through R.",
        caption=blinn.caption(match) + f" Fitted on the lobes of the phong plugin that renders the grid (its eval, "
                f"towards every direction): {plugin[20.0]:.1f} n and {plugin[80.0]:.1f} n."))
    s.values.update({"blinn_ratio_near": near, "blinn_ratio_grazing": grazing,
                     "blinn": {str(k): v for k, v in match.items()},
                     "blinn_ratio_plugin": {str(a): r for a, r in plugin.items()}})
    s.claims.append(blinn.the_claim(match))
    s.claims.append(blinn.mirror_side_claim(match))
    s.claims.append(claim(
        f"The phong plugin's own lobes give the same n′ as the formulas: {plugin[20.0]:.1f} n and {plugin[80.0]:.1f} n.",
        "plugin's fitted n′ within 2 % of the formulas' at 20° and 80°",
        {"near": near, "grazing": grazing, "plugin near": plugin[20.0], "plugin grazing": plugin[80.0]},
        lambda v: abs(v["plugin near"] / v["near"] - 1) < 0.02 and abs(v["plugin grazing"] / v["grazing"] - 1) < 0.02))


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
    return {"relmse off": ctx.metric("relmse", reference, off), "relmse fitted": ctx.metric("relmse", reference, fitted),
            "mse off": ctx.metric("mse", reference, off), "mse fitted": ctx.metric("mse", reference, fitted)}


def ambient_fit_words(v: dict) -> str:
    """What the fitted ambient does to the errors (``v`` from :func:`_fit_numbers`), in a sentence
    built from the measured numbers."""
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
        "Both cosines are clamped at 0, max(·, 0): a light behind the surface (L·N < 0) cannot light it, and "
        "without the clamp its term would be negative and take away the light of the other lights; (R·E) < 0 "
        "raised to an even n would draw a false highlight.",
        "The ambient term decides the colour of shadows: without it they are black."])
    s.formulas = [("Phong", svg(r"I = k_a I_a + \sum_i \left[ I_d k_d \max(L_i\cdot N,0) + I_s k_s \max(R_i\cdot E,0)^n \right]")),
                  ("mirror direction", svg(r"R = 2N(N\cdot L) - L")),
                  ("Blinn-Phong", svg(r"H = \frac{L+E}{|L+E|},\;\; k_s \max(N\cdot H, 0)^n")),
                  ("normalized", svg(r"f_r = \frac{k_d}{\pi} + k_s\frac{n+2}{2\pi}\cos^n\alpha"))]

    add_diagrams(ctx, s)
    terms = _terms(ctx, s)
    _moving_eye(ctx, s, terms)
    _clamp(ctx, s, terms)
    grid_ev, clipped = _grid(ctx, s)
    ratio, ev, plane_clipped = _classic(ctx, s)
    scene = "cornell-box-point"
    reference, fitted, fit = _ambient(ctx, s, scene)
    s.values.update({"classic_ratio": ratio, "fitted_ambient": fitted, "grid_ev": grid_ev,
                     "grid_clipped": clipped, "plane_ev": ev, "plane_clipped": plane_clipped, "ambient_fit": fit})
    s.numbers = [("classic / normalized brightness", fmt(ratio, 4), "π = 3.142"),
                 ("fitted I_a", fmt(fitted), f"against path at {reference.spp} spp")]
    s.commands = [command(f"render {TERMS_SCENE} --set fov={CLOSE_UP_FOV:g} --set resolution=384x384 --set "
                          f"material={CLASSIC} --method local:ambient={AMBIENT},aovs=ambient,diffuse,specular -o terms.exr"),
                  command(f"render {TERMS_SCENE} --set fov={CLOSE_UP_FOV:g} --set resolution=384x384 --set "
                          f"material={CLASSIC} --set orbit={moving_eye.ORBIT:g} --method local:aovs=diffuse,specular "
                          "-o turned.exr"),
                  command("render phong-grid --method local --set lobe=blinn -o blinn.exr"),
                  command("render lit-plane --method local --set material=phong-classic -o classic.exr"),
                  command(f"compare {scene}")]
    return s


def close_up(ctx) -> dict:
    """The scene parameters of the close-up on the middle sphere (n = 64): a square of the quality's long
    side, the lecture's classic formula."""
    side = ctx.quality.long_side
    return {"material": CLASSIC, "fov": CLOSE_UP_FOV, "resolution": f"{side}x{side}"}


def terms_render(ctx):
    """local's AOVs (ambient, diffuse, specular) on the close-up."""
    return ctx.render(TERMS_SCENE, {"name": "local", "ambient": AMBIENT, "aovs": "ambient,diffuse,specular"},
                      **close_up(ctx))


def _moving_eye(ctx, s, r) -> None:
    """The close-up from a second camera turned about the sphere (:mod:`compare.lecture.moving_eye`): the
    highlight moves, the diffuse term at the same points does not."""
    turned = ctx.render(TERMS_SCENE, {"name": "local", "ambient": AMBIENT, "aovs": "ambient,diffuse,specular"},
                        orbit=moving_eye.ORBIT, **close_up(ctx))
    views, eyes = [], []
    for render, orbit in ((r, 0.0), (turned, moving_eye.ORBIT)):
        points, _ = ctx.positions(TERMS_SCENE, orbit=orbit, **close_up(ctx))
        views.append((_aov(render, "diffuse"), _aov(render, "specular"), points))
        turn = math.radians(orbit)
        eyes.append((EYE[2] * math.sin(turn), EYE[1], EYE[2] * math.cos(turn)))
    side = r.image.shape[1]
    footprint = 2 * 11.0 * math.tan(math.radians(CLOSE_UP_FOV / 2)) / side     # a pixel's width at the sphere
    v = ctx.measured(lambda: moving_eye.numbers(views, SPHERE_CENTRE, SPHERE_RADIUS, LIGHT, eyes, footprint),
                     dry={"peak moved deg": 0.0, "predicted moved deg": 0.0, "peak off prediction deg": 0.0,
                          "peak shift px": 0.0, "shared points": 0.0, "diffuse median change": 0.0,
                          "diffuse p90 change": 0.0, "specular median change": 0.0})
    ev = unclipped_ev(r.image, turned.image)
    s.figures.append(Figure("moving-eye", f"The eye moves, the light stays: diffuse and specular from the scene's "
                                          f"camera | turned {moving_eye.ORBIT:g}° ({ev:+g} EV)", [
        Panel(ctx.image("eye-diffuse-0", views[0][0], ev), "diffuse, the scene's camera"),
        Panel(ctx.image(f"eye-diffuse-{moving_eye.ORBIT:g}", views[1][0], ev), f"diffuse, camera turned {moving_eye.ORBIT:g}°"),
        Panel(ctx.image("eye-specular-0", views[0][1], ev), "specular, the scene's camera"),
        Panel(ctx.image(f"eye-specular-{moving_eye.ORBIT:g}", views[1][1], ev), f"specular, camera turned {moving_eye.ORBIT:g}°")],
        exposure=ev, caption=moving_eye.caption(v)))
    s.values["moving_eye"] = v
    s.claims += moving_eye.claims(v)


def _clamp(ctx, s, r) -> None:
    """Why max(·, 0): the close-up sphere under a second light behind it, clamped and not
    (:mod:`compare.lecture.clamp`), and a check that the clamped picture is the renderer's own term."""
    points, _ = ctx.positions(TERMS_SCENE, **close_up(ctx))
    on_sphere = erode(ball(points, SPHERE_CENTRE, SPHERE_RADIUS))
    front = (LIGHT, FRONT_INTENSITY)
    v = ctx.measured(lambda: clamp.numbers(points, on_sphere, SPHERE_CENTRE, SPHERE_RADIUS, front),
                     dry={"clamped": np.zeros(0), "raw": np.zeros(0), "lit side pixels": 0.0, "lit side kept": 0.0,
                          "negative share": 0.0, "false peak": 1.0, "clamped at 180": 0.0, "odd at 180": -1.0})
    png = ctx.path("clamp.png")
    ctx.measured(lambda: clamp.build_figure(png, on_sphere, v), dry=None)
    s.figures.append(figures.plot_figure(
        ctx, "clamp", "Why max(·, 0): two lights on the middle sphere, one of them behind it", png,
        alt="Left, the middle sphere's diffuse term from two lights with the clamp: lit where either light "
            "reaches. Middle, the same sum without the clamp: the side facing the front light is darker and part "
            "of the sphere is below zero, in blue. Right, the specular lobe cos^n α with and without the clamp.",
        caption=clamp.caption(v)))
    s.claims += clamp.claims(v)
    # the renderer clamps the same way: local's diffuse AOV (the scene's light only) against k_d I max(L·N, 0)/d²
    lit = ctx.measured(lambda: _renderer_ratio(r, points, on_sphere, front), dry={"ratio": K_D_RED, "spread": 0.0})
    s.values["clamp"] = {k: v[k] for k in ("lit side kept", "negative share", "false peak")} | lit
    s.claims.append(claim(
        "The left picture's term is the renderer's: local's diffuse image of the scene's light divided by the "
        f"computed I max(L·N, 0)/d² is k_d = {K_D_RED} on the lit sphere.",
        "median of diffuse AOV (red) / computed term on the sphere's pixels above 10 % of its peak within 1 % of "
        "k_d; interquartile spread < 6 % (a pixel's samples spread over its footprint, the positions are one "
        "sample)", {"ratio": lit["ratio"], "spread": lit["spread"], "k_d": K_D_RED},
        lambda x: abs(x["ratio"] / x["k_d"] - 1) < 0.01 and x["spread"] < 0.06))


def _renderer_ratio(r, points, on_sphere, front) -> dict:
    normals = (points - np.asarray(SPHERE_CENTRE)) / SPHERE_RADIUS
    computed = clamp.diffuse_sum(points[on_sphere], normals[on_sphere], [front])
    rendered = r.aovs["diffuse.R"][on_sphere]
    keep = computed > 0.1 * computed.max()
    ratio = rendered[keep] / computed[keep]
    median = float(np.median(ratio))
    low, high = np.percentile(ratio, [25, 75])
    return {"ratio": median, "spread": float((high - low) / median)}


def highlight_width(specular: np.ndarray) -> float:
    """The specular term's widest row of pixels above half its peak (luminance): how wide the highlight is drawn."""
    y = metrics.luminance(specular)
    if not y.max() > 0:
        return 0.0
    return float((y > 0.5 * y.max()).sum(axis=1).max())


def _terms(ctx, s):
    """The term strip from local's AOVs, with the lecture's own (classic, unnormalized) formula, on a close-up.
    Returns the render."""
    r = terms_render(ctx)
    ambient, diffuse, specular = AMBIENT * _aov(r, "ambient"), _aov(r, "diffuse"), _aov(r, "specular")
    total = ambient + diffuse + specular
    ev = unclipped_ev(r.image)
    width = ctx.measured(lambda: highlight_width(specular), dry=0.0)
    s.figures.append(Figure("terms", f"The middle sphere (n = {SPHERE_N:g}, k_s = {MIDDLE_KS}): ambient | diffuse | "
                                     f"specular | sum (local's AOVs; the lecture's classic formula, {ev:+g} EV: no "
                                     f"pixel clips)", [
        Panel(ctx.image("term-ambient", ambient, ev), f"ambient k_a I_a (I_a = {AMBIENT})"),
        Panel(ctx.image("term-diffuse", diffuse, ev), "diffuse I_d k_d max(L·N, 0)"),
        Panel(ctx.image("term-specular", specular, ev), "specular I_s k_s max(R·E, 0)^n"),
        Panel(ctx.image("term-sum", r.image, ev), "sum = the rendered image", f"{r.spp} spp · {r.seconds:.2f} s")],
        exposure=ev, caption=f"phong-spheres with the camera closed in on its middle sphere (fov {CLOSE_UP_FOV:g}°, "
                             f"the scene's own light), rendered with material={CLASSIC}: the lecture's formula as "
                             f"written, k_d max(L·N, 0) + k_s max(R·E, 0)^n with no 1/π and no (n+2)/2π. The "
                             f"specular term's highlight is {width:.0f} px wide (above half its peak)."))
    error = ctx.measured(lambda: float(np.abs(total - r.image).max()), dry=0.0)
    s.values["terms"] = {"highlight px": width, "max difference": error, "size": list(r.image.shape[:2])}
    s.claims.append(claim("The three terms add up to the rendered image.",
                          "max |ambient + diffuse + specular − image| < 1e-4 × max(image) + 1e-6",
                          {"max difference": error, "max image": float(r.image.max())},
                          lambda v: v["max difference"] <= 1e-4 * v["max image"] + 1e-6))
    s.claims.append(claim(f"The highlight is drawn {width:.0f} pixels wide: it can be read from the back of the room.",
                          "widest row of the specular term above half its peak ≥ 10 px",
                          {"highlight px": width}, lambda v: v["highlight px"] >= 10))
    return r


def _highlight_pixels(render) -> float:
    """Pixels whose specular term exceeds 10 % of its maximum."""
    y = metrics.luminance(_aov(render, "specular"))
    return float((y > 0.1 * y.max()).sum()) if y.max() > 0 else 0.0


def _grid(ctx, s) -> tuple[float, list]:
    """n across, k_s down; and Phong against Blinn-Phong on the same grid: the lecture's classic formula,
    whose highlight peaks at k_s I_s whatever n, so that the k_s rows differ and n only sharpens.
    Returns (the EV written at, each sphere's clipped share)."""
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
    bright_p, bright_b = _highlight_pixels(phong), _highlight_pixels(blinn)
    s.claims.append(claim("At the same exponent, Blinn-Phong's highlights cover more pixels than Phong's.",
                          "pixels whose specular term exceeds 10 % of its maximum: Blinn > Phong",
                          {"Phong pixels": bright_p, "Blinn pixels": bright_b}, lambda v: v["Blinn pixels"] > v["Phong pixels"]))
    return grid_ev, clipped


def _classic(ctx, s) -> tuple[float, float, float]:
    """Classic against normalized: a white-ish diffuse plane under a point light.
    Returns (classic / normalized, the EV written at, the clipped share at it)."""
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
    return ratio, ev, plane_clipped


def _ambient(ctx, s, scene: str):
    """The ambient term: off, on, fitted to the path-traced reference.
    Returns (the reference, the fitted I_a, the errors without and with it)."""
    reference, _ = ctx.reference(scene)
    off = ctx.render(scene, "local:aovs=ambient")
    on = ctx.render(scene, "local:ambient=0.2")
    free = ctx.render(scene, "local:shadows=false")
    fitted = ctx.measured(lambda: analysis.fit_ambient(reference.image, off.image, _aov(off, "ambient")),
                          dry={"ambient": 0.0, "image": off.image})
    fitted_render = Render(fitted["image"], {}, off.seconds, off.spp, off.seed, {})
    fit = _fit_numbers(ctx, reference.image, off.image, fitted["image"])      # ctx.metric: 0 on the dry pass
    s.figures.append(Figure("ambient", f"{scene}: ambient off | on (I_a = 0.2) | fitted | path", [
        panel(ctx, "ambient-off", off, "local, no ambient"),
        panel(ctx, "ambient-on", on, "local, I_a = 0.2"),
        panel(ctx, "ambient-fitted", fitted_render, f"local, I_a = {fitted['ambient']:.3g} fitted to path"),
        panel(ctx, "ambient-path", reference, label("path"))],
        caption="The fitted I_a is the least-squares best single ambient radiance for local's own image against "
                "the path-traced reference of this scene (the same render shown on the right). " +
                ambient_fit_words(fit)))
    shadows = shadow_mask(off.image, free.image, 0.9)
    s.claims.append(claim(
        "Without the ambient term the shadows are black; with it they take the colour k_a I_a.",
        "mean luminance in the shadows: off < 1e-4, on > 1e-3",
        {"off": float(metrics.luminance(off.image)[shadows].mean()) if shadows.any() else 0.0,
         "on": float(metrics.luminance(on.image)[shadows].mean()) if shadows.any() else 0.0,
         "shadow pixels": float(shadows.sum())},
        lambda v: v["shadow pixels"] > 0 and v["off"] < 1e-4 and v["on"] > 1e-3))
    return reference, fitted["ambient"], fit
