"""Section 1. Light meets matter: absorption, reflection, refraction — and diffraction, which rays cannot do."""

from __future__ import annotations

import numpy as np

import mitsuba_scenes
from local_shading.errors import InputError

from ..studies import spectral
from . import figures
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
                  ("single slit (Fraunhofer)", svg(r"I(\theta) = I_0\,\mathrm{sinc}^2\!\left(\frac{\pi a \sin\theta}{\lambda}\right)"))]

    # absorption: the apple under three lights, local illumination (the colour is the light times k_d)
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
    s.claims.append(claim(
        "Under red-free light the ball has no red left and turns dark: it absorbs most of the green and blue it gets "
        "(what remains is its small white highlight).",
        "ball R under red-free light < 1 % of under white, and its luminance < 1/3 of under white",
        {"R red-free": red_free[0], "R white": white[0],
         "Y red-free": lum(renders[1][1].image, apple), "Y white": lum(renders[0][1].image, apple)},
        lambda v: v["R red-free"] < 0.01 * v["R white"] and v["Y red-free"] < v["Y white"] / 3))
    s.values["apple_rgb_white"] = white.tolist()
    s.values["apple_rgb_red_free"] = red_free.tolist()

    # reflection and refraction: the mirror and glass balls without and with recursion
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

    # diffraction: the FFT of a 20 µm slit at 550 nm
    sin_theta, intensity, first, expected = diffraction()
    keep = np.abs(sin_theta) < 4 * expected
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt     # heavy (~0.4 s to import): only when a figure is drawn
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
    png = ctx.path("diffraction.png")
    if not ctx.dry:
        figures.save(fig, png)
    else:
        plt.close(fig)
    s.figures.append(Figure("diffraction", "Diffraction by a slit (wave optics, computed with numpy's FFT)",
                            plot=ctx.rel(png), plot_svg=ctx.rel(png.with_suffix(".svg")), compare=False,
                            caption=f"First dark fringe at sin θ = {fmt(first, 4)} measured, λ/a = {fmt(expected, 4)}. "
                                    "Rays travel straight between surfaces: neither method can render this."))
    s.claims.append(claim(
        "The FFT puts the first dark fringe where the wave formula says, sin θ = λ/a.",
        "|measured − λ/a| < 2 % of λ/a", {"measured": first, "λ/a": expected},
        lambda v: abs(v["measured"] - v["λ/a"]) < 0.02 * v["λ/a"]))
    s.numbers = [("first minimum (FFT)", fmt(first, 4), "sin θ"), ("λ/a", fmt(expected, 4), "sin θ")]
    s.commands = [command("render apple --method local --set light_colour=0,1,1 -o apple-red-free.exr"),
                  command("compare mirror-and-glass --methods local,whitted")]
    if "why-red" in mitsuba_scenes.names():
        _why_red(ctx, s)
    return s


def _why_red(ctx, s) -> None:
    """Absorption with real spectra: the apple's colour under each lamp, from colour-science's
    spectra, and the why-red scene rendered wavelength by wavelength under daylight and sodium light."""
    rows = spectral.surface_under("apple", ("D65", "A", "FL2", "HP1", "LPS"))
    chroma = {r["illuminant"]: r["chroma"] for r in rows}
    s.numbers += [(f"apple under {r['illuminant']}", f"C* {r['chroma']:.1f}, h {r['hue']:.0f}°",
                   "CIELAB chroma and hue, white ball under the same lamp as white") for r in rows]
    s.claims.append(claim(
        "Under a low-pressure sodium lamp (one line at 589 nm) the apple is no longer red: there is no red light "
        "to reflect, and its chroma falls to a fraction of its value in daylight.",
        "chroma C* under LPS < 40 % of under D65 (from the spectra)", {"LPS": chroma["LPS"], "D65": chroma["D65"]},
        lambda v: v["LPS"] < 0.4 * v["D65"]))
    if ctx.dry:
        return
    panels = []
    try:
        for lamp in ("D65", "A", "LPS"):
            with spectral.in_variant(spectral.plugins.spectral_variant()):
                r = ctx.store.render(ctx.spec("why-red", illuminant=lamp), "local", ctx.quality.spp * 4, 0)
            panels.append(panel(ctx, f"why-red-{lamp}", r, f"spectral, {lamp}"))
    except InputError as exc:
        s.notes.append(f"The spectral renders of why-red are not shown: {exc}")
        return
    order = ball_order(ctx, ctx.spec("why-red"))
    s.values["why_red_order"] = order
    s.figures.append(Figure("why-red", "why-red rendered wavelength by wavelength (local, spectral variant)", panels,
                            caption=ball_caption(order)))
    s.commands.append(command("render why-red --spectral --set illuminant=LPS -o sodium.exr"))


def ball_order(ctx, spec) -> list:
    """The balls of ``spec`` (why-red) from left to right in its image: each sphere of the scene's own dict
    found in the first-hit positions, ordered by its pixels' mean column."""
    params = {k: v for k, v in dict(spec.params).items() if k != "resolution"}
    spheres = {name: d for name, d in mitsuba_scenes.build("why-red", **params).items()
               if isinstance(d, dict) and d.get("type") == "sphere"}
    p, _ = ctx.positions(spec)
    columns = {}
    for name, d in spheres.items():
        rows, cols = np.nonzero(ball(p, d["center"], d["radius"]))
        columns[name] = float(cols.mean()) if cols.size else float("inf")
    return sorted(columns, key=columns.get)


def ball_caption(order: list) -> str:
    """The why-red figure's caption, positions from ``order`` (left to right)."""
    index = order.index("red")
    place = {0: "on the left", len(order) - 1: "on the right"}.get(index, "in the middle" if len(order) == 3 else
                                                                     f"{index + 1}. from the left")
    return (f"Left to right: the {', '.join(order[:-1])} and {order[-1]} balls (the red ball is {place}), under "
            "daylight, incandescent light and low-pressure sodium light.")
