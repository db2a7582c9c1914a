"""Section 1's wavelength part: why the sky is blue and the sunset red, from Rayleigh scattering's λ⁻⁴.

Air molecules scatter light with a cross-section ∝ λ⁻⁴ (Rayleigh). The light scattered out of a sunbeam
(what reaches the eye from the sky away from the sun) is the sun's spectrum × λ⁻⁴; the light left in the
beam after a path of ``m`` air masses (at sunset, near the horizon) is the sun's spectrum × exp(−τ(λ) m),
τ(λ) = τ₅₅₀ (λ / 550 nm)⁻⁴. Both are turned into CIE xy, a dominant wavelength (against the sun's own
white: the eye adapts to daylight) and an sRGB swatch by colour-science (:func:`sky_numbers`).
"""

from __future__ import annotations

import functools

import numpy as np

from mitsuba_scenes import spectra

from ..image.plots import pyplot
from . import figures
from .claims import claim

__all__ = ["add", "AIR_MASS_SUNSET", "sky_numbers", "SUN_K", "TAU_550"]

SUN_K = 5778.0          # the sun outside the atmosphere: a black body of this temperature (K)
TAU_550 = 0.0975        # Rayleigh optical depth of the whole atmosphere, straight up, at 550 nm (sea level)
AIR_MASS_SUNSET = 38.0  # air masses along a ray to the sun on the horizon (Kasten & Young 1989: 37.9)


@functools.cache
def _spectra():
    """{name: (wavelengths, values)}: the sun, the light scattered out of its beam, and the light left (constants
    of the module: computed once for the numbers and the plot, on the dry pass and the real one)."""
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    sun = colour.sd_blackbody(SUN_K, spectra.shape())
    lam, s = sun.wavelengths, sun.values
    tau = TAU_550 * (lam / 550.0) ** -4                                   # τ(λ) ∝ λ⁻⁴
    return {"sun": (lam, s), "sky": (lam, s * (lam / 550.0) ** -4),
            "sunset": (lam, s * np.exp(-tau * AIR_MASS_SUNSET))}


@functools.cache
def sky_numbers() -> dict:
    """For the sun, the sky and the sunset: CIE xy, dominant wavelength (nm, against the sun's xy) and a
    displayable sRGB swatch (Y scaled to 1, then divided by its largest channel, clipped to [0, 1]); and the
    ratio of Rayleigh scattering at 450 vs 650 nm."""
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    out = {}
    for name, (lam, values) in _spectra().items():
        XYZ = colour.sd_to_XYZ(colour.SpectralDistribution(values, lam), spectra.cmfs(), method="Integration")
        rgb = colour.XYZ_to_sRGB(XYZ / XYZ[1], apply_cctf_encoding=False)
        rgb = np.clip(rgb / rgb.max(), 0, 1)
        out[name] = {"xy": [float(c) for c in colour.XYZ_to_xy(XYZ)],
                     "swatch": [float(c) for c in colour.cctf_encoding(rgb)]}
    for name in ("sky", "sunset"):
        out[name]["dominant nm"] = float(colour.dominant_wavelength(np.array(out[name]["xy"]),
                                                                      np.array(out["sun"]["xy"]))[0])
    out["ratio 450/650"] = (650.0 / 450.0) ** 4
    return out


def _plot(png, v) -> None:
    """The three spectra (each divided by its peak), drawn in their own colour, and their swatches."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [2.2, 1]})
    labels = {"sun": "sun (5778 K black body)", "sky": "sky: sun × λ⁻⁴ (scattered out)",
              "sunset": f"sunset: sun × exp(−τ(λ)·{AIR_MASS_SUNSET:g}) (left in the beam)"}
    for name, (lam, values) in _spectra().items():
        colour_ = v[name]["swatch"] if name != "sun" else (0.4, 0.4, 0.4)
        a.plot(lam, values / values.max(), lw=2, color=colour_, label=labels[name])
    a.set_xlabel("wavelength λ (nm)", fontsize=10)
    a.set_ylabel("relative power (peak = 1)", fontsize=10)
    a.grid(True, alpha=0.3)
    a.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, frameon=False)
    for i, name in enumerate(("sun", "sky", "sunset")):
        b.add_patch(plt.Rectangle((i * 1.1, 0), 1, 1, color=v[name]["swatch"]))
        text = name if name == "sun" else f"{name}\n{v[name]['dominant nm']:.0f} nm"
        b.text(i * 1.1 + 0.5, -0.08, text, ha="center", va="top", fontsize=9)
    b.set_xlim(-0.05, 3.25)
    b.set_ylim(-0.45, 1.05)
    b.set_aspect("equal")
    b.axis("off")
    b.set_title("their colours (sRGB; dominant wavelength)", fontsize=9)
    figures.save(fig, png)


def add(ctx, s) -> None:
    """The sky's and the sunset's colour from the sun's spectrum and λ⁻⁴: a plot with swatches, two claims."""
    v = sky_numbers()         # from the spectra alone, no render: the dry pass computes it too
    s.values["sky colour"] = v
    png = ctx.path("sky-colour.png")
    ctx.measured(lambda: _plot(png, v))
    sky, sunset = v["sky"], v["sunset"]
    s.figures.append(figures.plot_figure(
        ctx, "sky-colour", "Why the sky is blue and the sunset red: Rayleigh scattering ∝ λ⁻⁴", png,
        alt="Left: three spectra against wavelength, each divided by its peak: the sun (a 5778 K black body), the "
            "sky (the sun times λ to the minus four, peaking in the blue) and the sunset (the sun after 38 air "
            "masses, rising towards the red). Right: their colours as swatches: white, blue, orange.",
        caption=f"Air scatters blue light {v['ratio 450/650']:.1f}× as strongly as red ((650/450)⁴ at 450 vs "
                f"650 nm). The light scattered out of the sunbeam, the sky, is blue (dominant wavelength "
                f"{sky['dominant nm']:.0f} nm, xy = {sky['xy'][0]:.3f}, {sky['xy'][1]:.3f}); the light left in "
                f"the beam after {AIR_MASS_SUNSET:g} air masses (the sun on the horizon, τ₅₅₀ = {TAU_550:g} "
                f"straight up) is orange (dominant wavelength {sunset['dominant nm']:.0f} nm, xy = "
                f"{sunset['xy'][0]:.3f}, {sunset['xy'][1]:.3f}). Dust and droplets, not modelled here, redden it "
                "further. Our renderers use RGB and no participating air: neither colour appears in our scenes."))
    s.claims.append(claim(
        f"The sky is blue: the sun's light times λ⁻⁴ has a dominant wavelength of {sky['dominant nm']:.0f} nm.",
        "sky's dominant wavelength in 450–495 nm (blue), scattering ratio 450/650 nm ≈ 4.4",
        {"dominant nm": sky["dominant nm"], "ratio": v["ratio 450/650"]},
        lambda x: 450 <= x["dominant nm"] <= 495 and abs(x["ratio"] - 4.36) < 0.05))
    s.claims.append(claim(
        f"The sunset is orange-red: what is left of the sun's light after {AIR_MASS_SUNSET:g} air masses has a "
        f"dominant wavelength of {sunset['dominant nm']:.0f} nm.",
        "sunset's dominant wavelength in 585–650 nm (orange to red), its x > the sun's + 0.2",
        {"dominant nm": sunset["dominant nm"], "x": float(sunset["xy"][0]), "sun x": float(v["sun"]["xy"][0])},
        lambda x: 585 <= x["dominant nm"] <= 650 and x["x"] > x["sun x"] + 0.2))
