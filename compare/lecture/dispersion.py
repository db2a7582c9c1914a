"""§1's dispersion: the refractive index of glass depends on the wavelength, so a prism splits white light.

The index is Sellmeier's equation with Schott's published coefficients for N-BK7, the common optical crown glass;
the angles are Snell's law for the page's worked example (45° from air into the glass).
"""

from __future__ import annotations

import math

from .claims import claim, fmt

__all__ = ["BK7", "dispersion_claim", "refracted_angle", "sellmeier_index"]

# Schott N-BK7: n²(λ) − 1 = Σ B_i λ² / (λ² − C_i), λ in µm, C_i in µm²
BK7 = ((1.03961212, 0.00600069867), (0.231792344, 0.0200179144), (1.01046945, 103.560653))
INCIDENCE = 45.0           # degrees, the worked example of Snell's law on the page
BLUE, RED = 400.0, 700.0   # nm, the ends of the visible range


def sellmeier_index(wavelength_nm: float, coefficients=BK7) -> float:
    """The refractive index at ``wavelength_nm`` (nanometres) by Sellmeier's equation.

    References
    ----------
    Schott AG, optical glass data sheet N-BK7 (n_d = 1.5168 at 587.6 nm).

    Examples
    --------
    >>> round(sellmeier_index(587.56), 4)
    1.5168
    """
    x = (wavelength_nm / 1000.0) ** 2
    return math.sqrt(1.0 + sum(b * x / (x - c) for b, c in coefficients))


def refracted_angle(incidence_deg: float, index: float) -> float:
    """Snell's law from air (n = 1): the refracted angle in degrees."""
    return math.degrees(math.asin(math.sin(math.radians(incidence_deg)) / index))


def dispersion_claim():
    """The sentence: n at the two ends of the visible range, the angles they give, and why RGB cannot show it."""
    n = {"blue": sellmeier_index(BLUE), "red": sellmeier_index(RED)}
    angle = {k: refracted_angle(INCIDENCE, v) for k, v in n.items()}
    values = {"n at 400 nm": n["blue"], "n at 700 nm": n["red"],
              "angle at 400 nm": angle["blue"], "angle at 700 nm": angle["red"]}
    return claim(
        f"Dispersion: n depends on the wavelength. For common optical glass (N-BK7) n = {n['blue']:.4f} at "
        f"{BLUE:g} nm (violet) and {n['red']:.4f} at {RED:g} nm (red), so a ray entering at {INCIDENCE:g}° bends to "
        f"{angle['blue']:.2f}° in violet and {angle['red']:.2f}° in red: a prism fans white light into its "
        "colours. A renderer with one n for all of R, G and B (every glass on this page has n = 1.5) cannot show "
        "it; a spectral renderer that traces each wavelength with its own n can.",
        f"n falls with the wavelength and violet bends more (by {fmt(angle['red'] - angle['blue'])}°)",
        values, lambda v: v["n at 400 nm"] > v["n at 700 nm"] and v["angle at 400 nm"] < v["angle at 700 nm"])
