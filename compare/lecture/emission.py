"""Section 6. Emissive surfaces: the lecture's emissive term glows; as an area light it lights the room."""

from __future__ import annotations

import numpy as np

from .claims import claim, fmt
from .common import command, erode, label, lum, panel, plane, rgb
from .context import exposure_for
from .formulas import svg
from .model import Figure, Section

__all__ = ["build", "LECTURE", "LIGHT_HALF", "LIGHT_RADIANCE", "SCENE"]

SCENE = "cornell-box"
LIGHT_RADIANCE = (18.387, 13.9873, 6.75357)     # mitsuba_scenes.cornell.LIGHT_RADIANCE
LIGHT_HALF = (0.23, 0.19)
LECTURE = "local:area_lights=false"              # the lecture's local model: k_e glows and lights nothing


def build(ctx) -> Section:
    s = Section("emission", 6, "Emissive surfaces", [
        "In the lecture's local model an emissive surface contributes one term, k_e (here its radiance L_e): it "
        "is added to the colour of that surface's own pixels, and nothing else. The sum over lights runs over the "
        "light sources, not over glowing surfaces, so an emissive surface lights no other surface: a glowing lamp "
        "in an otherwise unlit room shows a bright lamp in a black room.",
        "To light the room with it, the renderer must also treat the surface as a light source: lightgap's local "
        "does so by default (an area light: its shadow rays sample the lamp's area, so shadows get soft edges). "
        "Global illumination needs no such step: the rendering equation integrates L_e over every surface, so "
        "every emitter lights the scene, and GI adds what local leaves out, the lamp's light that leaves the walls "
        "again (the lit ceiling, colour bleeding)."])
    s.formulas = [("emission term", svg(r"L_o(x,\omega) = L_e(x,\omega) + L_r(x,\omega)")),
                  ("the lecture's local model", svg(r"I = k_e + k_a I_a + \sum_{\text{lights } i} "
                                                   r"\left[ I_d k_d \max(L_i\cdot N,0) + I_s k_s \max(R_i\cdot E,0)^n \right]"))]
    reference, _ = ctx.reference(SCENE)
    lecture = ctx.render(SCENE, LECTURE)
    local = ctx.render(SCENE, "local")
    lamp, ceiling, room = _regions(ctx)
    ev = exposure_for(reference.image, 95.0)
    s.figures.append(Figure("lamp", f"{SCENE}: the lecture's emissive term | the lamp as an area light | path "
                                    f"(at {ev:+.1f} EV)", [
        panel(ctx, "lecture", lecture, "local, emissive term only (area_lights=false)", ev),
        panel(ctx, "local", local, f"{label('local')}, the lamp as area light", ev),
        panel(ctx, "path", reference, label("path"), ev)], exposure=ev,
        caption="Left, the lecture's local model: the lamp glows with its L_e and, the box having no other light, "
                "everything else is black. Middle, lightgap's local (the default): the lamp is also a light "
                "source, so the walls and boxes are lit directly, and the ceiling stays black (the lamp does not "
                "shine upwards). Right, the path tracer: the light that bounces off the walls lights the ceiling."))
    seen = rgb(local.image, lamp)
    numbers = {"lecture": lum(lecture.image, room), "local": lum(local.image, room), "path": lum(reference.image, room)}
    s.values["room luminance"] = numbers
    s.claims += _claims(lecture, local, reference, lamp, ceiling, room, seen)
    s.numbers = [("lamp radiance seen by local", ", ".join(fmt(c, 4) for c in seen), "RGB"),
                 ("L_e of the lamp", ", ".join(fmt(c, 4) for c in LIGHT_RADIANCE), "RGB"),
                 ("mean luminance of the room (not the lamp)",
                  " | ".join(fmt(numbers[k]) for k in ("lecture", "local", "path")),
                  "emissive term only | area light | path")]
    s.commands = [command(f"render {SCENE} --method {LECTURE} -o lecture.exr"),
                  command(f"compare {SCENE}"), command(f"compare {SCENE} --set light_size=0.3")]
    return s


def _regions(ctx):
    """(lamp, ceiling around it, room: every pixel that sees a surface away from the lamp)."""
    p, n = ctx.positions(SCENE)
    with np.errstate(invalid="ignore"):
        near_lamp = ((np.abs(p[:, :, 0]) < 1.5 * LIGHT_HALF[0]) & (np.abs(p[:, :, 2] - 0.01) < 1.5 * LIGHT_HALF[1])
                     & (p[:, :, 1] > 0.95))
        lamp = ((np.abs(p[:, :, 1] - 0.99) < 0.005) & (np.abs(p[:, :, 0]) < 0.6 * LIGHT_HALF[0]) &
                (np.abs(p[:, :, 2] - 0.01) < 0.6 * LIGHT_HALF[1]))
        ceiling = erode(plane(p, n, 1, 1.0, -1.0) & ~near_lamp)
        room = erode(np.isfinite(p[:, :, 0]) & ~near_lamp)
    return lamp, ceiling, room


def _claims(lecture, local, reference, lamp, ceiling, room, seen) -> list:
    shown = rgb(lecture.image, lamp)
    return [
        claim("Seen directly, the lamp shows exactly its emitted radiance L_e under local illumination, with the "
              "emissive term alone and as an area light.",
              "|lamp pixels − L_e| < 1 % per channel (R and B) in both local images",
              {"R": seen[0], "B": seen[2], "lecture R": shown[0], "lecture B": shown[2],
               "L_e R": LIGHT_RADIANCE[0], "L_e B": LIGHT_RADIANCE[2]},
              lambda v: all(abs(v[k + c] - v["L_e " + c]) < 0.01 * v["L_e " + c]
                            for k in ("", "lecture ") for c in ("R", "B"))),
        claim("With the lecture's emissive term the lamp lights nothing: every pixel of the room away from the lamp "
              "is exactly black; as an area light it lights the walls directly.",
              "largest luminance of the room's pixels (away from the lamp) = 0 with area_lights=false; their mean "
              "> 0.01 under local's area light",
              {"lecture max": float(np.max(np.where(room[:, :, None], lecture.image, 0.0), initial=0.0)),
               "local mean": lum(local.image, room)},
              lambda v: v["lecture max"] == 0 and v["local mean"] > 0.01),
        claim("The ceiling around the lamp is black under local illumination, area light or not (no light reaches "
              "it directly), and lit under the path tracer: that is the light GI adds.",
              "ceiling luminance under local < 2 % of path's",
              {"local": lum(local.image, ceiling), "path": lum(reference.image, ceiling)},
              lambda v: v["local"] < 0.02 * v["path"])]
