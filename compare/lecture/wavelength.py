"""Section 1's wavelength part: why red looks red, with real spectra, and why an RGB renderer cannot show it.

Three steps, each measured: the apple's colour under each lamp from the spectra alone
(:func:`compare.studies.spectral.surface_under`); the spectra themselves as a plot (the apple's
reflectance, each lamp's SPD), with what the sodium line leaves of the apple's red; and the
why-red scene rendered wavelength by wavelength under three lamps, its sodium-lamp render beside
the same scene rendered in RGB, with the apple's chromaticity difference between the two
(:func:`rgb_vs_spectral_numbers`: CIE xy and CIEDE2000 of the ball's mean colour, each render
adapted to its own white ball; the spectral render's own noise from a second seed beside it).
"""

from __future__ import annotations

import numpy as np

import mitsuba_scenes
from local_shading.errors import InputError
from mitsuba_scenes import spectra

from ..studies import spectral
from . import figures, sky_colour
from .claims import claim
from .common import ball, command, panel
from .model import Figure

__all__ = ["add", "ball_caption", "ball_order", "LAMPS", "RED_NM", "rgb_vs_spectral_numbers", "SHOWN",
           "LINE_SPP", "sodium_numbers", "SPECTRAL_SPP"]

LAMPS = ("D65", "A", "FL2", "HP1", "LPS")      # the lamps of the chroma table and of the spectra plot
LAMP_NAMES = {"D65": "daylight", "A": "incandescent", "FL2": "fluorescent", "HP1": "high-pressure sodium",
              "LPS": "low-pressure sodium"}
SHOWN = ("D65", "A", "LPS")                    # the lamps the scene is rendered under
RED_NM = 650.0                                 # a wavelength of the apple's red, for the caption
LINE_HALF_WIDTH_NM = 5.0                       # the sodium line's share of the lamp: its power within ± this
SPECTRAL_SPP = 4                               # spp of the spectral renders: this many times the preset's
# a line lamp, more: Mitsuba draws wavelengths without looking at the lamp, so few of them hit its line (at
# 32 spp the sodium render is colour confetti; 256 spp cost 2.2 CPU seconds more at standard, each of two)
LINE_SPP = {"LPS": 8}


def _at(sd, nm: float) -> float:
    return float(np.interp(nm, sd.wavelengths, sd.values))


def sodium_numbers(surface: str = "apple") -> dict:
    """What the sodium line leaves of ``surface``'s colour, from the spectra the plot draws: the lamp's
    share of power within ±5 nm of the line, the reflectance at the line and in the red, and the distance
    in CIE xy between the surface and a white under the lamp (0: the lamp's own colour, only darker)."""
    lamp = spectra.illuminant("LPS")
    near = np.abs(lamp.wavelengths - spectra.SODIUM_D_NM) <= LINE_HALF_WIDTH_NM
    surface_sd, white = spectra.reflectance(surface), spectra.reflectance("white-95")
    xy, white_xy = spectra.chromaticity(surface_sd, lamp), spectra.chromaticity(white, lamp)
    return {"line share": float(lamp.values[near].sum() / lamp.values.sum()),
            "R at the line": _at(surface_sd, spectra.SODIUM_D_NM), "R in the red": _at(surface_sd, RED_NM),
            "Δxy to white": float(np.linalg.norm(np.subtract(xy, white_xy)))}


def _ball_colour(image: np.ndarray, masks: dict) -> dict:
    """The red ball's mean colour in ``image`` as xy, and as CIELAB against the white ball of the same
    image (the eye adapts to the lamp: the white ball is white)."""
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    mean = {name: image[masks[name]].astype(np.float64).mean(axis=0) for name in ("red", "white")}
    xyz = {name: colour.RGB_to_XYZ(rgb, "sRGB") for name, rgb in mean.items()}
    white = xyz["white"]
    lab = colour.XYZ_to_Lab(xyz["red"] / white[1], colour.XYZ_to_xy(white))
    return {"xy": colour.XYZ_to_xy(xyz["red"]), "white xy": colour.XYZ_to_xy(white), "lab": lab,
            "chroma": float(np.hypot(lab[1], lab[2]))}


def rgb_vs_spectral_numbers(rgb: np.ndarray, spectral_image: np.ndarray, again: np.ndarray, masks: dict) -> dict:
    """The red ball in an RGB and a spectral render of one scene: its chroma C*ab in each, the distance of
    its chromaticities in CIE xy, their CIEDE2000, and the CIEDE2000 between two spectral renders of
    different seeds (``again``): the difference the spectral render's own noise makes. ``Δxy white``: the
    white ball's (the lamp's colour) between the two renders, which RGB gets right."""
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    a, b, c = (_ball_colour(i, masks) for i in (rgb, spectral_image, again))
    return {"chroma RGB": a["chroma"], "chroma spectral": b["chroma"],
            "xy RGB x": float(a["xy"][0]), "xy RGB y": float(a["xy"][1]),
            "xy spectral x": float(b["xy"][0]), "xy spectral y": float(b["xy"][1]),
            "Δxy": float(np.linalg.norm(a["xy"] - b["xy"])),
            "Δxy white": float(np.linalg.norm(a["white xy"] - b["white xy"])),
            "ΔE2000": float(colour.delta_E(a["lab"], b["lab"], method="CIE 2000")),
            "ΔE2000 noise": float(colour.delta_E(b["lab"], c["lab"], method="CIE 2000"))}


def add(ctx, s) -> None:
    """Absorption with real spectra: the table from the spectra, the spectra plotted, and the renders."""
    rows = spectral.surface_under("apple", LAMPS)
    chroma = {r["illuminant"]: r["chroma"] for r in rows}
    s.numbers += [(f"apple under {r['illuminant']}", f"C* {r['chroma']:.1f}, h {r['hue']:.0f}°",
                   "CIELAB chroma and hue, white ball under the same lamp as white") for r in rows]
    s.claims.append(claim(
        "Under a low-pressure sodium lamp (one line at 589 nm) the apple is no longer red: there is no red light "
        "to reflect, and its chroma falls to a fraction of its value in daylight.",
        "chroma C* under LPS < 40 % of under D65 (from the spectra)", {"LPS": chroma["LPS"], "D65": chroma["D65"]},
        lambda v: v["LPS"] < 0.4 * v["D65"]))
    _spectra_plot(ctx, s)
    sky_colour.add(ctx, s)
    ctx.measured(lambda: _renders(ctx, s))       # in another variant, outside the store's plan


def _spectra_plot(ctx, s) -> None:
    """The apple's reflectance and each lamp's SPD, and what the sodium line leaves of the red."""
    png = ctx.path("spectra.png")
    lamps = {f"{name} ({LAMP_NAMES[name]})": spectra.illuminant(name) for name in LAMPS}
    ctx.measured(lambda: figures.spectra(png, {"apple (CIE TCS09)": spectra.reflectance("apple"),
                                               "white ball (white-95)": spectra.reflectance("white-95")},
                                         lamps, marks=((spectra.SODIUM_D_NM, "589 nm"), (RED_NM, f"{RED_NM:.0f} nm"))))
    v = sodium_numbers()
    s.values["sodium"] = v
    s.figures.append(figures.plot_figure(
        ctx, "spectra", "The spectra: the apple's reflectance and each lamp's power", png,
        alt="Left: reflectance against wavelength, 360–830 nm, for the apple (low below 580 nm, high in the red) "
            "and the white ball (flat). Right: the relative spectral power of daylight D65, incandescent A, the "
            "fluorescent FL2, the high-pressure sodium HP1 and the low-pressure sodium LPS, a single line at 589 nm.",
        caption=f"The sodium lamp puts {100 * v['line share']:.0f} % of its power within "
                f"±{LINE_HALF_WIDTH_NM:g} nm of 589 nm, where the apple reflects {v['R at the line']:.2f} of the "
                f"light (at {RED_NM:.0f} nm, in the red: {v['R in the red']:.2f})."))
    s.claims.append(claim(
        f"One wavelength has one colour: under the sodium lamp the light the apple reflects has the lamp's own "
        f"chromaticity (Δxy = {v['Δxy to white']:.4f} from the white ball's), only darker "
        f"({v['R at the line']:.2f} of it).",
        "LPS: > 90 % of the power within ±5 nm of 589 nm, and apple and white ball within Δxy < 0.01 (spectra)",
        v, lambda x: x["line share"] > 0.9 and x["Δxy to white"] < 0.01))


def _renders(ctx, s) -> None:
    """why-red rendered wavelength by wavelength under three lamps, and under the sodium lamp in RGB too."""
    spp = ctx.quality.spp * SPECTRAL_SPP
    spec = {lamp: ctx.spec("why-red", illuminant=lamp) for lamp in SHOWN}
    try:
        with spectral.in_variant(spectral.plugins.spectral_variant()):
            shown = {lamp: ctx.store.render(spec[lamp], "local", spp * LINE_SPP.get(lamp, 1), 0) for lamp in SHOWN}
            again = ctx.store.render(spec["LPS"], "local", spp * LINE_SPP["LPS"], 1)
        with spectral.in_variant(spectral.rgb_variant()):
            rgb = ctx.store.render(spec["LPS"], "local", spp, 0)
    except InputError as exc:
        s.notes.append(f"The spectral renders of why-red are not shown: {exc}")
        return
    order = ball_order(ctx, spec["D65"])
    s.values["why_red_order"] = order
    s.figures.append(Figure("why-red", "why-red rendered wavelength by wavelength (local, spectral variant)",
                            [panel(ctx, f"why-red-{lamp}", r, f"spectral, {lamp}") for lamp, r in shown.items()],
                            caption=ball_caption(order)))
    masks = spectral.ball_masks(**dict(spec["LPS"].params))
    v = rgb_vs_spectral_numbers(rgb.image, shown["LPS"].image, again.image, masks)
    s.values["rgb_vs_spectral"] = v
    text = (f"Under the sodium lamp the RGB render keeps the apple red (chroma C* {v['chroma RGB']:.0f} against the "
            f"white ball) where the spectral render makes it the lamp's colour (C* {v['chroma spectral']:.0f}): "
            f"its chromaticity moves by Δxy = {v['Δxy']:.3f}, ΔE2000 = {v['ΔE2000']:.0f} (two spectral renders "
            f"of different seeds differ by {v['ΔE2000 noise']:.1f}), while the white ball, the lamp's own colour, "
            f"agrees within Δxy = {v['Δxy white']:.3f}.")
    s.figures.append(Figure("rgb-vs-spectral", "Under the sodium lamp: RGB | spectral (local, the same scene)", [
        panel(ctx, "why-red-LPS-rgb", rgb, f"RGB ({spectral.rgb_variant()}), LPS"),
        panel(ctx, "why-red-LPS", shown["LPS"], f"spectral ({spectral.plugins.spectral_variant()}), LPS")],
        caption=text + " Why an RGB renderer cannot show this: it turns the lamp into one RGB triple and the "
                       "apple into another (its colour in daylight) and multiplies them, so red survives; light "
                       "is multiplied wavelength by wavelength, and at 589 nm there is no red to multiply. (The spectral "
                       f"render's grain: Mitsuba draws wavelengths without looking at the lamp, so few samples hit "
                       f"its line; it is rendered at {spp * LINE_SPP['LPS']} spp, {LINE_SPP['LPS']}× the other lamps, "
                       "and the ball's mean colour averages the rest out.)"))
    s.claims.append(claim(
        text, "apple: ΔE2000 RGB vs spectral > 10 and > 3 × the spectral noise, C* in RGB > 2 × spectral's; "
        "white ball: Δxy < 0.01", v, lambda x: x["ΔE2000"] > 10 and x["ΔE2000"] > 3 * x["ΔE2000 noise"]
        and x["chroma RGB"] > 2 * x["chroma spectral"] and x["Δxy white"] < 0.01,
        otherwise="At this quality the RGB and the spectral render of the apple under the sodium lamp are not told "
                  f"apart by their colour (ΔE2000 {v['ΔE2000']:.1f}, noise {v['ΔE2000 noise']:.1f})."))
    s.commands.append(command("render why-red --spectral --set illuminant=LPS -o sodium.exr"))
    s.commands.append(command("render why-red --set illuminant=LPS -o sodium-rgb.exr"))


def ball_order(ctx, spec) -> list:
    """The balls of ``spec`` (why-red) from left to right in its image: each sphere of the scene's own dict
    found in the first-hit positions, ordered by its pixels' mean column."""
    params = {k: v for k, v in dict(spec.params).items() if k != "resolution"}
    spheres = {name: d for name, d in mitsuba_scenes.build("why-red", **params).items()
               if isinstance(d, dict) and d.get("type") == "sphere"}
    p, _ = ctx.positions(spec)
    columns = {}
    for name, d in spheres.items():
        rows, cols = np.nonzero(ball(p, d["center"], d["radius"]))
        columns[name] = float(cols.mean()) if cols.size else float("inf")
    return sorted(columns, key=columns.get)


def ball_caption(order: list) -> str:
    """The why-red figure's caption, positions from ``order`` (left to right)."""
    index = order.index("red")
    place = {0: "on the left", len(order) - 1: "on the right"}.get(index, "in the middle" if len(order) == 3 else
                                                                     f"{index + 1}. from the left")
    return (f"Left to right: the {', '.join(order[:-1])} and {order[-1]} balls (the red ball is {place}), under "
            "daylight, incandescent light and low-pressure sodium light.")
