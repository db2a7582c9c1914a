"""Section 3. Ray casting, recursive ray tracing, the bounce ladder, rasterization."""

from __future__ import annotations

import numpy as np

import mitsuba_scenes

from .. import metrics
from ..engine import methods as methods_mod
from . import diagrams, figures, fresnel_figure, raster_section
from .claims import claim, fmt
from .common import ball, command, erode, label, lum, panel
from .formulas import svg
from .light_matter import GLASS, MIRROR
from .model import Figure, Section

__all__ = ["build", "LADDER_SCENE", "LOOP"]

LOOP = """for each pixel:                                  # local_shading/local.py, LocalIntegrator.sample
    ray = camera.sample_ray(pixel)               # 1. construct the ray through the pixel
    si  = scene.ray_intersect(ray)               # 2. first hit: the visible surface
    L   = emitted(si)                            #    (an emitter seen directly)
    for each light i:                            # 3. colour: the lecture's lighting model
        if not occluded(si.p, light_i):          #    shadow ray
            L += I_d k_d max(L_i·N, 0) + I_s k_s max(R_i·E, 0)^n
    L += k_a I_a                                 #    ambient term
    pixel = L                                    # (whitted: also recurse along mirror / glass rays)"""

LADDER_SCENE = "cornell-box"


def build(ctx) -> Section:
    s = Section("ray-casting", 3, "Ray casting, recursive ray tracing, and the first path", [
        "Ray casting sends one ray per pixel, finds the first surface it hits and colours it with the lighting "
        "model, with one shadow ray per light. Recursive (Whitted) ray tracing also follows the mirror and "
        "glass directions; path tracing follows every bounce at random.",
        "A path of length 2 (eye → surface → light) is exactly ray casting: the bounce ladder adds one bounce "
        "at a time until the image stops changing."])
    s.formulas = [("one bounce = ray casting", svg(r"L = L_e + \sum_i f_r\,L_i\,\max(N\cdot L_i,0)\;\; (\mathrm{max\_depth}=2)"))]
    s.code = LOOP
    scene = "mirror-and-glass"
    reference, _ = ctx.reference(scene)
    local, whitted = ctx.render(scene, "local"), ctx.render(scene, "whitted")
    s.figures.append(Figure("casting-vs-tracing", "Ray casting | recursive ray tracing | path tracing",
                            [panel(ctx, "mg-local", local, label("local")),
                             panel(ctx, "mg-whitted", whitted, label("whitted")),
                             panel(ctx, "mg-path", reference, label("path"))],
                            ))
    _rays(ctx, s)
    fresnel_figure.add(ctx, s)
    p, _ = ctx.positions(scene)
    glass = ball(p, *GLASS)
    s.claims.append(claim(
        "Through the glass ball, ray casting shows black and Whitted ray tracing shows the refracted floor.",
        "glass-ball luminance under local < 10 % of Whitted's",
        {"local": lum(local.image, glass), "whitted": lum(whitted.image, glass)},
        lambda v: v["local"] < 0.10 * v["whitted"]))
    _glass_shadow(ctx, s, scene, whitted, reference, p)
    _mirror_top(s, whitted, reference, p)
    _depth_limit(ctx, s, scene, local, whitted)

    _ladder(ctx, s)

    if "raster" in methods_mod.NAMES:
        raster_section.add(ctx, s)
    else:
        s.notes.append("Rasterized vs ray traced: the OpenGL `raster` method is not part of this build, "
                       "so this comparison is not shown.")
    s.commands = [command(f"compare {scene} --methods local,whitted"),
                  command(f"compare {LADDER_SCENE} --methods depth:2,depth:3,depth:4,depth:5")]
    return s


def behind_sphere(p: np.ndarray, light, centre, radius: float) -> np.ndarray:
    """HxW bool: the segment from the first hit ``p`` (HxWx3, NaN where nothing is hit) to the point
    ``light`` passes through the sphere (centre, radius) — the sphere's shadow, drawn geometrically."""
    o = np.asarray(p, np.float64)
    d = np.asarray(light, np.float64) - o
    m = o - np.asarray(centre, np.float64)
    a, b, c = np.sum(d * d, axis=2), np.sum(m * d, axis=2), np.sum(m * m, axis=2) - radius ** 2
    with np.errstate(invalid="ignore"):
        disc = b * b - a * c
        root = np.sqrt(np.maximum(disc, 0.0))
        near, far = (-b - root) / a, (-b + root) / a
        return (disc > 0) & (far > 1e-4) & (near < 1.0) & np.isfinite(disc)


def _mirror_top(s, whitted, reference, p) -> None:
    """The mirror ball's upper half is black: it reflects the empty space behind the camera (REVIEW3 B3 #12)."""
    (centre, radius) = MIRROR
    mirror = erode(ball(p, centre, radius), 1)
    with np.errstate(invalid="ignore"):
        top, bottom = mirror & (p[:, :, 1] > centre[1] + 0.3 * radius), mirror & (p[:, :, 1] < centre[1] - 0.3 * radius)
    median = lambda image, mask: float(np.median(metrics.luminance(image)[mask])) if mask.any() else 0.0
    v = {"whitted, top": median(whitted.image, top), "whitted, bottom": median(whitted.image, bottom),
         "path, top": median(reference.image, top), "path, bottom": median(reference.image, bottom)}
    s.claims.append(claim(
        f"The upper part of the mirror ball is black under Whitted and path tracing (median luminance "
        f"{fmt(v['whitted, top'])} and {fmt(v['path, top'])} against {fmt(v['whitted, bottom'])} and "
        f"{fmt(v['path, bottom'])} on its lower part): it reflects the space above and behind the camera, where this "
        "scene has nothing, so those reflected rays find no light. Not an error of either method.",
        "mirror ball's median luminance above its centre (+0.3 r) < 10 % of below it (−0.3 r), under Whitted and path",
        v, lambda w: w["whitted, bottom"] > 0 and w["whitted, top"] < 0.1 * w["whitted, bottom"] and w["path, top"] < 0.1 * w["path, bottom"],
        otherwise="The mirror ball's upper part is not black at this quality: it reflects some of the scene."))


def _glass_shadow(ctx, s, scene, whitted, reference, p) -> None:
    """Whitted's shadow rays stop at glass: the glass ball's shadow is black, where light through the glass
    would be a caustic that no ray traced back from the floor can find."""
    light = mitsuba_scenes.build(scene)["light"]["position"]
    floor = erode(np.abs(p[:, :, 1]) < 1e-3, 2)
    under_glass = erode(floor & behind_sphere(p, light, *GLASS) & ~behind_sphere(p, light, *MIRROR), 1)
    open_floor = floor & ~behind_sphere(p, light, *GLASS) & ~behind_sphere(p, light, *MIRROR)
    v = {"whitted, glass shadow": lum(whitted.image, under_glass), "whitted, open floor": lum(whitted.image, open_floor),
         "path, glass shadow": lum(reference.image, under_glass)}
    s.claims.append(claim(
        f"The glass ball casts a black shadow under Whitted ray tracing (luminance {fmt(v['whitted, glass shadow'])} "
        f"against {fmt(v['whitted, open floor'])} on the open floor): its shadow rays treat glass as opaque. "
        "Light does pass through the glass, focused into a caustic, but from a floor point only isolated bent paths "
        "lead through the ball to a point light, and a shadow ray, aimed straight at the light, cannot follow them: "
        "a caustic needs tracing from the light (§9). The path tracer's shadow is grey "
        f"({fmt(v['path, glass shadow'])}): light bounced off the floor and the wall, still no caustic.",
        "in the glass ball's shadow (drawn geometrically from the point light): Whitted < 1 % of the open floor",
        v, lambda w: w["whitted, open floor"] > 0 and w["whitted, glass shadow"] < 0.01 * w["whitted, open floor"]))


DEPTHS = (0, 1, 2, 3, 4)      # specular_depth of the extra whitted renders (0 = ray casting); whitted itself is 8


def _depth_limit(ctx, s, scene, local, whitted) -> None:
    """Why recursion needs a maximum depth, and what each extra level adds on ``scene``: the image change per level."""
    renders = [local] + [ctx.render(scene, f"whitted:specular_depth={d}") for d in DEPTHS[1:]] + [whitted]
    depths = DEPTHS + (8,)
    y = [metrics.luminance(r.image) for r in renders]
    scale = float(y[-1].mean()) or 1.0
    change = {f"{a}→{b}": float(np.abs(y[i + 1] - y[i]).mean()) / scale
              for i, (a, b) in enumerate(zip(depths[:-1], depths[1:]))}
    s.values["depth_change"] = change
    listed = ", ".join(f"{k} {100 * v:.2g} %" for k, v in change.items())
    steps = list(change.values())
    s.claims.append(claim(
        "Why the recursion needs a maximum depth (specular_depth): two mirrors facing each other would "
        "reflect a ray back and forth forever, and at glass every hit spawns two rays (reflected and refracted), "
        "so a pixel's tree of rays can double with each level: up to 2^d rays after d levels. Each level's rays are "
        "weighted by the products of the F and 1 − F (and mirror reflectance) above them, so each adds less: here "
        f"the mean change of the image per extra level, over its mean, is {listed} (the glass ball needs two levels, into "
        "and out of the ball, before the floor shows through it). A few levels are enough.",
        "mean |ΔL| per extra level (over the depth-8 image's mean): 2→3 < 0→1 and 3→4 < 1→2 and 4→8 < 1 %",
        change, lambda v: steps[2] < steps[0] and steps[3] < steps[1] and steps[4] < 0.01,
        otherwise=f"At this quality the image change per extra level does not shrink as expected ({listed})."))


def _rays(ctx, s) -> None:
    """The diagram of the rays ray casting and Whitted trace."""
    png = ctx.path("rays.png")
    ctx.measured(lambda: diagrams.rays(png))
    s.figures.append(figures.plot_figure(
        ctx, "rays", "The rays each method traces", png,
        alt="Left: an eye ray from the eye to a surface point and a shadow ray from there to the "
            "light, a second shadow ray stopped by an occluder. Right: at a glass surface the eye "
            "ray splits into a reflected ray (weight F) and a refracted ray (weight 1 − F).",
        caption="Ray casting: one eye ray per pixel, one shadow ray per light at the hit, aimed "
                "at the light; at the second point the occluder stops it before the light (×), so "
                "that point is in shadow. Whitted: "
                "at a mirror the reflected ray continues; at glass both the reflected (Fresnel "
                "F) and the refracted (1 − F) ray are traced, each to its own hit, down to "
                "specular_depth — lightgap's whitted does exactly that, so its glass has no "
                "noise."))


def _ladder(ctx, s) -> None:
    """The bounce ladder as pictures, its shares of the light, and the claim that each bounce adds less."""
    q = ctx.quality
    depths = (2, 3, 4, 5)
    rungs = [ctx.render(LADDER_SCENE, f"depth:{d}", q.ladder_spp) for d in depths]
    full, _ = ctx.reference(LADDER_SCENE)
    total = float(metrics.luminance(full.image).sum()) or 1.0
    shares = [float(metrics.luminance(r.image).sum()) / total for r in rungs]
    s.figures.append(Figure("ladder", f"The bounce ladder on {LADDER_SCENE}: path tracing cut after K segments",
                            [panel(ctx, f"ladder-{d}", r, f"max_depth {d}" + (" = ray casting" if d == 2 else ""),
                                   extra=f"{100 * sh:.0f} % of the unbounded path tracer's light") for d, r, sh in zip(depths, rungs, shares)]
                            + [panel(ctx, "ladder-full", full, "unbounded (path)", extra="100 %")]))
    s.values["ladder_shares"] = dict(zip(map(str, depths), shares))
    s.claims.append(claim(
        "Each bounce adds less light than the one before, and a few bounces get close to the full image.",
        "light added by bounce 3→4 < added by 2→3, and max_depth 5 > 85 % of the total",
        {"2→3": shares[1] - shares[0], "3→4": shares[2] - shares[1], "max_depth 5": shares[3]},
        lambda v: v["3→4"] < v["2→3"] and v["max_depth 5"] > 0.85))
    s.numbers = [(f"max_depth {d}", f"{100 * sh:.1f} %", "of the unbounded path tracer's light (the scene pages divide "
                  "by their ladder's last rung instead, so their shares are a little higher)")
                 for d, sh in zip(depths, shares)]
