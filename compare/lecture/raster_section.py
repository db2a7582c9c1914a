"""Part of section 3: rasterized vs ray traced — OpenGL's picture of the same scene next to local and path."""

from __future__ import annotations

import numpy as np

from local_shading.errors import InputError
from local_shading.raster import LAST

from .. import metrics
from .claims import claim, fmt
from .common import ball, command, label, lum, panel, shadow_mask
from .light_matter import MIRROR
from .model import Figure

__all__ = ["add", "SCENE"]

SCENE = "cornell-box-point"


def add(ctx, s) -> None:
    """Add the rasterizer's figure and claims to section ``s``; a note instead when OpenGL is unavailable."""
    try:
        raster = ctx.render(SCENE, "raster")
        gouraud = ctx.render(SCENE, "raster:shading=gouraud")
        mirror_raster = ctx.render("mirror-and-glass", "raster")
    except InputError as exc:
        s.notes.append(f"Rasterized vs ray traced is not shown: {exc}. Install with `tools/bootstrap.sh` "
                       "(moderngl, and Mesa's EGL as root).")
        return
    local, free = ctx.render(SCENE, "local"), ctx.render(SCENE, "local:shadows=false")
    reference, _ = ctx.reference(SCENE)
    s.figures.append(Figure("raster", f"{SCENE}: OpenGL rasterizer (Phong, Gouraud) | ray casting | path tracing", [
        panel(ctx, "raster", raster, "OpenGL, Phong per pixel", extra="incl. starting the GL process"),
        panel(ctx, "raster-gouraud", gouraud, "OpenGL, Gouraud per vertex"),
        panel(ctx, "raster-local-noshadows", free, "ray casting without shadow rays (local:shadows=false)"),
        panel(ctx, "raster-local", local, label("local")),
        panel(ctx, "raster-path", reference, label("path"))],
        caption="The rasterizer draws each triangle with the lecture's model in GLSL (Mesa's llvmpipe, headless EGL) "
                "and casts no rays: no shadows, no reflections. Ray casting without shadow rays (third panel, the "
                "render the claim below measures) gives the same picture up to tessellation and sampling."))
    y_r, y_f = metrics.luminance(raster.image), metrics.luminance(free.image)
    both = (y_f > 1e-3)
    relative = np.abs(y_r - y_f)[both] / y_f[both] if both.any() else np.zeros(1)
    s.claims.append(claim(
        "Without shadows, the rasterizer and ray casting agree: the same model, evaluated at the same points.",
        "median per-pixel relative difference to local:shadows=false < 2 %, image means within 2 %",
        {"median": float(np.median(relative)), "mean raster": float(y_r.mean()), "mean local": float(y_f.mean())},
        lambda v: v["median"] < 0.02 and abs(v["mean raster"] - v["mean local"]) < 0.02 * v["mean local"]))
    shade = shadow_mask(local.image, free.image, 0.9)
    s.claims.append(claim(
        "Where ray casting has a shadow, the rasterizer is lit: it has no shadow rays.",
        "in local's shadows: raster > 10 × local", {"raster": lum(raster.image, shade), "local": lum(local.image, shade)},
        lambda v: v["raster"] > 10 * v["local"]))
    whitted = ctx.render("mirror-and-glass", "whitted")
    p, _ = ctx.positions("mirror-and-glass")
    mirror = ball(p, *MIRROR)
    s.claims.append(claim(
        "The rasterizer's mirror ball is black, as ray casting's: only recursion (Whitted) shows a reflection.",
        "mirror ball: raster < 5 % of Whitted", {"raster": lum(mirror_raster.image, mirror), "whitted": lum(whitted.image, mirror)},
        lambda v: v["raster"] < 0.05 * v["whitted"]))
    if LAST["notes"]:
        s.notes.append("What the rasterizer leaves out here: " + "; ".join(LAST["notes"]) + ".")
    s.commands.append(command(f"compare {SCENE} --methods raster,local"))
