"""Part of section 3: rasterized vs ray traced — OpenGL's picture of the same scene next to local and path."""

from __future__ import annotations

import mitsuba as mi
import numpy as np

from local_shading.errors import InputError
from local_shading.raster import LAST

from .. import metrics
from ..engine.render import load_scene
from ..image.plots import pyplot
from .claims import claim, fmt
from .common import ball, command, label, lum, panel, shadow_mask
from .figures import plot_figure, save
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
                "and casts no rays: no shadows, no reflections. It finds what is visible with a depth buffer "
                "(z-buffer): each triangle is projected onto the screen, and at every pixel it covers its depth is "
                "compared with the depth stored there; only a nearer fragment overwrites the colour and the depth, "
                "so the nearest surface wins, whatever the order the triangles are drawn in: the same answer as ray "
                "casting's first hit. Ray casting without shadow rays (third panel, the "
                "render the claim below measures) gives the same picture up to tessellation and sampling."))
    _depth_buffer(ctx, s)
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


def _depth(spec, p) -> dict:
    """Mitsuba's ``depth`` integrator on ``spec`` (one ray per pixel) and the distance eye → first hit from the
    positions ``p``, two independent measures of the nearest hit per pixel."""
    scene = load_scene(spec)
    depth = np.array(mi.render(scene, integrator=mi.load_dict({"type": "depth"}), spp=1, seed=0))[:, :, 0]
    eye = np.array(scene.sensors()[0].world_transform().translation(), np.float64).ravel()
    distance = np.linalg.norm(p.astype(np.float64) - eye, axis=2)
    hit = np.isfinite(distance) & (depth > 0)
    agree = np.abs(depth[hit] - distance[hit]) / distance[hit] if hit.any() else np.ones(1)
    return {"depth": depth, "hit": hit, "nearest": float(depth[hit].min()) if hit.any() else 0.0,
            "farthest": float(depth[hit].max()) if hit.any() else 0.0, "median disagreement": float(np.median(agree))}


def _draw_depth(png, d) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.2, 3.6))
    shown = np.where(d["hit"], d["depth"], np.nan)
    im = ax.imshow(shown, cmap="gray")
    ax.axis("off")
    fig.colorbar(im, ax=ax, label="distance eye → nearest hit")
    ax.set_title(f"depth buffer of {SCENE}", fontsize=9)
    save(fig, png)


def _depth_buffer(ctx, s) -> None:
    """The depth buffer of the rasterizer's scene as a picture, from Mitsuba's depth integrator, and its claim."""
    p, _ = ctx.positions(SCENE)
    png = ctx.path("zbuffer.png")
    d = ctx.measured(lambda: _depth(ctx.spec(SCENE), p), dry={"nearest": 0.0, "farthest": 0.0, "median disagreement": 1.0})
    ctx.measured(lambda: _draw_depth(png, d))
    values = {k: d[k] for k in ("nearest", "farthest", "median disagreement")}
    s.values["depth_buffer"] = values
    c = claim(
        f"The depth buffer holds, per pixel, the distance to the nearest surface: here from {fmt(values['nearest'])} "
        f"(dark, nearest) to {fmt(values['farthest'])} (light, the back corners). Mitsuba's depth integrator and the "
        f"first hits ray casting uses agree on it pixel by pixel (median difference {100 * values['median disagreement']:.2g} %: "
        "their rays cross each pixel at different points). A rasterizer stores the projected depth z instead "
        "of the distance along the ray, which orders the surfaces at a pixel the same way.",
        "median |depth − |first hit − eye|| / distance < 1 % and nearest < farthest", values,
        lambda v: v["median disagreement"] < 1e-2 and 0 < v["nearest"] < v["farthest"])
    s.claims.append(c)
    s.figures.append(plot_figure(ctx, "zbuffer", "The depth buffer (z-buffer): what a rasterizer keeps per pixel", png,
                                 alt="A grey-scale map of the Cornell box: near surfaces dark, the back wall light.",
                                 caption=c.sentence))
