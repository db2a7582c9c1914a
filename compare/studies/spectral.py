r"""Wavelength: RGB against spectral rendering, measured ("why does red look red?").

- :func:`add_spectral_argument` / :func:`configure`: ``--spectral`` on a subcommand switches the
  process to Mitsuba's spectral variant (``llvm_ad_spectral``; ``scalar_spectral`` on the scalar
  fallback), as ``LIGHTGAP_VARIANT=llvm_ad_spectral`` does at start-up.
- :func:`in_variant`: a context that renders in another variant and switches back.
- :func:`surface_under`: (a) a reflectance's colour under each lamp, from the spectra alone
  (colour-science): its CIELAB chroma C*ab against the white ball under the same lamp — the
  apple under low-pressure sodium has none left: it is no longer red.
- :func:`rgb_vs_spectral`: (b) the same scene rendered in RGB (Mitsuba converts each spectrum
  to one RGB triple; reflectances as seen under D65) and spectrally, ΔE2000 per pixel and mean:
  near zero under D65, large under A and the fluorescent lamps (per ball, from mean colours,
  next to the spectral render's own noise).
- :func:`metamerism`: (c) a reflectance and its metamer (colour's spectral upsampling,
  :func:`mitsuba_scenes.spectra.metamer`): ΔE2000 between them under D65 (≈ 0) and under A.

Examples
--------
>>> from compare.studies import spectral
>>> [row["chroma"] > 2 for row in spectral.surface_under("apple", ["D65", "LPS"])]   # red, then grey
[True, False]

``rgb_vs_spectral("A", resolution=(48, 24), spp=64)`` renders in both variants (a few seconds).
"""

from __future__ import annotations

import contextlib

import drjit as dr
import mitsuba as mi
import numpy as np

import mitsuba_scenes
from local_shading import plugins
from mitsuba_scenes import spectra

from .. import metrics
from ..engine.render import render
from ..image.display import encode
from ..image.plots import save_figure as _save_figure

__all__ = ["add_spectral_argument", "ball_masks", "configure", "gap_png", "in_variant", "metamerism",
           "render_both", "rgb_variant", "rgb_vs_spectral", "surface_under"]


def add_spectral_argument(parser) -> None:
    """``--spectral``: render in Mitsuba's spectral variant instead of RGB."""
    parser.add_argument("--spectral", action="store_true",
                        help="render wavelength by wavelength (Mitsuba's llvm_ad_spectral variant)")


def configure(args) -> str | None:
    """Switch to the spectral variant if ``args.spectral``; returns the variant switched to."""
    if getattr(args, "spectral", False):
        variant = plugins.spectral_variant()
        plugins.use_variant(variant)
        return variant
    return None


@contextlib.contextmanager
def in_variant(variant: str):
    """Run the body in Mitsuba variant ``variant`` (plugins re-registered), then switch back."""
    previous = mi.variant()
    plugins.use_variant(variant)
    try:
        yield variant
    finally:
        plugins.use_variant(previous)


def rgb_variant() -> str:
    return "llvm_ad_rgb" if mi.variant().startswith("llvm") else "scalar_rgb"


def _lab(xyz, white_xyz):
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    return colour.XYZ_to_Lab(xyz, colour.XYZ_to_xy(white_xyz))


def surface_under(surface: str = "apple", illuminants=("D65", "A", "FL2", "FL11", "HP1", "LPS"),
                  white: str = "white-95") -> list[dict]:
    """The colour of ``surface`` under each lamp, from the spectra (no rendering).

    The eye adapts to the lamp, so the colour is CIELAB with the white ball under the same
    lamp as the white point (colour's ``XYZ_to_Lab``).

    Returns
    -------
    list of dict ``{"illuminant", "xy", "white_xy", "L", "a", "b", "chroma", "hue"}``; chroma
    C*ab = √(a*² + b*²) is how coloured it looks (0: grey), hue h_ab in degrees (red ≈ 0–40).
    """
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    rows = []
    for name in illuminants:
        lamp = spectra.illuminant(name)
        xyz, white_xyz = spectra.xyz(spectra.reflectance(surface), lamp), \
            spectra.xyz(spectra.reflectance(white), lamp)
        lab = _lab(xyz, white_xyz)
        lch = colour.Lab_to_LCHab(lab)
        rows.append({"illuminant": name, "xy": colour.XYZ_to_xy(xyz).tolist(),
                     "white_xy": colour.XYZ_to_xy(white_xyz).tolist(),
                     "L": float(lab[0]), "a": float(lab[1]), "b": float(lab[2]),
                     "chroma": float(lch[1]), "hue": float(lch[2])})
    return rows


def metamerism(surface: str = "apple", illuminants=("D65", "A", "FL2", "FL11")) -> list[dict]:
    """ΔE2000 between ``surface`` and its metamer under D65, per lamp, from the spectra.

    Returns
    -------
    list of dict ``{"illuminant", "delta_e"}`` (CIEDE2000, white point: a perfect white under
    the same lamp).
    """
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    original, twin = spectra.reflectance(surface), spectra.metamer(surface, "D65")
    rows = []
    for name in illuminants:
        lamp = spectra.illuminant(name)
        white = spectra.xyz(colour.sd_ones(spectra.shape()), lamp)
        de = colour.delta_E(_lab(spectra.xyz(original, lamp), white), _lab(spectra.xyz(twin, lamp), white),
                            method="CIE 2000")
        rows.append({"illuminant": name, "delta_e": float(de)})
    return rows


def render_both(scene: str = "why-red", method: str = "local", spp: int = 64, seed: int = 0,
                store=None, **params) -> dict:
    """``scene`` rendered in the RGB and in the spectral variant (same seed), through ``store``
    if given; the process's variant is restored. Returns {"rgb": Render, "spectral": Render}."""

    def one(variant):
        with in_variant(variant):
            if store is not None:
                return store.render(scene, method, spp, seed, **params)
            return render(scene, method, spp, seed, **params)

    return {"rgb": one(rgb_variant()), "spectral": one(plugins.spectral_variant())}


def ball_masks(**params) -> dict:
    """{ball name: HxW bool} of the ``why-red`` scene: pixels whose centre sees that ball."""
    scene_dict = mitsuba_scenes.build("why-red", **params)
    scene = mitsuba_scenes.load_dict(scene_dict)
    width, height = scene.sensors()[0].film().crop_size()
    index = dr.arange(mi.UInt32, width * height)
    uv = mi.Point2f((mi.Float(index % width) + 0.5) / width, (mi.Float(index // width) + 0.5) / height)
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.5, uv, mi.Point2f(0.5))
    si = scene.ray_intersect(ray)
    p = np.array(si.p).T.reshape(height, width, 3) if dr.is_jit_v(mi.Float) else None
    valid = np.array(si.is_valid()).reshape(height, width)
    out = {}
    for name, shape in scene_dict.items():
        if isinstance(shape, dict) and shape.get("type") == "sphere":
            distance = np.linalg.norm(p - np.asarray(shape["center"]), axis=2)
            out[name] = valid & (distance < shape["radius"] * 1.001)
    return out


def _mean_lab(image, mask):
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    rgb = np.clip(image[mask].mean(axis=0).astype(np.float64), 0, 1)
    return colour.XYZ_to_Lab(colour.RGB_to_XYZ(rgb, "sRGB"))


def rgb_vs_spectral(illuminant: str, surface: str = "apple", resolution=(48, 24), spp: int = 64,
                    method: str = "local", store=None, strength: float = 1.0, seed: int = 0) -> dict:
    """(b) The RGB-vs-spectral gap on ``why-red`` under ``illuminant``.

    Per pixel, ΔE2000 is dominated by the spectral render's colour noise (its wavelengths are
    random), so the gap is also given per ball, from each ball's mean colour, where the noise
    averages out; ``noise`` is the same measure between two spectral renders of different seeds
    (what ΔE a perfect RGB render would still show). ``strength`` keeps the white ball below 1,
    so that ΔE2000 (on display-clipped colours) measures colour, not clipping.

    Returns
    -------
    dict ``{"illuminant", "mean_delta_e", "balls": {name: ΔE2000}, "noise": {name: ΔE2000},
    "map" (HxW ΔE2000), "rgb", "spectral"}`` (images HxWx3).
    """
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    params = dict(illuminant=illuminant, surface=surface, resolution=resolution, strength=strength)
    both = render_both("why-red", method, spp, seed, store=store, **params)
    rgb, spec = both["rgb"].image, both["spectral"].image
    with in_variant(plugins.spectral_variant()):
        again = (store.render if store is not None else render)("why-red", method, spp, seed + 1, **params).image
    masks = ball_masks(**params)
    balls, noise = {}, {}
    for name, mask in masks.items():
        reference = _mean_lab(spec, mask)
        balls[name] = float(colour.delta_E(reference, _mean_lab(rgb, mask), method="CIE 2000"))
        noise[name] = float(colour.delta_E(reference, _mean_lab(again, mask), method="CIE 2000"))
    delta = metrics.delta_e2000_map(spec, rgb)
    return {"illuminant": illuminant, "mean_delta_e": float(np.mean(delta)), "balls": balls,
            "noise": noise, "map": delta, "rgb": rgb, "spectral": spec}


def gap_png(path, result: dict):
    """Figure of :func:`rgb_vs_spectral`: RGB render, spectral render, ΔE2000 map."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt     # heavy (~0.4 s to import): only when a figure is drawn
    fig, axes = plt.subplots(1, 3, figsize=(10, 2.4))
    for ax, image, title in ((axes[0], result["rgb"], "RGB"), (axes[1], result["spectral"], "spectral")):
        ax.imshow(encode(image), interpolation="nearest")
        ax.set_title(f"{title}, {result['illuminant']}", fontsize=9)
        ax.axis("off")
    im = axes[2].imshow(result["map"], cmap="viridis", vmin=0, interpolation="nearest")
    axes[2].set_title(f"ΔE2000, mean {result['mean_delta_e']:.2f}", fontsize=9)
    axes[2].axis("off")
    fig.colorbar(im, ax=axes[2], fraction=0.046, pad=0.04)
    return _save_figure(fig, path)
