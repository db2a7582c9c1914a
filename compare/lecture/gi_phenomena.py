"""Section 9. Global illumination phenomena: colour bleeding, indirect light, caustics, energy conservation."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter

import mitsuba_scenes

from .. import metrics
from ..engine import methods as methods_mod
from ..image import display
from ..image.io import PNG_LEVELS, png_levels, write_png
from . import figures, furnace_chart
from .claims import claim, fmt
from .common import command, erode, label, lum, panel, plane, rgb, shadow_mask
from .context import exposure_for
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["ALBEDOS", "build", "caustic_speckles", "FURNACE_SIDE", "grain", "photo_sentence", "white_of_encoded",
           "white_share"]

ALBEDOS = (0.3, 0.5, 0.75, 0.9)
FURNACE_SCENE = "furnace"     # the furnace series, and the scene of the FLIP-after-display rows
# the brightest room, twice the spp: its light bounces longest, and at 16 spp it is still grainy (+8.6 CPU s)
ROOM_SPP = {0.9: 2}
FURNACE_SIDE = 96      # pixels on the furnace renders' long side: their means are the figure (16× cheaper than 384)


def build(ctx) -> Section:
    s = Section("global-illumination", 9, "Global illumination: colour bleeding, indirect light, caustics, energy", [
        "Light that leaves one surface lights the others: a red wall tints the white floor beside it (colour "
        "bleeding), a lit ceiling lights a whole room (indirect light), glass focuses light into a bright spot "
        "(a caustic). Local illumination shows none of these.",
        "Energy is conserved: in a closed glowing box of albedo ρ each bounce adds ρ times the previous one, "
        "and the total converges to L_e/(1−ρ)."])
    s.formulas = [("bounce series", svg(r"L = L_e\,(1 + \rho + \rho^2 + \dots) = \frac{L_e}{1-\rho}")),
                  ("what local misses", svg(r"L_{\mathrm{indirect}} = L_{\mathrm{global}} - L_{\mathrm{local}}"))]

    _bleeding(ctx, s)
    _indirect(ctx, s)
    _caustic(ctx, s)
    fp, fl = _furnace(ctx, s)
    _photographs(ctx, s, fp, fl)
    s.commands = [command("compare cornell-box"), command("compare indirect-room --set wall_albedo=0.9"),
                  command("compare caustic --methods local,ptracer"),
                  command("compare furnace --methods local,depth:2,depth:3,path")]
    return s


def _bleeding(ctx, s) -> None:
    """Colour bleeding on the Cornell box: the floor next to the red wall, and path − local in colour."""
    scene = "cornell-box"
    reference, _ = ctx.reference(scene)
    local = ctx.render(scene, "local")
    p, n = ctx.positions(scene)
    floor = plane(p, n, 1, -1.0, 1.0)
    with np.errstate(invalid="ignore"):
        near_red = floor & (p[:, :, 0] < -0.6)
    lamp = lamp_pixels(reference.image)
    shown_local = np.where(lamp[..., None], reference.image, local.image)   # the lamp drawn grey (0): see below
    signed, limit = figures.signed_colour(shown_local, reference.image)
    y_path, y_local = metrics.luminance(reference.image), metrics.luminance(local.image)
    s.values["lamp_masked"] = {"lamp pixels": float(lamp.mean()),
                               "lamp mean path": float(y_path[lamp].mean()) if lamp.any() else float("nan"),
                               "lamp mean difference": float((y_path - y_local)[lamp].mean()) if lamp.any()
                               else float("nan")}
    lv = s.values["lamp_masked"]
    ev = exposure_for(reference.image, 95.0)
    panels = [panel(ctx, "cb-local", local, label("local"), ev), panel(ctx, "cb-path", reference, label("path"), ev),
              Panel(_encoded(ctx, "cb-missing", signed),
                    "path − local in colour (grey = 0)",
                    f"±{limit:.3g} per channel at full scale; the lamp's own pixels ({100 * lv['lamp pixels']:.1f} "
                    f"%) are drawn grey: both methods show its emission, and they differ there by noise only "
                    f"(mean {fmt(lv['lamp mean difference'])} of {fmt(lv['lamp mean path'])})")]
    if "radiosity" in methods_mod.NAMES:
        panels.insert(2, panel(ctx, "cb-radiosity", ctx.render(scene, "radiosity"), "radiosity", ev))
    s.figures.append(Figure("bleeding", f"Colour bleeding on {scene}", panels, exposure=ev))
    lr, pr = rgb(local.image, near_red), rgb(reference.image, near_red)
    s.claims.append(claim(
        "The floor next to the red wall turns red under the path tracer: its red-to-green ratio rises above local's.",
        "R/G on the floor near the red wall: path > 1.15 × local",
        {"local R/G": lr[0] / lr[1], "path R/G": pr[0] / pr[1]}, lambda v: v["path R/G"] > 1.15 * v["local R/G"]))


def _indirect(ctx, s) -> None:
    """Indirect light: the room lit by its ceiling, and a slider over the wall albedo."""
    room = "indirect-room"
    rl = ctx.render(room, "local")
    rp, _ = ctx.reference(room)
    p, n = ctx.positions(room)
    room_floor = plane(p, n, 1, 0.0, 1.0)
    s.claims.append(claim(
        "Under local illumination the floor of the room lit by its ceiling is almost black; the path tracer lights it.",
        "floor luminance under local < 5 % of path's", {"local": lum(rl.image, room_floor), "path": lum(rp.image, room_floor)},
        lambda v: v["local"] < 0.05 * v["path"]))
    local_srcs, global_srcs, renders = [], [], {}
    spp = max(1, ctx.quality.ref_spp // 8)
    for a in ALBEDOS:
        local_srcs.append(ctx.image(f"room-local-{a}", ctx.render(room, "local", wall_albedo=a).image))
        renders[a] = ctx.render(room, "ptracer", spp * ROOM_SPP.get(a, 1), wall_albedo=a)
        global_srcs.append(ctx.image(f"room-ptracer-{a}", renders[a].image))
    default = mitsuba_scenes.describe(room)["parameters"]
    albedo = next(float(p["default"]) for p in default if p["name"] == "wall_albedo")
    v = {"relMSE": ctx.metric("relmse", rp.image, renders[albedo].image) if albedo in renders else float("nan"),
         "light tracing mean": float(renders[albedo].image.mean()) if albedo in renders else float("nan"),
         "reference mean": float(rp.image.mean()), "reference spp": float(rp.spp)}
    floor = erode(room_floor, 1)
    v["grain light tracing"] = grain(renders[albedo].image, floor) if albedo in renders else float("nan")
    v["grain reference"] = grain(rp.image, floor)
    text = (f"The global row is light tracing (Mitsuba's ptracer): in this diffuse room every vertex of a light "
            f"path connects to the camera, so few samples ({spp} spp) already find the right light, but not a "
            f"smooth picture. At albedo {albedo:g} its mean is {fmt(v['light tracing mean'])} against the "
            f"path-traced reference's {fmt(v['reference mean'])} ({rp.spp} spp, relMSE {fmt(v['relMSE'])}); its "
            f"grain on the floor (each pixel's deviation from its 3 × 3 neighbours' mean, over the floor's mean) is "
            f"{100 * v['grain light tracing']:.0f} % against the reference's {100 * v['grain reference']:.0f} %.")
    c = claim(
        text, "at the scene's default albedo: light tracing's mean within 3 % of the path-traced reference's, "
        "relMSE < 0.15, and its floor grain above the reference's", v,
        lambda x: abs(x["light tracing mean"] / max(x["reference mean"], 1e-12) - 1) < 0.03
        and x["relMSE"] < 0.15 and x["grain light tracing"] > x["grain reference"],
        otherwise=f"The global row is light tracing (Mitsuba's ptracer) at {spp} spp, still grainy at this quality: "
                  f"relMSE {fmt(v['relMSE'])} against the path-traced reference (means "
                  f"{fmt(v['light tracing mean'])} and {fmt(v['reference mean'])}; floor grain "
                  f"{100 * v['grain light tracing']:.0f} % against {100 * v['grain reference']:.0f} %).")
    s.claims.append(c)
    s.figures.append(Figure("albedo", f"{room}: drag the wall albedo", compare=False, slider={
        "name": "wall albedo", "values": [str(a) for a in ALBEDOS],
        "rows": [{"label": "local", "srcs": local_srcs},
                 {"label": f"global: light tracing (ptracer), {spp} spp"
                           + "".join(f" ({spp * k} at {a:g})" for a, k in ROOM_SPP.items()), "srcs": global_srcs}]},
        caption=c.sentence))


def _caustic(ctx, s) -> None:
    """Caustic: a small light behind a glass ball focuses a spot into the ball's shadow."""
    cs = "caustic"
    spot = ctx.positions(cs)
    p, n = spot
    cl, cfree = ctx.render(cs, "local"), ctx.render(cs, "local:shadows=false")
    cpath = ctx.render(cs, "path", ctx.quality.ref_spp)
    clight = ctx.render(cs, "ptracer", ctx.quality.ref_spp)
    cpoint = ctx.render(cs, "path", ctx.quality.ref_spp, light="point")
    cpoint_light = ctx.render(cs, "ptracer", ctx.quality.ref_spp, light="point")
    with np.errstate(invalid="ignore"):
        cfloor = erode(plane(p, n, 1, 0.0, 1.0), 1)
        # rays through the ball's centre pass straight: the spot is centred where the light-centre line meets the floor
        focus = cfloor & (np.hypot(p[:, :, 0], p[:, :, 2] - 1.0) < 0.15)
        ring = cfloor & shadow_mask(cl.image, cfree.image, 0.9) & ~(np.hypot(p[:, :, 0], p[:, :, 2] - 1.0) < 0.35)
    ev = exposure_for(clight.image, 99.0)
    sv = caustic_speckles(cpath.image, clight.image, focus)
    speckles = (f"in the spot its mean ({fmt(sv['path spot'])}) is about light tracing's ({fmt(sv['ptracer spot'])}), "
                f"but its median pixel there is {100 * sv['path median/mean']:.1f} % of that mean (light tracing's: "
                f"{100 * sv['ptracer median/mean']:.0f} %): most pixels are black and a few very bright, so the "
                "caustic is there on average, as scattered speckles, and needs many more samples to fill in.")
    found = claim(
        speckles[0].upper() + speckles[1:], "area light, in the spot: path's mean within a factor 2 of ptracer's; "
        "path's median pixel < 10 % of its mean, ptracer's > 50 %", sv,
        lambda v: 0.5 < v["path spot"] / max(v["ptracer spot"], 1e-12) < 2 and v["path median/mean"] < 0.1
        and v["ptracer median/mean"] > 0.5,
        otherwise=f"At this quality the path tracer barely finds the caustic of the area light (in the spot: mean "
                  f"{fmt(sv['path spot'])} against light tracing's {fmt(sv['ptracer spot'])}).")
    s.figures.append(Figure("caustic", f"{cs}: local | path | light tracing (area light), path and light tracing (point light)", [
        panel(ctx, "caustic-local", cl, label("local"), ev), panel(ctx, "caustic-path", cpath, label("path"), ev),
        panel(ctx, "caustic-ptracer", clight, label("ptracer"), ev),
        panel(ctx, "caustic-path-point", cpoint, "path, point light", ev),
        panel(ctx, "caustic-ptracer-point", cpoint_light, "ptracer, point light", ev)], exposure=ev,
        caption="From a point light the path tracer can never find the caustic: a path from the eye that reaches the "
                "floor must pass the glass and then hit the light's single point, which has probability zero. "
                "From a small area light it finds it only by chance. " + found.sentence + " Light tracing starts "
                "at the light and finds it either way."))
    s.claims.append(found)
    s.claims.append(claim(
        "Ray casting shows only the ball's shadow where the caustic is.",
        "local in the spot < 5 % of light tracing's", {"local": lum(cl.image, focus), "ptracer": lum(clight.image, focus)},
        lambda v: v["local"] < 0.05 * v["ptracer"]))
    s.claims.append(claim(
        "Light tracing shows the caustic: a spot in the shadow brighter than the shadow around it.",
        "ptracer: spot > 2 × the rest of the shadow", {"spot": lum(clight.image, focus), "shadow": lum(clight.image, ring)},
        lambda v: v["spot"] > 2 * v["shadow"]))
    s.claims.append(claim(
        "With a point light the path tracer finds no caustic at all, while light tracing does.",
        "spot, point light: path < 10 % of ptracer",
        {"path": lum(cpoint.image, focus), "ptracer": lum(cpoint_light.image, focus)},
        lambda v: v["path"] < 0.1 * v["ptracer"]))


def caustic_speckles(path_image, light_image, spot) -> dict:
    """The path tracer's caustic (area light) against light tracing's, in the spot: each one's mean, and its
    median pixel over its mean (a smooth caustic: near 1; scattered speckles on black: near 0)."""
    out = {}
    for name, image in (("path", path_image), ("ptracer", light_image)):
        y = metrics.luminance(image)[spot]
        mean = float(y.mean()) if y.size else 0.0
        out[f"{name} spot"] = mean
        out[f"{name} median/mean"] = float(np.median(y) / mean) if mean > 0 else 0.0
    return out


def _furnace(ctx, s):
    """Energy conservation: the furnace, bounce by bounce against L_e(1 − ρ^k)/(1 − ρ).
    Returns its (path, local) renders."""
    furnace = FURNACE_SCENE
    rho, le = 0.5, 1.0
    # every image of the furnace is one grey and only its mean is shown: a small image measures it as well
    side = min(FURNACE_SIDE, ctx.quality.long_side)
    fl = ctx.render(furnace, "local", long_side=side)
    depth = [ctx.render(furnace, f"depth:{k}", ctx.quality.ladder_spp, long_side=side) for k in (1, 2, 3, 4)]
    fp = ctx.render(furnace, "path", ctx.quality.ref_spp // 2, long_side=side)
    def mean(r):
        return float(r.image.mean())
    depth_means = [mean(r) for r in depth]
    v = furnace_chart.series_numbers(depth_means, mean(fp), le, rho)
    png = ctx.path("furnace-series.png")
    ctx.measured(lambda: furnace_chart.draw(png, depth_means, mean(fl), mean(fp), le, rho))
    s.values["furnace"] = v
    added = ", ".join(f"{a:.3f}" for a in v["added"])
    s.figures.append(figures.plot_figure(
        ctx, "furnace", f"The furnace (ρ = {rho}, L_e = {le}): the light after each bounce", png,
        alt="Bars of the mean radiance of the furnace's image: local, max_depth 1 to 4, path; marks at the "
            "series L_e(1 − ρ^k)/(1 − ρ) and a dashed line at its limit L_e/(1 − ρ).",
        caption="Every image of the furnace is one flat grey (every point sees the same glowing walls), so its "
                "means are drawn instead. " + _furnace_sentence(v, added)))
    s.claims.append(claim(
        _furnace_sentence(v, added),
        "each bar max_depth k within 2 % of L_e(1 − ρ^k)/(1 − ρ); each bounce's added light over the one "
        "before within 0.05 of ρ",
        {"largest bar error": v["largest bar error"], **{f"ratio {i + 2}/{i + 1}": r for i, r in enumerate(v["ratios"])}},
        lambda x: x["largest bar error"] < 0.02 and all(abs(r - rho) < 0.05 for k, r in x.items() if k.startswith("ratio"))))
    s.claims.append(claim(
        f"Local illumination shows L_e plus one bounce of direct light, L_e(1+ρ) = {le * (1 + rho):g}, not L_e alone.",
        "local mean = L_e(1+ρ) within 2 %", {"local": mean(fl), "L_e(1+ρ)": le * (1 + rho)},
        lambda v: abs(v["local"] - v["L_e(1+ρ)"]) < 0.02 * v["L_e(1+ρ)"]))
    s.claims.append(claim(
        f"The path tracer converges to L_e/(1−ρ) = {le / (1 - rho):g}: energy is conserved.",
        "path mean = L_e/(1−ρ) within 2 %", {"path": mean(fp), "L_e/(1−ρ)": le / (1 - rho)},
        lambda v: abs(v["path"] - v["L_e/(1−ρ)"]) < 0.02 * v["L_e/(1−ρ)"]))
    s.numbers = [(f"furnace, max_depth {k}", fmt(mean(r), 4), f"L_e(1−ρ^{k})/(1−ρ) = {le * (1 - rho ** k) / (1 - rho):.4g}")
                 for k, r in zip((1, 2, 3, 4), depth)] + [("furnace, local", fmt(mean(fl), 4), ""),
                                                            ("furnace, path", fmt(mean(fp), 4), "")]
    return fp, fl


def _furnace_sentence(v: dict, added: str) -> str:
    return (f"Each bounce adds about ρ times the light of the one before (added: {added}), and the bars "
            f"follow the series L_e(1 − ρ^k)/(1 − ρ) within {100 * v['largest bar error']:.1f} %; the path "
            f"tracer's {v['path']:.3f} is the limit L_e/(1 − ρ) = {v['limit']:g}.")


def _encoded(ctx, stem, display):
    """Write an already display-encoded array (values in [0, 1]) as PNG."""
    path = ctx.folder() / f"{stem}.png"
    ctx.measured(lambda: write_png(path, display, encoded=True))
    return path.relative_to(ctx.out).as_posix()


TONE_SCENE = "cornell-box"      # a lamp seen directly beside dim walls: radiances over a few decades
PHOTO_EXPOSURES, PHOTO_CURVES = (0.0, 2.0, 4.0), ("clip", "aces")   # the box is dark but for its lamp


def photo_sentence(white: dict, median: dict) -> str:
    """What the photographs show, from ``white`` = {(tone curve, EV): share of white pixels} and ``median`` =
    {EV: the median display value under the plain clip}."""
    low, mid, top = PHOTO_EXPOSURES
    return (f"Under a plain clip the median pixel shows at {median[low]:.2f}, {median[mid]:.2f} and "
            f"{median[top]:.2f} of white at {low:+g}, {mid:+g} and {top:+g} EV; at {top:+g} EV the clip turns "
            f"{100 * white[('clip', top)]:.1f} % of the pixels white (at {low:+g} EV: "
            f"{100 * white[('clip', low)]:.1f} %), ACES {100 * white[('aces', top)]:.1f} %: it rolls the highlights "
            "off instead of cutting them.")


def _srgb_step(s) -> None:
    """The last step of the camera response: the display's sRGB encoding ("gamma"), with the levels it gives."""
    levels = lambda x, linear=False: int(png_levels(np.float32(x) if linear else display.encode(
        np.full((1, 1, 3), x, np.float32), display.Display(0.0, "clip"))[0, 0, 0]))
    values = {"mid grey, sRGB": levels(0.18), "mid grey, linear": levels(0.18, True),
              "x = 0.1, sRGB": levels(0.1), "x = 0.1, linear": levels(0.1, True)}
    s.formulas.append(("sRGB encoding (the display's gamma)",
                       svg(r"V = 12.92\,x \;(x \leq 0.0031308),\quad V = 1.055\,x^{1/2.4} - 0.055")))
    s.claims.append(claim(
        "After the tone curve comes the last step of the camera response, the display's sRGB encoding (what "
        "'gamma' means here): it spends the 256 levels of a PNG where the eye tells them apart. Mid grey "
        f"(radiance 0.18 of white) is stored as level {values['mid grey, sRGB']}, not the "
        f"{values['mid grey, linear']} a linear file would give it, and the darkest tenth of the range (x ≤ 0.1) "
        f"gets {values['x = 0.1, sRGB'] + 1} levels instead of {values['x = 0.1, linear'] + 1}.",
        "sRGB gives the dark end more levels than a linear encoding", values,
        lambda v: v["mid grey, sRGB"] > v["mid grey, linear"] and v["x = 0.1, sRGB"] > v["x = 0.1, linear"]))


def _tone_curves(ctx, s) -> None:
    """The tone curves drawn as curves (radiance → display value), then applied to one scene whose
    radiances span decades, with the share of pixels each curve shows as white."""
    reference, _ = ctx.reference(TONE_SCENE)
    y = metrics.luminance(reference.image)
    marks = ctx.measured(lambda: [(max(float(np.percentile(y, q)), 1e-2), f"{q}th pct") for q in (50, 99, 99.9)],
                         dry=[])
    png = ctx.path("tone-curves.png")
    ctx.measured(lambda: figures.tone_curves(png, display.CURVES, marks))
    white = {}
    panels = []
    for name in display.TONEMAPS:
        encoded = ctx.measured(lambda: display.encode(reference.image, display.Display(0.0, name)),
                               dry=reference.image)
        white[name] = ctx.measured(lambda: white_of_encoded(encoded), dry=0.0)
        panels.append(Panel(_encoded(ctx, f"tone-{name}", encoded),
                            f"{name}, 0 EV", f"{100 * white[name]:.1f} % of the pixels white"))
    s.figures.append(figures.plot_figure(
        ctx, "tone-curves", "Tone curves: radiance in, display value out", png,
        caption="Dotted: the median, 99th and 99.9th percentile of the luminance of the scene "
                "below. Clip keeps radiance up to 1 and cuts the rest; Reinhard x/(1+x) never "
                "reaches white; ACES and filmic roll the highlights off in an S-curve."))
    s.figures.append(Figure("tone-applied", f"{TONE_SCENE} (path-traced, {reference.spp} spp) under each curve",
                            panels, compare=True))
    s.values["tone_white"] = white
    s.claims.append(claim(
        f"The plain clip turns the most pixels white ({100 * white['clip']:.1f} %: the lamp and its rim); filmic "
        f"{100 * white['filmic']:.1f} %, ACES {100 * white['aces']:.1f} %, Reinhard {100 * white['reinhard']:.1f} %: "
        "the others compress the highlights instead of cutting them.",
        "share of pixels at 255 of 255 in every channel of the written PNG: clip > each other curve",
        white, lambda v: all(v["clip"] > v[k] for k in ("reinhard", "aces", "filmic"))))


def _photographs(ctx, s, path_render, local_render) -> None:
    """Camera response: one HDR image of a scene with a range of radiances (the Cornell box, the reference
    the tone curves use) under three exposures and two tone curves, each with its share of white pixels;
    then how the display changes the perceived gap on the furnace (FLIP-LDR after each curve against HDR-FLIP)."""
    if not hasattr(display, "photographs"):
        return
    reference, _ = ctx.reference(TONE_SCENE)
    shots = display.photographs(reference.image, exposures=PHOTO_EXPOSURES, tonemaps=PHOTO_CURVES)
    white = {(shot["tonemap"], shot["exposure"]): ctx.measured(
        lambda: white_share(reference.image, shot["exposure"], shot["tonemap"]), dry=0.0) for shot in shots}
    median = {e: ctx.measured(lambda: float(np.median(display.encode(reference.image, display.Display(e, "clip")))),
                              dry=0.0) for e in PHOTO_EXPOSURES}
    s.values["photo_white"] = {f"{c} {e:+g} EV": w for (c, e), w in white.items()}
    s.values["photo_median"] = {f"clip {e:+g} EV": m for e, m in median.items()}
    text = photo_sentence(white, median)
    low, mid, top = PHOTO_EXPOSURES
    s.figures.append(Figure("photographs", f"The same radiance, {len(shots)} photographs: three exposures × two tone "
                            f"curves ({TONE_SCENE}, path-traced)",
                            [Panel(_encoded(ctx, f"photo-{i}", shot["image"]), shot["label"],
                                   f"{100 * white[(shot['tonemap'], shot['exposure'])]:.1f} % of the pixels white")
                             for i, shot in enumerate(shots)], compare=True,
                            caption="The radiance (EXR) never changes; exposure and the tone curve only change "
                                    "what is shown. " + text))
    s.claims.append(claim(
        text, "clip: median display value rises with the exposure, white share at the largest EV > 5 × at the "
        "smallest; ACES's white share at the largest EV < half the clip's",
        {**s.values["photo_white"], **{f"median {k}": m for k, m in s.values["photo_median"].items()}},
        lambda v: v[f"median clip {low:+g} EV"] < v[f"median clip {mid:+g} EV"] < v[f"median clip {top:+g} EV"]
        and v[f"clip {top:+g} EV"] > 5 * v[f"clip {low:+g} EV"] and v[f"aces {top:+g} EV"] < 0.5 * v[f"clip {top:+g} EV"]))
    _tone_curves(ctx, s)
    _srgb_step(s)
    rows = ctx.measured(lambda: metrics.flip_after_display(path_render.image, local_render.image), dry=[])
    s.numbers += [(f"FLIP local vs path after {r['display']} ({FURNACE_SCENE})",
                   fmt(r.get("flip_ldr", r.get("flip_hdr", float("nan")))), flip_detail(r, path_render, local_render))
                  for r in rows]


def grain(image, mask) -> float:
    """The picture's grain on ``mask``: the standard deviation of each pixel's luminance about the mean of its
    3 × 3 neighbourhood, over the mask's mean luminance (a smooth shading gradient contributes almost nothing)."""
    y = metrics.luminance(np.asarray(image, dtype=np.float64))
    if not np.any(mask) or y.shape != np.shape(mask):
        return float("nan")                    # the dry pass: no pixels to measure
    local = uniform_filter(y, size=3, mode="nearest")        # the 3 × 3 mean, the image's edge repeated
    return float(np.std((y - local)[mask]) / max(float(y[mask].mean()), 1e-12))


def lamp_pixels(image) -> np.ndarray:
    """The pixels that see the lamp itself: luminance above half the image's brightest 0.1 % (the lamp is
    decades brighter than any wall)."""
    y = metrics.luminance(np.asarray(image, dtype=np.float64))
    return y > 0.5 * float(np.percentile(y, 99.9))


def white_of_encoded(encoded) -> float:
    """The page's one definition of a white pixel: every channel at the PNG's maximum (255 of 255) after the
    8-bit rounding :func:`~compare.image.io.write_png` applies to the display-encoded values."""
    levels = png_levels(np.clip(np.asarray(encoded, dtype=np.float32), 0, 1))
    return float(np.all(levels == PNG_LEVELS, axis=2).mean())


def white_share(image, exposure: float, tonemap: str) -> float:
    """The share of pixels whose every channel is white (255 of 255) when ``image`` is shown at ``exposure``
    EV with ``tonemap`` (:func:`white_of_encoded`)."""
    return white_of_encoded(display.encode(image, display.Display(exposure, tonemap)))


def flip_detail(row: dict, path_render, local_render) -> str:
    """What a FLIP-after-display number means: the displayed pictures' white shares (a 0 between two all-white
    pictures is the display hiding the gap, not the two images agreeing)."""
    if "flip_ldr" not in row:
        return "HDR-FLIP of the radiance: every exposure tried, no display chosen"
    white = {m: white_share(r.image, row["exposure"], row["tonemap"]) for m, r in
             (("path", path_render), ("local", local_render))}
    text = f"white pixels shown: path {100 * white['path']:.0f} %, local {100 * white['local']:.0f} %"
    if min(white.values()) > 0.99:
        text += ": both pictures are white, so FLIP sees no difference the radiance has"
    return text
