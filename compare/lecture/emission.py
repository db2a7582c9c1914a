"""Section 6. Emissive surfaces: an area light is a surface that glows."""

from __future__ import annotations

import numpy as np

from .claims import claim, fmt
from .common import command, erode, label, lum, panel, plane, rgb
from .context import exposure_for
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "LIGHT_HALF", "LIGHT_RADIANCE", "SCENE"]

SCENE = "cornell-box"
LIGHT_RADIANCE = (18.387, 13.9873, 6.75357)     # mitsuba_scenes.cornell.LIGHT_RADIANCE
LIGHT_HALF = (0.23, 0.19)


def build(ctx) -> Section:
    s = Section("emission", 6, "Emissive surfaces", [
        "An emissive surface adds its own radiance L_e to what it reflects: the ceiling lamp of the Cornell box is "
        "a rectangle that glows. Seen directly it has the same radiance from every angle; it lights the room "
        "over its whole area, so shadows get soft edges.",
        "Local illumination samples the lamp's area for its shadow rays (soft shadows too), but the light that "
        "leaves the walls again is lost."])
    s.formulas = [("emission term", svg(r"L_o(x,\omega) = L_e(x,\omega) + L_r(x,\omega)"))]
    reference, _ = ctx.reference(SCENE)
    local = ctx.render(SCENE, "local")
    p, n = ctx.positions(SCENE)
    with np.errstate(invalid="ignore"):
        lamp = ((np.abs(p[:, :, 1] - 0.99) < 0.005) & (np.abs(p[:, :, 0]) < 0.6 * LIGHT_HALF[0]) &
                (np.abs(p[:, :, 2] - 0.01) < 0.6 * LIGHT_HALF[1]))
        ceiling = erode(plane(p, n, 1, 1.0, -1.0) & ~((np.abs(p[:, :, 0]) < 1.5 * LIGHT_HALF[0]) &
                                                       (np.abs(p[:, :, 2] - 0.01) < 1.5 * LIGHT_HALF[1])))
    ev = exposure_for(reference.image, 95.0)
    s.figures.append(Figure("lamp", f"{SCENE}: local | path (at {ev:+.1f} EV)", [
        panel(ctx, "local", local, label("local"), ev), panel(ctx, "path", reference, label("path"), ev)], exposure=ev))
    seen = rgb(local.image, lamp)
    s.claims.append(claim(
        "Seen directly, the lamp shows exactly its emitted radiance L_e under local illumination.",
        "|lamp pixels − L_e| < 1 % per channel", {"R": seen[0], "L_e R": LIGHT_RADIANCE[0], "B": seen[2], "L_e B": LIGHT_RADIANCE[2]},
        lambda v: abs(v["R"] - v["L_e R"]) < 0.01 * v["L_e R"] and abs(v["B"] - v["L_e B"]) < 0.01 * v["L_e B"]))
    s.claims.append(claim(
        "The ceiling around the lamp is black under local illumination (no light reaches it directly) and lit "
        "under the path tracer.",
        "ceiling luminance under local < 2 % of path's",
        {"local": lum(local.image, ceiling), "path": lum(reference.image, ceiling)},
        lambda v: v["local"] < 0.02 * v["path"]))
    s.numbers = [("lamp radiance seen by local", ", ".join(fmt(c, 4) for c in seen), "RGB"),
                 ("L_e of the lamp", ", ".join(fmt(c, 4) for c in LIGHT_RADIANCE), "RGB")]
    s.commands = [command(f"compare {SCENE}"), command(f"compare {SCENE} --set light_size=0.3")]
    return s
