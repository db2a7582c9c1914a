"""Section 7. Light sources: ambient, directional, point (1/d²), spot (cos^e), area; several at once."""

from __future__ import annotations

import math

import numpy as np

import mitsuba_scenes
from local_shading.errors import InputError

from .. import metrics
from . import diagrams, directional, figures, fog_figure, light_mixing
from .claims import claim, fmt
from .common import command, erode, lum, panel, plane
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["BALL", "build", "HEIGHTS", "TYPES"]

TYPES = ("ambient", "directional", "point", "spot", "cosine_spot", "area")
# what each light=… of light-types is, as the panels name it ("ambient" there is a uniform sky: an
# environment light, seen through shadow rays; the lecture's ambient term is shown on its own)
SHOWN_AS = {"ambient": "uniform sky (environment light)"}
AMBIENT_I_A = 0.3
HEIGHTS = (0.5, 1.0, 2.0, 4.0)
BALL = ((-0.7, 0.6, 0.0), 0.6)


def build(ctx) -> Section:
    s = Section("light-sources", 7, "Light sources", [
        "Ambient light comes equally from everywhere; a directional light (w = 0) from one direction with no "
        "falloff; a point light (w = 1) from one point, falling off as 1/d²; a spotlight adds a cone, cos^e φ "
        "around its axis; an area light is a glowing surface and casts soft shadows.",
        "On a plane the light arriving per unit area also falls with the angle of incidence: cos θ (Lambert). "
        "The plots measure both on a rendered plane."])
    s.formulas = [("point light", svg(r"E = \frac{I\,\cos\theta}{d^2}")),
                  ("spotlight", svg(r"I(\varphi) = I_0 \cos^e\varphi")),
                  ("homogeneous position", svg(r"(x, y, z, w):\; w=0 \;\mathrm{direction},\; w=1 \;\mathrm{point}"))]
    renders = _types(ctx, s)
    _ambient(ctx, s, renders["ambient"])
    p, n = ctx.positions("light-types")
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    _soft_shadows(ctx, s, renders, floor)
    directional.add(ctx, s, floor, BALL)
    _spot_kinds(ctx, s, renders, floor)
    _spot(ctx, s, floor)
    _inverse_square(ctx, s)
    slope, cos_error = _irradiance(ctx, s)
    colour = _multiple(ctx, s)
    _attenuation(ctx, s)
    s.values.update({"slope": slope, "cos_error": cos_error, "floor_rgb": colour.tolist()})
    s.numbers = [("1/d² slope", fmt(slope, 4), "expected −2"), ("cos θ deviation", fmt(cos_error), ""),
                 ("floor lit by all three (RGB)", ", ".join(fmt(c) for c in colour), "local")]
    s.commands = [command("compare light-types --set light=spot"),
                  command("render light-types --method local --set light=cosine_spot --set spot_exponent=128 -o spot.exr"), command("compare light-types --set light=ambient"),
                  command("compare lit-plane --set height=2"), command("compare multiple-lights")]
    return s


def _types(ctx, s) -> dict:
    """One still life under each kind of light, local and path: {type: (local, path)}."""
    local_panels, path_panels = [], []
    renders = {}
    for t in TYPES:
        lo = ctx.render("light-types", "local", light=t)
        gl = ctx.render("light-types", "path", ctx.quality.ref_spp // 2, light=t)
        renders[t] = (lo, gl)
        local_panels.append(panel(ctx, f"local-{t}", lo, f"{SHOWN_AS.get(t, t)}: local"))
        path_panels.append(panel(ctx, f"path-{t}", gl, f"{SHOWN_AS.get(t, t)}: path"))
    s.figures.append(Figure("types", "One still life under each kind of light: local (top) and path (bottom)",
                            local_panels + path_panels,
                            caption="spot is Mitsuba's spotlight (full intensity inside one angle, fading linearly "
                                    "to 0 at a second, its cut-off); cosine_spot is the lecture's I₀ cos^e φ, "
                                    "brightest on its axis and fading smoothly (measured below)."))
    return renders


def _ambient(ctx, s, sky_renders) -> None:
    """The ambient light: the lecture's term is flat; a sky seen through shadow rays is not."""
    p, n = ctx.positions("light-types", light="ambient")
    floor = plane(p, n, 1, 0.0, 1.0)
    with np.errstate(invalid="ignore"):
        d = np.hypot(p[:, :, 0] - BALL[0][0], p[:, :, 2] - BALL[0][2])
    floor = erode(floor, 2)
    lo_sky, gl_sky = sky_renders
    far = floor & (d > 1.6)
    open_floor = lum(lo_sky.image, far)
    near = floor & (metrics.luminance(lo_sky.image) < 0.5 * open_floor)     # where the sky is shadowed
    aov = ctx.render("light-types", f"local:ambient={AMBIENT_I_A},aovs=ambient", light="point")
    ambient_rgb = np.stack([aov.aovs[f"ambient.{c}"] for c in "RGB"], axis=2)
    k_a = metrics.luminance(ambient_rgb)
    s.figures.append(Figure("ambient-vs-sky", "The lecture's ambient term | a sky light, local | a sky light, path", [
        Panel(ctx.image("ambient-term", AMBIENT_I_A * ambient_rgb), f"ambient term k_a I_a alone (I_a = {AMBIENT_I_A})",
              "a constant per surface: no shadow, no direction"),
        panel(ctx, "sky-local", lo_sky, "uniform sky: local (shadow rays)"),
        panel(ctx, "sky-path", gl_sky, "uniform sky: path")],
        caption="The lecture's ambient term is a constant k_a I_a: the floor under the ball is as bright as the open "
                "floor. A sky light is real light from every direction: shadow rays darken the floor next to the "
                "ball, and the path tracer fills part of that shadow with bounced light."))
    s.claims.append(claim(
        "The lecture's ambient term has no shadows: k_a I_a is the same under the ball as in the open.",
        "ambient AOV where the sky is shadowed / on the open floor = 1 within 0.1 %",
        {"under the ball": float(k_a[near].mean()) if near.any() else 0.0,
         "in the open": float(k_a[far].mean()) if far.any() else 0.0},
        lambda v: v["in the open"] > 0 and abs(v["under the ball"] / v["in the open"] - 1) < 1e-3))
    sky = {"local under": lum(lo_sky.image, near), "local open": lum(lo_sky.image, far),
           "path under": lum(gl_sky.image, near), "path open": lum(gl_sky.image, far)}
    share = {k: 100 * sky[f"{k} under"] / sky[f"{k} open"] if sky[f"{k} open"] else float("nan") for k in ("local", "path")}
    s.claims.append(claim(
        f"Light from a uniform sky does cast shadows: next to the ball local (through its shadow rays) darkens the "
        f"floor to {share['local']:.0f} % of the open floor, the path tracer to {share['path']:.0f} % (bounced light "
        f"fills part of the shadow).",
        "floor next to the ball: local < 70 %, path < 95 % of the open floor", sky,
        lambda v: v["local under"] < 0.7 * v["local open"] and v["path under"] < 0.95 * v["path open"]))
    _sky_noise(ctx, s, lo_sky, far)


def open_floor_noise(image: np.ndarray, region: np.ndarray) -> float:
    """Per-pixel std / mean of the luminance over ``region`` (the open floor, whose irradiance from a uniform
    sky is nearly the same everywhere: what varies is the Monte Carlo noise)."""
    y = metrics.luminance(image)[region]
    return float(y.std() / y.mean()) if y.size and y.mean() > 0 else float("nan")


def _sky_noise(ctx, s, lo_sky, far) -> None:
    """Local under a sky light is a Monte Carlo estimate too: its open floor's noise, and at 4× the spp."""
    more = ctx.render("light-types", "local", 4 * lo_sky.spp, light="ambient")
    v = ctx.measured(lambda: {"spp": lo_sky.spp, "noise": open_floor_noise(lo_sky.image, far),
                              "noise at 4× spp": open_floor_noise(more.image, far)},
                     dry={"spp": lo_sky.spp, "noise": 0.2, "noise at 4× spp": 0.1})
    s.values["sky_noise"] = v
    s.claims.append(claim(
        f"The grain of the uniform-sky renders of local is Monte Carlo noise: a sky (or an area light) has no "
        f"single direction, so local's shadow rays sample its directions, one per sample; at {v['spp']} spp the "
        f"open floor's pixels vary by {100 * v['noise']:.0f} % (std / mean), at {4 * v['spp']} spp by "
        f"{100 * v['noise at 4× spp']:.0f} %: {v['noise at 4× spp'] / v['noise']:.2f} of it for 4× the samples, near "
        f"1/√4 = 0.5 (the rest is the floor's own shading).",
        "open floor, std / mean of the luminance: > 5 % at the page's spp, and at 4× the spp 0.5 ± 0.15 of it",
        v, lambda x: x["noise"] > 0.05 and abs(x["noise at 4× spp"] / x["noise"] - 0.5) < 0.15))


def falloff_shares(spot: np.ndarray, point: np.ndarray, floor: np.ndarray) -> dict:
    """A spotlight's falloff read off the floor: spot / point (same position and intensity, so the ratio is
    the falloff at each pixel's angle). Of the floor it lights (ratio > 1 %): the share at full intensity
    (ratio > 0.99) and the share in between (1–99 %)."""
    y_s, y_p = metrics.luminance(spot), metrics.luminance(point)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(floor & (y_p > 1e-4), y_s / y_p, np.nan)
    lit = ratio > 0.01
    n = max(int(lit.sum()), 1)
    return {"full": float((ratio > 0.99).sum()) / n, "between": float((lit & (ratio <= 0.99)).sum()) / n}


def _spot_kinds(ctx, s, renders, floor) -> None:
    """Mitsuba's spot (flat, then a linear edge) against the lecture's cosine_spot (cos^e from the axis)."""
    point = renders["point"][0].image
    spot = mitsuba_scenes.build("light-types", light="spot")["light"]
    e = mitsuba_scenes.build("light-types", light="cosine_spot")["light"]["exponent"]
    v = {k: ctx.measured(lambda k=k: falloff_shares(renders[k][0].image, point, floor), dry={"full": 0.0, "between": 0.0})
         for k in ("spot", "cosine_spot")}
    s.claims.append(claim(
        f"The two spotlights of the row differ in their falloff. Mitsuba's spot is flat inside its beam (beam_width "
        f"{spot['beam_width']:g}°) and falls linearly in angle to 0 at its cut-off ({spot['cutoff_angle']:g}°): on {100 * v['spot']['full']:.0f} % of the floor "
        f"it lights it gives the full intensity (spot / point light ≥ 0.99). The lecture's cosine_spot is I₀ cos^e φ "
        f"(e = {e:g}): full only on its axis ({100 * v['cosine_spot']['full']:.1f} % of its pool), and then smoothly "
        f"less, with no edge.",
        "floor lit (spot / point > 1 %) at ≥ 99 % of the point light: spot > 30 %, cosine_spot < 5 %",
        {"spot full": v["spot"]["full"], "cosine_spot full": v["cosine_spot"]["full"],
         "spot between": v["spot"]["between"], "cosine_spot between": v["cosine_spot"]["between"]},
        lambda w: w["spot full"] > 0.3 and w["cosine_spot full"] < 0.05))


def _soft_shadows(ctx, s, renders, floor) -> None:
    """Soft shadows: the area light's penumbra against the point light's hard edge."""
    penumbra = {}
    for t in ("point", "area"):
        free = ctx.render("light-types", "local:shadows=false", light=t)
        y, y_free = metrics.luminance(renders[t][0].image), metrics.luminance(free.image)
        with np.errstate(invalid="ignore", divide="ignore"):
            visible = np.where(y_free > 0, y / y_free, 1.0)
        penumbra[t] = float((floor & (visible > 0.1) & (visible < 0.9)).sum())
    s.claims.append(claim(
        "An area light casts soft shadows: more floor pixels are partly shadowed (a penumbra) than under the "
        "point light, whose only partial pixels are those its hard edge cuts.",
        "floor pixels with 10–90 % of the light blocked: area > 1.3 × point", penumbra,
        lambda v: v["area"] > 1.3 * v["point"]))


def _spot(ctx, s, floor) -> None:
    """The spotlight's cos^e falloff: a slider over e, and its cone drawn for the same exponents."""
    exponents = (2.0, 8.0, 32.0, 128.0)
    spot_srcs, lit_share = [], []
    for e in exponents:
        r = ctx.render("light-types", "local", light="cosine_spot", spot_exponent=e)
        spot_srcs.append(ctx.image(f"spot-e{int(e)}", r.image))
        y = metrics.luminance(r.image)[floor] if floor.any() else np.zeros(1)
        lit_share.append(float((y > 0.5 * y.max()).mean()) if y.max() > 0 else 0.0)
    s.figures.append(Figure("spot", "The lecture's spotlight I₀ cos^e φ: drag the exponent e", compare=False,
                            slider={"name": "e", "values": [f"e = {int(e)}" for e in exponents],
                                    "rows": [{"label": "local, cosine_spot", "srcs": spot_srcs}]}))
    png = ctx.path("spot-diagram.png")
    half = ctx.measured(lambda: diagrams.spot(png, exponents), dry={e: 0.0 for e in exponents})
    s.figures.append(figures.plot_figure(
        ctx, "spot-diagram", "The spotlight's cone and its cos^e φ falloff, for the exponents above", png,
        alt="Left: a spotlight's cones at half intensity for each exponent e; right: the curves "
            "cos^e φ against the angle φ from the axis.",
        caption="Half intensity at φ½ = arccos(0.5^(1/e)): " +
                ", ".join(f"{h:.1f}° for e = {int(e)}" for e, h in half.items()) +
                " — the same exponents as the renders above."))
    s.values["spot_half_angles"] = {str(int(e)): h for e, h in half.items()}
    s.claims.append(claim(
        "The larger the exponent e, the narrower the spotlight's pool of light on the floor.",
        "share of the floor above half its brightest value: e = 128 < e = 2",
        {"e=2": lit_share[0], "e=128": lit_share[-1]}, lambda v: v["e=128"] < v["e=2"]))


def _inverse_square(ctx, s) -> None:
    """A point light's power through spheres of radius d, drawn at the heights measured next."""
    png = ctx.path("inverse-square.png")
    ctx.measured(lambda: diagrams.inverse_square(png, HEIGHTS), dry={})
    s.figures.append(figures.plot_figure(
        ctx, "inverse-square", "A point light's power through spheres of radius d", png,
        alt="Concentric circles around a point light at the heights of the measurement below, "
            "each labelled with the irradiance 1/d² relative to the first.",
        caption="The same power crosses every sphere around the light, and a sphere's area is "
                "4πd², so the irradiance falls as 1/d². The radii are the light heights of the "
                "measurement below."))


def _irradiance(ctx, s) -> tuple[float, float]:
    """Measured irradiance against 1/d² (light height) and cos θ (across the plane): (slope, cos θ error)."""
    albedo, intensity = 0.5, 10.0
    centre = []
    for h in HEIGHTS:
        r = ctx.render("lit-plane", "local", 4, height=h, light_x=0.0, light_y=0.0)
        y = r.image[:, :, 1]
        centre.append(_centre(y) * math.pi / albedo)   # E = π L / ρ
    r = ctx.render("lit-plane", "local", 4, height=1.0, light_x=0.0, light_y=0.0, extent=2.0)
    xy = mitsuba_scenes.validation.pixel_positions(r.resolution, 2.0)[:, :, 0, :]
    d2 = xy[..., 0] ** 2 + xy[..., 1] ** 2 + 1.0
    theta = np.degrees(np.arccos(1.0 / np.sqrt(d2)))
    ratio = r.image[:, :, 1] * math.pi / albedo * d2 / intensity          # E d² / I = cos θ
    order = np.argsort(theta.ravel())
    e_rel = [c / centre[0] if centre[0] else 0.0 for c in centre]
    png = ctx.path("irradiance.png")
    ctx.measured(lambda: figures.irradiance(png, (np.array(HEIGHTS), np.array(e_rel)),
                                            (theta.ravel()[order][::7], ratio.ravel()[order][::7])))
    slope = ctx.measured(lambda: float(np.polyfit(np.log(HEIGHTS), np.log(np.maximum(centre, 1e-30)), 1)[0]),
                         dry=-2.0)
    cos_error = ctx.measured(lambda: float(np.max(np.abs(ratio - np.cos(np.radians(theta))))), dry=0.0)
    s.figures.append(figures.plot_figure(
        ctx, "irradiance", "Irradiance measured on lit-plane (local) against 1/d² and cos θ", png,
        caption=f"Left: E right under the light at heights {', '.join(map(str, HEIGHTS))}; fitted "
                f"log-log slope {slope:.3f} (1/d² is −2). Right: E d²/I across the plane against "
                f"cos θ; largest deviation {cos_error:.2g} (pixel-area averaging)."))
    s.claims.append(claim("Irradiance right under a point light falls as 1/d².", "fitted slope = −2 within 1 %",
                          {"slope": slope}, lambda v: abs(v["slope"] + 2) < 0.02))
    s.claims.append(claim("Across the plane E d²/I follows cos θ.", "max |E d²/I − cos θ| < 0.03",
                          {"max deviation": cos_error}, lambda v: v["max deviation"] < 0.03))
    return slope, cos_error


def _multiple(ctx, s) -> np.ndarray:
    """Several coloured lights at once (compare.lecture.light_mixing): the mean RGB of the floor where all three reach."""
    return light_mixing.add(ctx, s)


def _centre(y: np.ndarray) -> float:
    """The value at the image's centre: its pixel, or the mean of the 2×2 around it on an even side
    (symmetric about the centre, so right to second order in a smooth falloff)."""
    h, w = y.shape
    return float(y[(h - 1) // 2:h // 2 + 1, (w - 1) // 2:w // 2 + 1].mean())


def _attenuation(ctx, s) -> None:
    """Atmospheric scattering on the fog scene (compare.lecture.fog_figure): local with Beer–Lambert,
    + the fitted fog colour, volpath, and the light still missing, with the claim that it is in the cone."""
    try:
        fog_figure.add(ctx, s)
        fog_figure.add_extinction(ctx, s)
    except InputError as exc:
        s.notes.append(f"Atmospheric scattering is not shown: {exc}")
        return
    s.commands.append(command("compare fog --methods local,volpath"))
