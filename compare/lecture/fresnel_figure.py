"""Part of section 3: Fresnel reflectance F(θ) and total internal reflection, computed with Mitsuba's ``mi.fresnel``.

Whitted weighs the reflected ray by F and the refracted ray by 1 − F. For glass (n = 1.5) F is 4 % at normal
incidence and rises to 1 at grazing angles; leaving glass, Snell's law has no solution beyond the critical angle
θ_c = arcsin(1/n), so all the light is reflected (total internal reflection, F = 1).
"""

from __future__ import annotations

import math
from pathlib import Path

import mitsuba as mi
import numpy as np

from ..image.plots import pyplot
from .claims import claim, fmt
from .figures import plot_figure, save

__all__ = ["add", "curves", "plot", "N_GLASS"]

N_GLASS = 1.5


def _fresnel(cos_theta: np.ndarray, eta: float) -> np.ndarray:
    """Mitsuba's unpolarized dielectric Fresnel reflectance at each cosine (eta = n_transmitted / n_incident)."""
    if mi.variant().startswith("scalar"):
        return np.array([float(mi.fresnel(float(c), eta)[0]) for c in cos_theta])
    return np.array(mi.fresnel(mi.Float(np.asarray(cos_theta, np.float32)), eta)[0], np.float64)


def curves(n: float = N_GLASS, count: int = 901) -> dict:
    """θ in degrees (0…90) and F entering glass (air → n) and leaving it (n → air), and θ_c = arcsin(1/n)."""
    theta = np.linspace(0.0, 90.0, count)
    cos = np.cos(np.radians(theta))
    return {"theta": theta, "entering": _fresnel(cos, n), "leaving": _fresnel(cos, 1.0 / n),
            "critical": math.degrees(math.asin(1.0 / n))}


def plot(png: Path, n: float = N_GLASS) -> dict:
    """The two curves F(θ), the critical angle marked; returns :func:`curves`' numbers."""
    c = curves(n)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.plot(c["theta"], c["entering"], color="#2060c0", label=f"entering glass (air → n = {n:g})")
    ax.plot(c["theta"], c["leaving"], color="#c03030", label=f"leaving glass (n = {n:g} → air)")
    ax.axvline(c["critical"], color="0.5", ls="--", lw=1)
    ax.text(c["critical"] + 1, 0.55, f"critical angle\nθ_c = arcsin(1/{n:g}) = {c['critical']:.1f}°\n"
            "beyond it: total internal\nreflection, F = 1", fontsize=8)
    ax.set_xlabel("angle of incidence θ (degrees from the normal)")
    ax.set_ylabel("reflected fraction F (refracted: 1 − F)")
    ax.set_xlim(0, 90)
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Fresnel reflectance of glass (Mitsuba's mi.fresnel)", fontsize=9)
    save(fig, png)
    return c


def add(ctx, s) -> None:
    """The Fresnel figure, its claim, and the answer to 'what is total internal reflection' in section ``s``."""
    png = ctx.path("fresnel.png")
    c = ctx.measured(lambda: plot(png), dry=None) or curves()
    s.figures.append(plot_figure(
        ctx, "fresnel", "Fresnel reflectance and total internal reflection (glass, n = 1.5)", png,
        alt="Two curves of the reflected fraction F against the angle of incidence: entering glass F starts at "
            "0.04 and rises to 1 at 90°; leaving glass it rises steeply and is 1 beyond the critical angle 41.8°.",
        caption="Snell's law n₁ sin θ₁ = n₂ sin θ₂ gives the refracted direction; Fresnel's equations give how "
                "much is reflected (F) and how much refracted (1 − F): Whitted's two weights. Total internal "
                "reflection: a ray inside glass meeting the surface at more than the critical angle θ_c = "
                "arcsin(n₂/n₁) would need sin θ₂ > 1, so no refracted ray exists and all the light is reflected. "
                "It happens only going from the denser medium to the less dense one (glass → air), never entering."))
    theta, enter, leave = c["theta"], c["entering"], c["leaving"]
    beyond = theta > c["critical"] + 0.05
    values = {"F entering at 0°": enter[0], "F leaving at 0°": leave[0], "F entering at 80°": float(np.interp(80, theta, enter)),
              "F entering at 90°": enter[-1], "min F leaving beyond θ_c": float(leave[beyond].min()),
              "θ_c (degrees)": c["critical"]}
    s.values["fresnel"] = values
    s.claims.append(claim(
        f"Glass reflects {100 * values['F entering at 0°']:.0f} % of the light at normal incidence, from either side; "
        f"entering, F rises to {fmt(values['F entering at 80°'])} at 80° and 1 at grazing (why a window "
        f"seen edge-on is a mirror). Leaving glass, F = 1 for every angle beyond θ_c = {c['critical']:.1f}°: "
        "total internal reflection.",
        "F(0°) = 0.04 ± 0.001 both ways; F entering rises monotonically to > 0.99 at 90°; "
        "F leaving = 1 (to 1e-6) beyond θ_c = arcsin(1/1.5)",
        values,
        lambda v: abs(v["F entering at 0°"] - 0.04) < 1e-3 and abs(v["F leaving at 0°"] - 0.04) < 1e-3
        and bool(np.all(np.diff(enter) >= -1e-7)) and v["F entering at 90°"] > 0.99
        and v["min F leaving beyond θ_c"] > 1 - 1e-6 and abs(v["θ_c (degrees)"] - 41.81) < 0.01))
