"""Section 4. Surface reflectance: mirror, diffuse (Lambert), glossy; smooth against rough."""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import median_filter

from .. import metrics
from ..image import display
from ..image.io import png_levels
from .claims import claim, fmt
from .common import ball, clipped_share, command, erode, panel, plane, unclipped_ev
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "EXPONENTS", "speckle_share", "MIRROR_SPP", "FINISH_BALL", "FINISH_LIGHT", "FINISHES", "finish_numbers", "SCENE", "SMOOTH"]

SCENE = "shading-modes"
SMOOTH = ((1.2, 0.9, 0.0), 0.9)
# the right sphere as Mitsuba's analytic sphere: no facets or stair-stepped shadow in the section on smooth
# against rough (the mesh is §8's subject); the floor a fine grid, as in §8
SCENE_PARAMS = {"smooth": "sphere", "floor": "grid"}
EXPONENTS = (4.0, 16.0, 64.0, 256.0, 1024.0)
# the apple scene's ball, its area light's centre and its camera (mitsuba_scenes.objects.apple), for the row of finishes
FINISHES = ("mirror", "diffuse", "glossy")
MIRROR_SPP = 16           # the mirror's spp, in multiples of the other finishes
FINISH_BALL, FINISH_LIGHT, FINISH_EYE = ((0.0, 0.6, 0.0), 0.6), (1.5, 3.5, 1.5), (0.0, 1.6, 4.0)


def build(ctx) -> Section:
    s = Section("reflectance", 4, "Surface reflectance: mirror, diffuse, glossy; smooth and rough", [
        "A mirror sends light one way; a diffuse (Lambertian) surface spreads it evenly, so its brightness "
        "depends only on the angle to the light, cos θ = max(L·N, 0); a glossy surface does something between.",
        "In the Phong model the exponent n sets how smooth the surface looks: the larger n, the smaller and "
        "sharper the highlight. Mitsuba's rough plastic does the same with its roughness α (small α = smooth)."])
    s.formulas = [("Lambert", svg(r"I_d\,k_d\,\cos\theta = I_d\,k_d \max(L\cdot N, 0)")),
                  ("glossy lobe (Phong)", svg(r"k_s \max(R\cdot E, 0)^n")),
                  ("same width in rough plastic", svg(r"\alpha = \sqrt{2/(n+2)}"))]
    _finishes(ctx, s)
    p, _ = ctx.positions(SCENE, **SCENE_PARAMS)
    smooth = ball(p, *SMOOTH, margin=0.05)
    local_srcs, path_srcs, peaks, widths, images, highlights, renders = [], [], [], [], [], [], []
    for n in EXPONENTS:
        r = ctx.render(SCENE, "local", exponent=n, **SCENE_PARAMS)
        g = ctx.render(SCENE, "path", ctx.quality.ref_spp // 4, material="mitsuba", exponent=n, **SCENE_PARAMS)
        renders.append(r)
        local_srcs.append(ctx.image(f"local-n{int(n)}", r.image))
        path_srcs.append(ctx.image(f"roughplastic-n{int(n)}", g.image))
        y = metrics.luminance(r.image)[smooth] if np.any(smooth) else np.zeros(1)
        peaks.append(float(y.max()))
        images.append(r.image)
        highlights.append(smooth & (metrics.luminance(r.image) > 0.5 * y.max()))
        widths.append(float((y > 0.5 * y.max()).mean()) if y.max() > 0 else 0.0)
    values = [f"n = {int(n)} (α = {math.sqrt(2 / (n + 2)):.3f})" for n in EXPONENTS]
    s.figures.append(Figure("exponent", "Smooth and rough: drag through the exponent n (and roughness α)", compare=False,
                            caption="This section renders the energy-normalized Phong lobe, k_s (n+2)/2π cos^n α "
                                    "(the one the path tracer's rough plastic matches): its peak grows with n. The "
                                    "lecture's classic formula k_s max(R·E, 0)^n, where the peak stays k_s and n only "
                                    "narrows the highlight, is §5's.",
                            slider={"name": "n", "values": values,
                                    "rows": [{"label": "local, Phong with exponent n", "srcs": local_srcs},
                                             {"label": f"path, rough plastic with α, {ctx.quality.ref_spp // 4} spp",
                                              "srcs": path_srcs}]}))
    s.values.update({"peaks": peaks, "half_max_area": widths})
    clipped = [clipped_share(img, 0.0, peak_region) for img, peak_region in zip(images, highlights)]
    s.values["highlight_clipped"] = clipped
    first_clipped = next((int(n) for n, c in zip(EXPONENTS, clipped) if c > 0.03), None)
    dark = _unclipped(ctx, s, renders, highlights, smooth, peaks)
    display = ("none of the highlights clips at 0 EV" if first_clipped is None else
               f"from n = {first_clipped} on the display clips the highlight to white (at n = {int(EXPONENTS[-1])}, "
               f"{100 * clipped[-1]:.0f} % of its pixels), so the slider cannot show its peak; the figure after the "
               f"slider shows n = {int(EXPONENTS[-1])} at {dark['ev']:+.1f} EV, where "
               f"{100 * dark['clipped']:.0f} % of the n = {int(EXPONENTS[-1])} highlight clips")
    s.claims.append(claim(
        f"As n grows the highlight on the smooth sphere gets smaller; in this energy-normalized lobe (the one the "
        f"path tracer's rough plastic matches) its peak radiance also grows, {fmt(peaks[0])} at n = 4 to "
        f"{fmt(peaks[-1])} at n = {int(EXPONENTS[-1])}: {display}.",
        "peak luminance at the largest n > at n = 4, the area above half the peak shrinks, and the sentence "
        "names the first n whose highlight clips more than 3 % (at 0 EV)",
        {"peak n=4": peaks[0], "peak n=1024": peaks[-1], "area n=4": widths[0], "area n=1024": widths[-1],
         "clipped n=4": clipped[0], "clipped n=1024": clipped[-1], "clipped n=1024 below": dark["clipped"]},
        lambda v: v["peak n=1024"] > v["peak n=4"] and v["area n=1024"] < v["area n=4"]
        and v["clipped n=1024 below"] < 0.01))
    s.numbers = [(f"n = {int(n)}", fmt(pk), "peak luminance of the smooth sphere (local)") for n, pk in zip(EXPONENTS, peaks)]
    s.commands = [command("compare apple --methods path --set finish=mirror"),
                  command(f"render {SCENE} --method local --set exponent=256 --set smooth=sphere -o glossy.exr"),
                  command(f"render {SCENE} --method path --set material=mitsuba --set exponent=256 "
                          "--set smooth=sphere -o rough.exr")]
    return s


def _unclipped(ctx, s, renders, highlights, smooth, peaks) -> dict:
    """The smallest and the largest exponent side by side, each at the largest exposure (half stops) at which its
    own highlight does not clip: both peaks visible, the EV step between them the ratio of the peaks. Returns
    the largest exponent's EV and the share of its highlight's pixels clipped there (0 unless the EV is capped)."""
    first, last = int(EXPONENTS[0]), int(EXPONENTS[-1])
    evs = [unclipped_ev(renders[i].image, mask=smooth) for i in (0, -1)]
    shown = [peaks[i] * 2 ** ev for i, ev in zip((0, -1), evs)]          # each peak's share of display white
    s.figures.append(Figure("exponent-unclipped", f"n = {first} at {evs[0]:+.1f} EV | n = {last} at {evs[1]:+.1f} EV: "
                                                  "each peak unclipped, at its own exposure", [
        panel(ctx, f"local-n{first}-dark", renders[0], f"n = {first}, {evs[0]:+.1f} EV", evs[0]),
        panel(ctx, f"local-n{last}-dark", renders[-1], f"n = {last}, {evs[1]:+.1f} EV", evs[1])],   # EVs: the labels
        caption=f"Each panel is written at the largest exposure (in half stops) at which its own highlight does not "
                f"clip, so both can be read: the n = {first} peak ({fmt(peaks[0])}) shows at {100 * shown[0]:.0f} % "
                f"of white at {evs[0]:+.1f} EV, the n = {last} peak ({fmt(peaks[-1])}) at {100 * shown[1]:.0f} % at "
                f"{evs[1]:+.1f} EV. At one exposure the n = {first} highlight would be at "
                f"{100 * peaks[0] * 2 ** evs[1]:.1f} % of white, almost black: the {evs[0] - evs[1]:.1f} EV between "
                f"the panels is the normalized lobe's brighter peak ({fmt(peaks[-1] / max(peaks[0], 1e-12))}×)."))
    s.claims.append(claim(
        f"Both highlights are readable: the n = {first} peak at {100 * shown[0]:.0f} % of white, the n = {last} peak "
        f"at {100 * shown[1]:.0f} %.",
        "each panel's peak (smooth sphere, luminance) between 35 % and 100 % of display white at its own EV "
        "(the half-stop step leaves it above 1/2√2 unless the EV is capped at 0)",
        {f"shown n={first}": shown[0], f"shown n={last}": shown[1], f"EV n={first}": evs[0], f"EV n={last}": evs[1]},
        lambda v: all(0.35 <= v[k] <= 1.0 for k in (f"shown n={first}", f"shown n={last}"))))
    return {"ev": evs[1], "clipped": clipped_share(renders[-1].image, evs[1], highlights[-1])}


def finish_numbers(image: np.ndarray, p: np.ndarray, n: np.ndarray) -> dict:
    """What the row of finishes shows, measured on one render of the apple's ball: its peak luminance,
    the correlation of its luminance with cos θ = N·L (the diffuse law) over the pixels the light faces,
    and the angle between the light and the mirror direction of the view at its brightest pixel."""
    mask = erode(ball(p, *FINISH_BALL), 1)
    y = metrics.luminance(image)
    if not mask.any() or not y[mask].max() > 0:
        return {"peak": 0.0, "cos correlation": 0.0, "highlight angle": 180.0}
    with np.errstate(invalid="ignore"):
        to_light = np.asarray(FINISH_LIGHT, np.float64) - p
        to_light /= np.linalg.norm(to_light, axis=2, keepdims=True)
        to_eye = np.asarray(FINISH_EYE, np.float64) - p
        to_eye /= np.linalg.norm(to_eye, axis=2, keepdims=True)
        cos_theta = np.sum(n * to_light, axis=2)
    lit = mask & (cos_theta > 0.05)
    correlation = float(np.corrcoef(y[lit], cos_theta[lit])[0, 1]) if lit.sum() > 2 else 0.0
    top = np.unravel_index(np.argmax(np.where(mask, y, -np.inf)), y.shape)
    normal, eye = n[top], to_eye[top]
    mirrored = 2.0 * normal * float(normal @ eye) - eye               # R = 2N(N·E) − E: where the view reflects to
    angle = float(np.degrees(np.arccos(np.clip(mirrored @ to_light[top], -1.0, 1.0))))
    return {"peak": float(y[mask].max()), "cos correlation": correlation, "highlight angle": angle}


def speckle_share(image: np.ndarray, mask: np.ndarray, exposure: float = 0.0, step: int = 20) -> float:
    """Share of the pixels of ``mask`` that a viewer sees as speckle: on the 8-bit picture as the page writes it
    (the current display at ``exposure`` EV, the mean of its three channels), more than ``step`` levels brighter
    than the median of their 5 × 5 neighbourhood. 0 for an empty mask."""
    d = display.current()
    shown = display.encode(image, display.Display(d.exposure + exposure, d.tonemap) if exposure else d)
    grey = png_levels(shown).mean(axis=2)
    around = median_filter(grey, size=5, mode="nearest")     # the image's edge repeated beyond it
    hot = grey - around > step
    return float(hot[mask].mean()) if mask.any() else 0.0


def _finishes(ctx, s) -> None:
    """Mirror, diffuse and glossy side by side: the same ball, the same light, path-traced (a mirror shows
    only what other surfaces send it, so ray casting would show it black)."""
    spp = ctx.quality.ref_spp // 4
    # the mirror at 16× the spp: the lamp's light it throws onto the table is a caustic the path tracer finds only
    # by chance. Speckle on the table as displayed (speckle_share) at 384 px: 5.0 % of its pixels at 128 spp,
    # 1.4 % at 256, 0.18 % at 512 (512 costs about 4 CPU seconds more than 128 on the quiet machine)
    renders = {f: ctx.render("apple", "path", MIRROR_SPP * spp if f == "mirror" else spp, finish=f) for f in FINISHES}
    p, n = ctx.positions("apple")
    table = erode(plane(p, n, 1, 0.0, 1.0), 2)
    speckle = ctx.measured(lambda: speckle_share(renders["mirror"].image, table), dry=0.0)
    s.values["mirror_speckle"] = speckle
    v = ctx.measured(lambda: {f: finish_numbers(r.image, p, n) for f, r in renders.items()},
                     dry={f: {"peak": 1.0, "cos correlation": 0.0, "highlight angle": 0.0} for f in FINISHES})
    mirror, diffuse, glossy = v["mirror"], v["diffuse"], v["glossy"]
    s.values["finishes"] = v
    s.figures.append(Figure("finishes", "The same ball, the same lamp: mirror | diffuse | glossy (path tracing)", [
        panel(ctx, f"finish-{f}", r, {"mirror": "mirror (smooth silver)", "diffuse": "diffuse (Lambert, k_d)",
                                      "glossy": "glossy (k_d + k_s 0.4, n = 40)"}[f]) for f, r in renders.items()],
        caption=f"The diffuse ball's brightness follows cos θ to the lamp (correlation {diffuse['cos correlation']:.2f} "
                f"over the pixels it faces); the glossy ball adds a highlight where the view's mirror direction "
                f"points at the lamp ({glossy['highlight angle']:.0f}° off at its brightest pixel), "
                f"{glossy['peak'] / max(diffuse['peak'], 1e-9):.1f}× the diffuse ball's peak; the mirror shows "
                f"the lamp itself ({mirror['peak'] / max(glossy['peak'], 1e-9):.1f}× the glossy peak) and the "
                f"table, and its brightness does not follow cos θ (correlation {mirror['cos correlation']:.2f}). "
                f"The mirror is rendered at {MIRROR_SPP * spp} spp: the lamp's light it throws onto the table "
                f"is a caustic the path tracer finds only by chance, and at fewer samples it speckles the table; "
                f"{100 * speckle:.2f} % of the table's pixels still stand out on the screen (more than 20 of 255 "
                f"levels above the median of their 5 × 5 neighbours)."))
    s.claims.append(claim(
        f"The table under the mirror ball looks smooth at {MIRROR_SPP * spp} spp: {100 * speckle:.2f} % of its "
        "pixels stand out as speckle on the screen.", "share of the table's pixels, on the 8-bit picture as shown, "
        "more than 20 levels above the median of their 5 × 5 neighbourhood, mirror finish: < 0.5 %",
        {"speckle share": speckle}, lambda v: v["speckle share"] < 0.005,
        otherwise=f"At this quality the table under the mirror ball is grainy: {100 * speckle:.2f} % of its pixels "
                  "stand out as speckle on the screen, because the caustic the mirror throws is found only by "
                  "chance."))
    s.claims.append(claim(
        "Diffuse follows the lamp's angle, glossy adds a highlight around the mirror direction, a mirror shows "
        "the lamp itself.",
        "diffuse: correlation of luminance with cos θ > 0.85; glossy: peak > 1.5 × diffuse's, within 20° of the "
        "mirror direction; mirror: peak > 2 × glossy's and correlation with cos θ < 0.5",
        {"diffuse correlation": diffuse["cos correlation"], "mirror correlation": mirror["cos correlation"],
         "diffuse peak": diffuse["peak"], "glossy peak": glossy["peak"], "mirror peak": mirror["peak"],
         "glossy highlight angle": glossy["highlight angle"]},
        lambda x: x["diffuse correlation"] > 0.85 and x["glossy peak"] > 1.5 * x["diffuse peak"]
        and x["glossy highlight angle"] < 20 and x["mirror peak"] > 2 * x["glossy peak"]
        and x["mirror correlation"] < 0.5))
