"""Section 1. Light meets matter: absorption, reflection, refraction — and diffraction, which rays cannot do."""

from __future__ import annotations

import numpy as np

import mitsuba_scenes

from ..image.plots import pyplot
from . import dispersion, figures, wavelength
from .claims import claim, fmt
from .common import ball, command, label, lum, panel, rgb
from .formulas import svg
from .model import Figure, Section

__all__ = ["APPLE", "build", "diffraction", "GLASS", "LIGHTS", "MIRROR"]

APPLE = ((0.0, 0.6, 0.0), 0.6)
MIRROR = ((-1.0, 0.8, 0.0), 0.8)
GLASS = ((1.0, 0.8, 0.4), 0.8)
LIGHTS = (("white light", (1.0, 1.0, 1.0)), ("red-free light", (0.0, 1.0, 1.0)), ("red light", (1.0, 0.15, 0.15)))


def diffraction(width_um: float = 20.0, wavelength_nm: float = 550.0, n: int = 1 << 14, field_mm: float = 4.0):
    """Fraunhofer pattern of a single slit by numpy's FFT: the far field is the aperture's Fourier
    transform. Returns (sin θ, intensity / peak, first minimum measured, first minimum λ/a)."""
    x = (np.arange(n) - n / 2) * (field_mm * 1e-3 / n)          # metres across the aperture plane
    aperture = (np.abs(x) <= width_um * 1e-6 / 2).astype(float)
    field = np.fft.fftshift(np.fft.fft(np.fft.ifftshift(aperture)))
    intensity = np.abs(field) ** 2
    intensity /= intensity.max()
    spatial_frequency = np.fft.fftshift(np.fft.fftfreq(n, d=x[1] - x[0]))   # cycles per metre
    sin_theta = spatial_frequency * wavelength_nm * 1e-9                     # f = sin θ / λ
    right = sin_theta > 0
    s, i = sin_theta[right], intensity[right]
    first = s[np.argmax((i[1:-1] < i[:-2]) & (i[1:-1] <= i[2:])) + 1]        # first local minimum
    return sin_theta, intensity, float(first), wavelength_nm * 1e-9 / (width_um * 1e-6)


def build(ctx) -> Section:
    s = Section("light-meets-matter", 1, "Light meets matter: absorption, reflection, refraction, diffraction", [
        "A surface absorbs some wavelengths and reflects the rest: a red apple reflects red and absorbs "
        "green and blue, so under light with no red in it, it turns dark.",
        "A mirror reflects at the angle it is hit (θ_r = θ_i); glass bends light by Snell's law. Both are "
        "rays, which ray tracing follows.",
        "Diffraction is wave optics: light spreads behind a slit. Neither ray casting nor path tracing can "
        "produce it — the figure is computed from the wave equation's far-field solution, not rendered."])
    s.formulas = [("law of reflection", svg(r"\theta_r = \theta_i")),
                  ("Snell's law", svg(r"n_1 \sin\theta_1 = n_2 \sin\theta_2")),
                  ("dispersion (Sellmeier)", svg(r"n^2(\lambda) = 1 + \sum_i \frac{B_i\,\lambda^2}{\lambda^2 - C_i}")),
                  ("single slit (Fraunhofer)", svg(r"I(\theta) = I_0\,\mathrm{sinc}^2\!\left(\frac{\pi a \sin\theta}{\lambda}\right)"))]

    _absorption(ctx, s)
    _reflection(ctx, s)
    s.claims.append(dispersion.dispersion_claim())
    _diffraction(ctx, s)
    s.commands = [command("render apple --method local --set light_colour=0,1,1 -o apple-red-free.exr"),
                  command("compare mirror-and-glass --methods local,whitted")]
    if "why-red" in mitsuba_scenes.names():
        wavelength.add(ctx, s)
    return s


def _brightest(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """RGB of the brightest pixel (by the sum of its channels) inside ``mask``; NaN where the mask is empty."""
    if not np.any(mask):
        return np.full(3, np.nan)
    pixels = image[mask].astype(np.float64)
    return pixels[np.argmax(pixels.sum(axis=1))]


def _absorption(ctx, s) -> None:
    """The apple under three lights, local illumination (the colour is the light times k_d)."""
    p, _ = ctx.positions("apple")
    apple = ball(p, *APPLE)
    renders = [(name, ctx.render("apple", "local", light_colour=list(c))) for name, c in LIGHTS]
    s.figures.append(Figure("apple-lights", "The red ball under white, red-free and red light (local)",
                            [panel(ctx, f"apple-{i}", r, name) for i, (name, r) in enumerate(renders)]))
    white, red_free = rgb(renders[0][1].image, apple), rgb(renders[1][1].image, apple)
    s.claims.append(claim(
        "Under white light the ball is red: its red channel is several times its green.",
        "ball R > 4 × ball G under white light", {"ball R": white[0], "ball G": white[1]},
        lambda v: v["ball R"] > 4 * v["ball G"]))
    highlight = _brightest(renders[1][1].image, apple)
    s.claims.append(claim(
        "Under red-free light the ball has no red left and turns dark: it absorbs most of the green and blue it gets "
        "(what remains is its small highlight, in the light's own colour: cyan, green and blue without red).",
        "ball R under red-free light < 1 % of under white, and its luminance < 1/3 of under white; its brightest "
        "pixel's R < 10 % of its G and of its B",
        {"R red-free": red_free[0], "R white": white[0],
         "Y red-free": lum(renders[1][1].image, apple), "Y white": lum(renders[0][1].image, apple),
         "highlight R": highlight[0], "highlight G": highlight[1], "highlight B": highlight[2]},
        lambda v: v["R red-free"] < 0.01 * v["R white"] and v["Y red-free"] < v["Y white"] / 3
        and v["highlight R"] < 0.1 * min(v["highlight G"], v["highlight B"])))
    s.values["apple_rgb_white"] = white.tolist()
    s.values["apple_rgb_red_free"] = red_free.tolist()


def _reflection(ctx, s) -> None:
    """Reflection and refraction: the mirror and glass balls without and with recursion."""
    local, whitted = ctx.render("mirror-and-glass", "local"), ctx.render("mirror-and-glass", "whitted")
    p, _ = ctx.positions("mirror-and-glass")
    mirror = ball(p, *MIRROR)
    s.figures.append(Figure("mirror-glass", "A mirror ball (left) and a glass ball (right)",
                            [panel(ctx, "mirror-local", local, label("local")),
                             panel(ctx, "mirror-whitted", whitted, label("whitted"))]))
    s.claims.append(claim(
        "Ray casting alone shows the mirror ball black; following the reflected ray (Whitted) shows the room in it.",
        "mirror-ball luminance under local < 5 % of Whitted's",
        {"local": lum(local.image, mirror), "whitted": lum(whitted.image, mirror)},
        lambda v: v["local"] < 0.05 * v["whitted"]))


def _diffraction(ctx, s) -> None:
    """Diffraction: the FFT of a 20 µm slit at 550 nm, against the sinc² formula."""
    sin_theta, intensity, first, expected = diffraction()
    png = ctx.path("diffraction.png")
    ctx.measured(lambda: _draw_diffraction(png, sin_theta, intensity, expected))
    s.figures.append(figures.plot_figure(
        ctx, "diffraction", "Diffraction by a slit (wave optics, computed with numpy's FFT)", png,
        caption=f"First dark fringe at sin θ = {fmt(first, 4)} measured, λ/a = {fmt(expected, 4)}. "
                "Rays travel straight between surfaces: neither method can render this."))
    s.claims.append(claim(
        "The FFT puts the first dark fringe where the wave formula says, sin θ = λ/a.",
        "|measured − λ/a| < 2 % of λ/a", {"measured": first, "λ/a": expected},
        lambda v: abs(v["measured"] - v["λ/a"]) < 0.02 * v["λ/a"]))
    s.numbers = [("first minimum (FFT)", fmt(first, 4), "sin θ"), ("λ/a", fmt(expected, 4), "sin θ")]


def _draw_diffraction(png, sin_theta, intensity, expected) -> None:
    """The slit's far field against sinc², and the fringe pattern as a far screen shows it."""
    keep = np.abs(sin_theta) < 4 * expected
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    a.plot(sin_theta[keep], intensity[keep], label="|FFT(slit)|²")
    a.plot(sin_theta[keep], np.sinc(sin_theta[keep] / expected) ** 2, "--", color="0.3", label="sinc²(a sin θ/λ)")
    a.axvline(expected, color="r", lw=0.8)
    a.set_xlabel("sin θ (slit a = 20 µm, λ = 550 nm)")
    a.set_ylabel("intensity / peak")
    a.legend(fontsize=8)
    a.set_title("WAVE OPTICS: not produced by ray casting or path tracing", fontsize=9, color="#a00")
    band = np.tile(np.clip(intensity[keep] * 4, 0, 1), (40, 1))
    b.imshow(band, cmap="gray", aspect="auto", extent=[sin_theta[keep][0], sin_theta[keep][-1], 0, 1],
             interpolation="nearest")
    b.set_yticks([])
    b.set_xlabel("sin θ: the pattern on a far screen (brightness ×4)")
    figures.save(fig, png)
