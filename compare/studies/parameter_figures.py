r"""Figures for the lecture's three lighting parameters, each with the sentence its numbers support.

- :func:`camera_response`: "the same radiance, three photographs" — the furnace (every image white
  under ``clip`` at 0 EV) under three exposures × two tone curves, and the perceived gap between
  local and global after each tone curve (FLIP-LDR) next to HDR-FLIP.
- :func:`wavelength`: the RGB-vs-spectral gap on ``why-red`` under D65, A and FL2, the apple's
  colour under each lamp and the metameric pair.
- :func:`attenuation`: ``local`` (Beer–Lambert only), ``local`` + the fitted fog colour and
  ``volpath`` on the ``fog`` scene, with the in-scattered light local misses as its own map.

Each returns ``{"files": [...], "sentence": str, ...numbers}``; the sentence is formatted from
the numbers returned next to it, so a caption never says more than was measured.

Examples
--------
``parameter_figures.camera_response("reports/camera", resolution=32)`` renders the furnace with
``local`` and ``path`` and returns ``{"files", "sentence", "auto_exposure", "rows"}``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import metrics
from ..engine.render import render
from ..image import display
from ..image.io import write_png
from ..image.plots import save_figure
from . import fog_fit, spectral

__all__ = ["attenuation", "camera_response", "SENTENCE_CAMERA", "wavelength"]

SENTENCE_CAMERA = ("The same radiance, {count} photographs: the furnace's path-traced image under {evs} EV "
                   "and the {curves} curves. Clipped at 0 EV local and global are both white (FLIP-LDR "
                   "{clip_flip:.3f}), although the global image holds {ratio:.2f}× the light (HDR-FLIP "
                   "{hdr_flip:.3f}); at the exposure chosen for it ({auto:+.2f} EV) the {best} curve shows "
                   "a FLIP-LDR of {best_flip:.3f}.")


def camera_response(out_dir, store=None, resolution=32, spp: int = 16, ref_spp: int = 128,
                    exposures=(-2.0, -1.0, 0.0), tonemaps=("clip", "aces")) -> dict:
    """The furnace through the camera response; see the module doc.

    Returns
    -------
    dict ``{"files", "sentence", "auto_exposure", "rows"}``; ``rows`` as
    :func:`compare.metrics.flip_after_display` (local against path, each tone curve at 0 EV and
    at the auto exposure, then HDR-FLIP).
    """
    out = Path(out_dir)
    draw = store.render if store is not None else render
    reference = draw("furnace", "path", ref_spp, 1, resolution=resolution).image
    local = draw("furnace", "local", spp, 0, resolution=resolution).image
    auto = display.auto_exposure(reference)
    figure = display.photographs_png(out / "furnace_photographs.png", reference, exposures, tonemaps)
    shown = [display.Display(0.0, c) for c in display.TONEMAPS] + \
        [display.Display(auto, c) for c in display.TONEMAPS]
    rows = metrics.flip_after_display(reference, local, shown)
    at_auto = [r for r in rows[:-1] if r["exposure"] == auto]
    best = max(at_auto, key=lambda r: r["flip_ldr"])
    sentence = SENTENCE_CAMERA.format(
        count=len(exposures), evs=", ".join(f"{e:+g}" for e in exposures), curves=" and ".join(tonemaps),
        clip_flip=rows[0]["flip_ldr"], ratio=float(reference.mean() / max(local.mean(), 1e-12)),
        hdr_flip=rows[-1]["flip_hdr"], auto=auto, best=best["tonemap"], best_flip=best["flip_ldr"])
    return {"files": [figure], "sentence": sentence, "auto_exposure": auto, "rows": rows}


def wavelength(out_dir, store=None, resolution=(48, 24), spp: int = 64, illuminants=("D65", "A", "FL2")) -> dict:
    """The RGB-vs-spectral gap under each lamp, the apple's colour, the metamers; see the module doc."""
    out = Path(out_dir)
    files, gaps = [], {}
    for name in illuminants:
        result = spectral.rgb_vs_spectral(name, resolution=resolution, spp=spp, store=store)
        files.append(spectral.gap_png(out / f"rgb_vs_spectral_{name}.png", result))
        gaps[name] = {"red": result["balls"]["red"], "noise": result["noise"]["red"],
                      "mean": result["mean_delta_e"]}
    apple = {r["illuminant"]: r for r in spectral.surface_under("apple", ("D65", "A", "LPS"))}
    metamers = {r["illuminant"]: r["delta_e"] for r in spectral.metamerism("apple", ("D65", "A"))}
    gap_text = ", ".join(f"{n} {g['red']:.1f}" for n, g in gaps.items())
    sentence = (f"The red ball's colour difference between the RGB and the spectral render (ΔE2000 of its "
                f"mean colour): {gap_text} (the spectral render's own noise: {max(g['noise'] for g in gaps.values()):.1f}). "
                f"Under low-pressure sodium the apple keeps a chroma of {apple['LPS']['chroma']:.1f} "
                f"(D65: {apple['D65']['chroma']:.0f}): it is no longer red. Its metamer matches it under D65 "
                f"(ΔE2000 {metamers['D65']:.2f}) and differs under A ({metamers['A']:.1f}).")
    return {"files": files, "sentence": sentence, "gaps": gaps, "apple": apple, "metamers": metamers}


def attenuation(out_dir, store=None, resolution=48, spp: int = 4, ref_spp: int = 256, **scene_params) -> dict:
    """Local with attenuation, local + fitted fog, volpath, and the missing in-scattered light."""
    import matplotlib.pyplot as plt     # heavy (~0.4 s to import): only when a figure is drawn
    out = Path(out_dir)
    result = fog_fit.run("fog", resolution=resolution, spp=spp, ref_spp=ref_spp, store=store, **scene_params)
    fig, axes = plt.subplots(1, 4, figsize=(11, 2.9))
    panels = (("local: attenuation only", result["local"]),
              ("local + fog colour (fitted)", result["local_fog"]),
              ("volpath", result["reference"]))
    for ax, (title, image) in zip(axes, panels):
        ax.imshow(display.encode(image), interpolation="nearest")
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    missing = result["missing_after_fit"].mean(axis=2)
    im = axes[3].imshow(missing, cmap="viridis", vmin=0, interpolation="nearest")
    axes[3].set_title("missing after the fit", fontsize=9)
    axes[3].axis("off")
    fig.colorbar(im, ax=axes[3], fraction=0.046, pad=0.04)
    files = [save_figure(fig, out / "fog.png"),
             write_png(out / "fog_missing.png", result["missing"], shown=display.Display(0.0, "reinhard"))]
    colour = ", ".join(f"{c:.3f}" for c in result["fog_colour"])
    sentence = (f"Local attenuation alone misses {100 * result['missing_energy']:.0f} % of volpath's light: what "
                f"the haze scatters towards the camera. The best constant fog colour ({colour}) brings that to "
                f"{100 * result['missing_energy_after_fit']:.0f} %; what remains is where the light is — the "
                f"lit cone and the glow around the lamp.")
    return {"files": files, "sentence": sentence,
            **{k: v for k, v in result.items() if not isinstance(v, np.ndarray)}}
