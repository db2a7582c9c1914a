r"""Part of section 7: atmospheric scattering on the ``fog`` scene — what a fog colour fakes and what it cannot.

Four panels: ``local`` with Beer–Lambert only, ``local`` + the fitted fog colour
(:func:`compare.studies.fog_fit.fit_fog_colour`), ``volpath`` (the mean of two independent halves, so
its own noise is measured), and the light still missing after the fit on a colour bar that ends at
its 99th percentile (a few noisy pixels would otherwise set the scale and flatten the map).

The claim under it is geometric, not read off the picture: a pixel "crosses the lit cone" when its
camera ray, before its first hit, passes through the spotlight's cone (out to the angle where
cos^e φ falls to :data:`CONE_FRACTION` of the axis intensity). The missing light is concentrated
there when its share of the missing light is well above the cone's share of the image.

The figure renders at the build's long side, as every figure does, volpath with two halves of 3/4 the
build's reference spp (1.5 times a reference's samples: its noise is measured and stated). Its renders put the lamp in a ball of clear air (the scene's ``housing``,
:data:`mitsuba_scenes.fog.HOUSING`): with haze right up to a point light volpath's variance diverges (its
light samples ∝ 1/d²) and the panel was fireflies; the ball bounds it, for a null-boundary crossing per segment.
"""

from __future__ import annotations

import math

import numpy as np

import mitsuba_scenes
import mitsuba_scenes.fog as fog_scene

from .. import metrics
from ..image import display
from ..image.plots import DPI, pyplot
from ..studies import fog_fit
from . import figures
from .claims import claim, fmt
from .model import Figure

__all__ = ["add", "add_extinction", "cone_mask", "CONE_FRACTION", "haze_path", "PERCENTILE", "SCENE", "shares",
           "transmittance_bins"]

SCENE = "fog"
PERCENTILE = 99.0         # the missing map's colour bar ends here
CONE_FRACTION = 0.5       # the cone's edge: half the axis intensity, φ½ as in the spot diagram
STEPS = 256               # points tested along each camera ray


def cone_angle(exponent: float = fog_scene.CONE["exponent"], fraction: float = CONE_FRACTION) -> float:
    """The angle φ (degrees) where cos^e φ = ``fraction``, within the spot's cut-off."""
    phi = math.degrees(math.acos(fraction ** (1.0 / exponent))) if exponent > 0 else 90.0
    return min(phi, fog_scene.CONE["cutoff_angle"])


def cone_mask(p: np.ndarray, camera=fog_scene.CAMERA, lamp=fog_scene.LAMP, target=fog_scene.TARGET,
              angle: float | None = None) -> np.ndarray:
    """HxW bool: the camera ray to the first hit ``p`` (HxWx3, NaN where nothing is hit) passes
    through the cone of half-angle ``angle`` (degrees) around the lamp's axis."""
    angle = cone_angle() if angle is None else angle
    o, l = np.asarray(camera, np.float64), np.asarray(lamp, np.float64)
    axis = np.asarray(target, np.float64) - l
    axis /= np.linalg.norm(axis)
    hit = np.nan_to_num(np.asarray(p, np.float64), nan=0.0)
    inside = np.zeros(hit.shape[:2], bool)
    cos_edge = math.cos(math.radians(angle))
    for s in (np.arange(STEPS) + 0.5) / STEPS:
        x = o + s * (hit - o) - l
        dist = np.linalg.norm(x, axis=2)
        with np.errstate(invalid="ignore", divide="ignore"):
            inside |= (x @ axis) > cos_edge * dist
    return inside & np.all(np.isfinite(p), axis=2)


def shares(missing: np.ndarray, mask: np.ndarray) -> dict:
    """Share of the image's pixels in ``mask`` and share of ``missing``'s luminance they hold."""
    y = metrics.luminance(missing)
    total = float(y.sum())
    return {"pixels in the cone": float(mask.mean()),
            "missing light in the cone": float(y[mask].sum()) / total if total > 0 else 0.0}


def _renders(ctx):
    """local (fog colour 0 and 1, one seed) and volpath's two halves, at the build's long side."""
    q = ctx.quality
    spec = ctx.spec(SCENE, long_side=q.long_side, housing=fog_scene.HOUSING)
    half_spp = 3 * q.ref_spp // 4
    a, b = (ctx.render(spec, fog_fit.REFERENCE, half_spp, seed) for seed in (1, 2))
    clear = ctx.render(spec, "local:fog=exp", q.spp, 0)
    unit = ctx.render(spec, "local:fog=exp,fog_colour=1", q.spp, 0)
    return spec, a, b, clear, unit


def _draw(png, images: dict, missing: np.ndarray) -> float:
    """The four panels; returns the colour bar's top (the missing map's 99th percentile)."""
    plt = pyplot()
    h, w = missing.shape[:2]
    # 2 × 2: each panel ~3.7 in wide after the margins, ~370 px in the PNG (a row of four left ~185 px each)
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 2 * 4.8 * h / w + 0.9))
    axes = axes.ravel()
    for ax, (title, image) in zip(axes, images.items()):
        ax.imshow(display.encode(image), interpolation="nearest")
        ax.set_title(title, fontsize=10)
        ax.axis("off")
    y = metrics.luminance(missing)
    top = float(np.percentile(y, PERCENTILE)) or 1.0
    im = axes[3].imshow(y, cmap="viridis", vmin=0, vmax=top, interpolation="nearest")
    axes[3].set_title("missing after the fit (luminance)", fontsize=10)
    axes[3].axis("off")
    bar = fig.colorbar(im, ax=axes[3], fraction=0.046, pad=0.04, extend="max")
    bar.set_label(f"scale ends at the {PERCENTILE:.0f}th percentile ({top:.3g})", fontsize=8)
    figures.save(fig, png, formats=(), dpi=DPI)     # kept by the store's memo when unchanged
    return top


def numbers(ctx, spec, a, b, clear, unit) -> dict:
    """The fit, the missing light and its share in the cone, and volpath's own noise."""
    reference = 0.5 * (a.image.astype(np.float64) + b.image)
    fit = fog_fit.fit_fog_colour(reference, clear.image, unit.image)
    missing = fog_fit.in_scattered(reference, clear.image)
    left = fog_fit.in_scattered(reference, fit["image"])
    total = float(metrics.luminance(reference).sum()) or 1.0
    p, _ = ctx.positions(spec)
    cone = cone_mask(p)
    y_a, y_b = metrics.luminance(a.image), metrics.luminance(b.image)
    # the mean's noise from its two halves: Var(mean) = E[(a − b)²] / 4
    noise = math.sqrt(float(np.mean((y_a - y_b) ** 2)) / 4.0) / max(float(metrics.luminance(reference).mean()), 1e-12)
    return {"reference": reference.astype(np.float32), "fit": fit, "left": left, "cone": cone,
            "missing": float(metrics.luminance(missing).sum()) / total,
            "after fit": float(metrics.luminance(left).sum()) / total,
            "noise": noise, **shares(left, cone)}


def add(ctx, s) -> None:
    """The fog figure, its caption and the claim that the light a fog colour misses is in the lit cone."""
    spec, a, b, clear, unit = _renders(ctx)
    v = ctx.measured(lambda: numbers(ctx, spec, a, b, clear, unit),
                     dry={"fit": {"fog_colour": [0.0] * 3}, "missing": 0.0, "after fit": 0.0, "noise": 0.0,
                          "pixels in the cone": 0.0, "missing light in the cone": 0.0})
    png = ctx.path("fog.png")
    top = ctx.measured(lambda: _draw(png, {"local: attenuation only": clear.image,
                                           "local + fog colour (fitted)": v["fit"]["image"],
                                           f"volpath, {a.spp + b.spp} spp": v["reference"]}, v["left"]), dry=0.0)
    colour = ", ".join(fmt(c) for c in v["fit"]["fog_colour"])
    width, height = spec_size(spec)
    s.figures.append(Figure(
        "fog", "Atmospheric scattering: local with Beer–Lambert, + a fitted fog colour, volpath, what is still missing",
        plot=ctx.rel(png), compare=False,
        caption=f"Local attenuation alone misses {100 * v['missing']:.0f} % of volpath's light: what the haze "
                f"scatters towards the camera (and the light bounced between the walls, which local lacks too). The best constant fog "
                f"colour ({colour}) brings that to {100 * v['after fit']:.0f} %. The last panel is what is still "
                f"missing, its colour bar ending at its {PERCENTILE:.0f}th percentile ({top:.3g}; the brighter "
                f"pixels are drawn yellow). volpath: {a.spp + b.spp} spp at {width}×{height}, the mean of two "
                f"halves; its own noise (from the halves) is {100 * v['noise']:.1f} % of its mean brightness (RMS). "
                f"The lamp sits in a ball of clear air ({100 * fog_scene.HOUSING:.0f} cm): with haze right up to a "
                f"point light, the light volpath samples from a scattering point at distance d grows as 1/d² and "
                f"its variance has no bound — the panel would be fireflies."))
    s.claims.append(claim(
        f"A constant fog colour cannot draw the beam: of the light still missing after the fit, "
        f"{100 * v['missing light in the cone']:.0f} % is in the pixels whose ray crosses the spotlight's cone "
        f"(out to φ = {cone_angle():.0f}°, where cos^e φ = {CONE_FRACTION:g}), which are only "
        f"{100 * v['pixels in the cone']:.0f} % of the image: in-scattering lights the haze where the light is.",
        "share of the missing light in the cone > 2 × the cone's share of the pixels",
        {k: v[k] for k in ("missing light in the cone", "pixels in the cone")},
        lambda w: w["missing light in the cone"] > 2 * w["pixels in the cone"],
        otherwise="At this quality the light still missing after the fit is not concentrated in the spotlight's cone."))
    s.values["fog"] = {k: v[k] for k in ("missing", "after fit", "noise", "pixels in the cone",
                                         "missing light in the cone")}


def spec_size(spec) -> tuple[int, int]:
    return mitsuba_scenes.parse_resolution(dict(spec.params)["resolution"])


# -- extinction: Beer–Lambert measured on volpath ----------------------------------------------------------
EXTINCTION_SPP = 32       # volpath's free-flight transmittance is 0 or 1 per sample: pixels are binned by distance
BINS = 12


def haze_path(p: np.ndarray, camera=fog_scene.CAMERA, lamp=fog_scene.LAMP, housing=fog_scene.HOUSING) -> np.ndarray:
    """HxW: the length of haze light crosses to reach the camera from the first hit ``p`` — lamp → p (less the
    lamp's clear housing) plus p → camera; NaN where nothing is hit or the hit is the housing itself."""
    q = np.asarray(p, np.float64)
    to_lamp = np.linalg.norm(q - np.asarray(lamp), axis=2)
    d = np.linalg.norm(q - np.asarray(camera), axis=2) + to_lamp - housing
    return np.where(to_lamp > housing + 1e-3, d, np.nan)


def transmittance_bins(hazy: np.ndarray, clear: np.ndarray, d: np.ndarray, bins: int = BINS) -> dict:
    """Directly lit pixels (clear luminance above 5 % of its 99th percentile) binned by haze length ``d``: the
    ratio of the bins' summed luminances hazy / clear, and σ_t fitted to them through the origin (log T = −σ_t d)."""
    y_h, y_c = metrics.luminance(hazy), metrics.luminance(clear)
    lit = np.isfinite(d) & (y_c > 0.05 * np.percentile(y_c, 99))
    edges = np.quantile(d[lit], np.linspace(0, 1, bins + 1)) if lit.any() else np.linspace(0, 1, bins + 1)
    centres, ratios = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = lit & (d >= lo) & (d <= hi)
        if m.sum() >= 4 and y_c[m].sum() > 0:
            centres.append(float(d[m].mean()))
            ratios.append(float(y_h[m].sum() / y_c[m].sum()))
    x, t = np.array(centres), np.array(ratios)
    ok = t > 0
    sigma = float(-np.sum(x[ok] * np.log(t[ok])) / np.sum(x[ok] ** 2)) if ok.any() else float("nan")
    return {"d": x, "T": t, "sigma_t": sigma}


def _draw_extinction(png, bins: dict, sigma_scene: float) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.2))
    dd = np.linspace(0, max(bins["d"].max(), 1.0) * 1.05, 100)
    ax.plot(dd, np.exp(-sigma_scene * dd), "-", color="0.3", label=f"e^(−σ_t d), σ_t = {sigma_scene:g} /m (the scene)")
    ax.plot(bins["d"], bins["T"], "o", ms=6, label="volpath, absorbing haze / clear air")
    ax.set_xlabel("length of haze the light crosses, d (m): lamp → surface → camera", fontsize=9)
    ax.set_ylabel("transmittance T", fontsize=9)
    ax.set_ylim(0, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    figures.save(fig, png, formats=(), dpi=DPI)     # kept by the store's memo when unchanged


def add_extinction(ctx, s) -> None:
    """The fog scene with a purely absorbing haze (albedo 0) against clear air, both with volpath at max_depth 2
    (direct light only): the ratio per distance bin against e^(−σ_t d)."""
    spec_args = {"long_side": ctx.quality.long_side, "albedo": 0.0, "housing": fog_scene.HOUSING}
    hazy_spec = ctx.spec(SCENE, **spec_args)
    clear_spec = ctx.spec(SCENE, **{**spec_args, "density": 0.0})
    sigma = float(dict(hazy_spec.params).get("density", _default("density")))
    hazy = ctx.render(hazy_spec, "voldepth:2", EXTINCTION_SPP, 3)
    clear = ctx.render(clear_spec, "voldepth:2", EXTINCTION_SPP, 3)
    p, _ = ctx.positions(clear_spec)
    bins = ctx.measured(lambda: transmittance_bins(hazy.image, clear.image, haze_path(p)),
                        dry={"d": np.ones(1), "T": np.ones(1), "sigma_t": sigma})
    png = ctx.path("extinction.png")
    ctx.measured(lambda: _draw_extinction(png, bins, sigma))
    s.figures.append(Figure(
        "extinction", "Extinction: what a haze takes away, e^(−σ_t d), measured on volpath", plot=ctx.rel(png),
        compare=False,
        caption=f"The fog scene with a haze that only absorbs (albedo 0), divided by the same scene in clear air, "
                f"both volpath with direct light only ({EXTINCTION_SPP} spp each). Each point is the lit pixels "
                f"whose light crossed about d metres of haze (lamp to surface to camera, the lamp's clear housing "
                f"left out), summed: light fades as e^(−σ_t d), Beer–Lambert — what local's attenuation computes."))
    s.claims.append(claim(
        f"An object seen through a haze fades as e^(−σ_t d): fitted to volpath's transmittance, σ_t = "
        f"{bins['sigma_t']:.3f} per metre; the scene's haze has {sigma:g}.",
        "σ_t fitted through the origin to log T against d within 3 % of the scene's density",
        {"fitted": bins["sigma_t"], "scene": sigma}, lambda v: abs(v["fitted"] / v["scene"] - 1) < 0.03))


def _default(name: str) -> float:
    return float(next(q["default"] for q in mitsuba_scenes.describe(SCENE)["parameters"] if q["name"] == name))
