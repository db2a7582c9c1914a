"""Part of section 7: several coloured lights at once — light adds, shadows take the colour of the lights
that still reach them, and a sum above 1 is clipped by the display.

The scene ``multiple-lights`` has a pure red, a pure green and a pure blue point light: each light lights
one channel only, so a channel of ``local`` divided by the same channel without shadow rays is that one
light's visibility. A floor pixel belongs to "the shadow of the blue light" when blue's visibility is
below 10 % and red's and green's above 90 %; and so on for each combination.

A colour is named by the nearest of the six hues of the colour wheel (red 0°, yellow 60°, green 120°,
cyan 180°, blue 240°, magenta 300°), its hue taken from the sRGB-encoded mean colour (what the PNG shows).

Examples
--------
>>> hue_name(np.array([0.4, 0.4, 0.0]))
'yellow'
>>> hue_name(np.array([0.0, 0.3, 0.3]))
'cyan'
"""

from __future__ import annotations

import colorsys

import numpy as np

import mitsuba_scenes

from ..image.pixels import srgb_encode
from .claims import claim, fmt
from .common import clipped_share, erode, label, panel, plane
from .model import Figure

__all__ = ["add", "BRIGHT", "hue", "hue_name", "regions", "SCENE"]

SCENE = "multiple-lights"
LIGHTS = ("red", "green", "blue")                     # channel c is lit by LIGHTS[c] only
COMPLEMENT = {"red": "cyan", "green": "magenta", "blue": "yellow"}
HUES = ("red", "yellow", "green", "cyan", "blue", "magenta")
BRIGHT = 16.0         # the lights' scale in the third panel: their sum passes 1 on most of the floor
MIN_PIXELS = 12       # a shadow region smaller than this is not measured (too few pixels at draft size)


def hue(colour) -> float:
    """Hue (degrees) of a linear RGB colour as the display shows it (sRGB-encoded, clipped to [0, 1])."""
    r, g, b = srgb_encode(np.clip(np.asarray(colour, np.float64), 0.0, 1.0))
    return 360.0 * colorsys.rgb_to_hsv(float(r), float(g), float(b))[0]


def hue_name(colour) -> str:
    """The nearest of the six hues of the colour wheel."""
    return HUES[int(((hue(colour) + 30.0) % 360.0) // 60.0)]


def regions(lit: np.ndarray, unshadowed: np.ndarray, floor: np.ndarray) -> dict:
    """{region: HxW mask} on ``floor``: "all three", and "shadow of <light>" where only that light is
    blocked (visibility of a light: its channel lit / unshadowed)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        vis = np.where(unshadowed > 1e-4, lit / unshadowed, np.nan)
    reach, blocked = vis > 0.9, vis < 0.1
    out = {"all three": floor & np.all(reach, axis=2)}
    for c, name in enumerate(LIGHTS):
        others = [k for k in range(3) if k != c]
        out[f"shadow of {name}"] = floor & blocked[:, :, c] & np.all(reach[:, :, others], axis=2)
    return out


def stats(image: np.ndarray, masks: dict) -> dict:
    """{region: (pixels, mean RGB of ``image`` there)}."""
    return {k: (int(m.sum()), image[m].astype(np.float64).mean(axis=0) if m.any() else np.full(3, np.nan))
            for k, m in masks.items()}


def add(ctx, s) -> np.ndarray:
    """The figure and its three claims; returns the mean RGB of the floor where all three lights reach."""
    lo, free = ctx.render(SCENE, "local"), ctx.render(SCENE, "local:shadows=false")
    bright = ctx.render(SCENE, "local", intensity=BRIGHT * _default_intensity())
    p, n = ctx.positions(SCENE)
    floor = erode(plane(p, n, 1, 0.0, 1.0), 1)
    masks = regions(lo.image, free.image, floor)
    r = ctx.measured(lambda: stats(lo.image, masks), dry={k: (0, np.zeros(3)) for k in masks})
    all_three, lit_all = r["all three"][1], masks["all three"]
    c = ctx.measured(lambda: clipping(bright.image, lit_all), dry={"any": 0.0, "all": 0.0, "radiance": np.zeros(3)})
    s.figures.append(Figure("multiple", "Three coloured point lights (red, green, blue), summed by the local model", [
        panel(ctx, "multi-local", lo, label("local")),
        panel(ctx, "multi-noshadow", free, "local, no shadow rays"),
        panel(ctx, "multi-bright", bright, f"local, lights {BRIGHT:g}× as strong: the display clips")],
        caption="Light adds: each light adds its colour to every point it reaches, so the floor lit by all three "
                f"is red + green + blue, a grey: mean (R, G, B) = ({', '.join(fmt(x) for x in all_three)}), tinted "
                "towards whichever light is nearer. An object blocks one light "
                "at a time: its three shadows take the colour of the two lights that still reach them, where two "
                "shadows overlap one light is left, where all three overlap the floor is black. A display "
                "cannot show more than 1 per channel: the third panel clips."))
    _yellow(s, r["shadow of blue"])
    _complements(s, r)
    rad = c["radiance"]
    s.claims.append(claim(
        f"When lights add up past 1 the display clips: with the lights {BRIGHT:g}× as strong, {100 * c['any']:.0f} % "
        f"of the floor lit by all three has a channel above 1, and {100 * c['all']:.0f} % has all three above 1 and "
        f"shows pure white (1, 1, 1), although the light there is tinted: mean ({', '.join(fmt(x) for x in rad)}).",
        f"lights × {BRIGHT:g}: > 20 % of the floor lit by all three clipped in all channels, its radiance's "
        "max/min channel > 1.05",
        {"any channel > 1": c["any"], "all channels > 1": c["all"], "R": rad[0], "G": rad[1], "B": rad[2]},
        lambda v: v["all channels > 1"] > 0.2 and max(v["R"], v["G"], v["B"]) > 1.05 * min(v["R"], v["G"], v["B"])))
    return all_three


def clipping(image: np.ndarray, mask: np.ndarray) -> dict:
    """Share of ``mask``'s pixels the display clips in any / all channels (``write_png`` at 0 EV), and the
    mean radiance of those clipped in all three."""
    white = mask & np.all(image > 1.0, axis=2)
    return {"any": clipped_share(image, 0.0, mask), "all": float(white.sum()) / max(int(mask.sum()), 1),
            "radiance": image[white].astype(np.float64).mean(axis=0) if white.any() else np.zeros(3)}


def _default_intensity() -> float:
    """The scene's own intensity of each light (the third panel scales it)."""
    return float(next(q["default"] for q in mitsuba_scenes.describe(SCENE)["parameters"] if q["name"] == "intensity"))


def _yellow(s, region) -> None:
    """Q10: red + green light on a white floor is yellow (the blue light's shadow)."""
    pixels, (r, g, b) = region
    name = hue_name((r, g, b)) if pixels else "none"
    s.claims.append(claim(
        f"Red + green light is yellow: in the blue light's shadow only the red and the green light reach the "
        f"white floor, and there (R, G, B) = ({fmt(r)}, {fmt(g)}, {fmt(b)}), hue {hue((r, g, b)):.0f}° on screen "
        f"(yellow is 60°; the mix leans to red, R/G = {r / g if g else float('nan'):.2f}: the red light is the brighter here).",
        "blue light's shadow: B < 2 % of max(R, G), min(R, G) > 25 % of max(R, G), nearest hue yellow",
        {"pixels": pixels, "R": r, "G": g, "B": b, "hue": hue((r, g, b)) if pixels else float("nan")},
        lambda v: v["pixels"] >= MIN_PIXELS and v["B"] < 0.02 * max(v["R"], v["G"])
        and min(v["R"], v["G"]) > 0.25 * max(v["R"], v["G"]) and name == "yellow"))


def _complements(s, r) -> None:
    """Each single shadow is the complementary colour of the light it blocks."""
    seen = {x: r[f"shadow of {x}"] for x in LIGHTS if r[f"shadow of {x}"][0] >= MIN_PIXELS}
    names = {x: hue_name(c) for x, (_, c) in seen.items()}
    parts = [f"the {x} light's is {names[x]} ({' + '.join(o for o in ('R', 'G', 'B') if o != x[0].upper())})"
             for x in seen]
    small = [x for x in LIGHTS if x not in seen]
    values = {f"{x} shadow hue": hue(c) for x, (_, c) in seen.items()}
    values.update({f"{x} shadow, {x} channel / others": c[i] / max(np.delete(c, i).mean(), 1e-12)
                   for i, x in enumerate(LIGHTS) if x in seen for c in [seen[x][1]]})
    s.claims.append(claim(
        "Each coloured shadow is the complement of the light it blocks, the colour of the two that still reach it: "
        + "; ".join(parts) + "." + (f" (The {' and '.join(small)} light's shadow is too small here to measure.)"
                                    if small else ""),
        "each single shadow of ≥ 12 px: nearest hue = the complement, blocked channel < 2 % of the others",
        values, lambda v: len(seen) >= 2 and all(
            names[x] == COMPLEMENT[x] and v[f"{x} shadow, {x} channel / others"] < 0.02 for x in seen)))
