r"""Measured spectra from colour-science, resampled for Mitsuba: illuminants and reflectances.

Nothing here is typed in by hand: every spectrum comes from colour-science's datasets.

- Illuminants: ``colour.SDS_ILLUMINANTS`` (CIE D65, A, FL1–FL12, HP1–HP5, LED-…); HP1 is a
  high-pressure sodium lamp. colour has no *low-pressure* sodium lamp, so ``LPS`` is modelled
  as the sodium D line: ``colour.sd_gaussian`` centred at 589.3 nm (the mean of the D1 and
  D2 lines, 589.6 and 589.0 nm) with a 5 nm full width at half maximum. A real lamp's lines
  are under 0.1 nm wide; 5 nm moves its chromaticity by under 2e-3 (the spectral locus is
  nearly straight there) and keeps Mitsuba's wavelength sampling, which does not look at the
  lamp's spectrum, from missing the line in almost every sample.
- Reflectances: the 24 patches of ``colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]``
  (names with spaces become hyphens: ``dark-skin``, ``neutral-5``; the names are a table in
  :mod:`.colorchecker`, so listing them imports nothing), and ``apple``: the CIE
  test colour sample TCS09 ("strong red", Munsell 5 R 4/14) of ``colour.quality``, the CRI's
  saturated red, standing in for a red apple's skin.
- Metamers: :func:`metamer` builds, with colour's spectral upsampling (``XYZ_to_sd``,
  Meng et al. 2015), the smoothest reflectance whose colour under one illuminant equals a
  given patch's; under another illuminant the two differ.

All spectra are aligned to Mitsuba's range, 360–830 nm at 1 nm (``SpectralDistribution.align``:
colour's interpolation inside the measured range, constant extrapolation outside it, clipped
at 0), because Mitsuba treats a spectrum as zero outside its samples. :func:`to_mitsuba` gives
the ``{"type": "spectrum", "value": [(λ, v), ...]}`` dict: an irregular spectrum in spectral
variants, and in RGB variants Mitsuba's own conversion to an RGB value (reflectances are
integrated under D65, which is why RGB rendering cannot show another lamp's spectrum).

Illuminants are scaled to unit luminance in Mitsuba's sense, Y = ∫ S ȳ dλ / ∫ ȳ dλ (CIE 1931
2° observer), so that every lamp is as bright as the equal-energy spectrum of value 1.

References
----------
Y. Ohta, ColorChecker spectral data (colour-science's "ColorChecker N Ohta"). CIE 13.3-1995
(test colour samples). J. Meng, F. Simon, J. Hanika, C. Dachsbacher, "Physically meaningful
rendering using tristimulus colours", EGSR 2015.

Examples
--------
>>> from mitsuba_scenes import spectra
>>> spectra.chromaticity(spectra.reflectance("apple"), spectra.illuminant("A")).round(3)
array([ 0.651,  0.323])
"""

from __future__ import annotations

import functools

import numpy as np

from local_shading.errors import InputError

from .colorchecker import CHECKER, PATCHES

__all__ = ["chromaticity", "CMFS", "cmfs", "illuminant", "ILLUMINANTS", "metamer", "reflectance", "shape",
           "surfaces", "to_mitsuba", "xyz"]

START, END, STEP = 360.0, 830.0, 1.0        # Mitsuba's visible range (MI_CIE_MIN, MI_CIE_MAX)
SODIUM_D_NM, SODIUM_FWHM_NM = 589.3, 5.0
CMFS = "CIE 1931 2 Degree Standard Observer"


def _colour():
    # imported here, on the first spectrum built: it takes about 1.5 s, and listing or validating
    # the scenes' names (the illuminants above, the patches in .colorchecker) must not pay it
    import colour
    return colour


def shape():
    return _colour().SpectralShape(START, END, STEP)


def _aligned(sd):
    sd = sd.copy().align(shape())
    sd.values = np.maximum(sd.values, 0.0)
    return sd


ILLUMINANTS = ("D65", "D50", "A", "E", *(f"FL{i}" for i in range(1, 13)), *(f"HP{i}" for i in range(1, 6)),
               "LED-B1", "LED-B3", "LED-RGB1", "LPS")


def surfaces() -> tuple[str, ...]:
    """Reflectance names: ``apple`` and the ColorChecker patches (``red``, ``neutral-5``, ...)."""
    return ("apple", *PATCHES)


def cmfs():
    return _colour().MSDS_CMFS[CMFS].copy().align(shape())


@functools.lru_cache(maxsize=None)
def illuminant(name: str):
    """Illuminant ``name`` (see :data:`ILLUMINANTS`) on Mitsuba's range, scaled to Y = 1."""
    colour = _colour()
    if name == "LPS":
        sd = colour.sd_gaussian(SODIUM_D_NM, SODIUM_FWHM_NM, shape(), method="FWHM")
        sd.name = "low-pressure sodium (589.3 nm line, 5 nm FWHM)"
    elif name == "E":
        sd = colour.sd_ones(shape())
    elif name in colour.SDS_ILLUMINANTS and name in ILLUMINANTS:
        sd = _aligned(colour.SDS_ILLUMINANTS[name])
    else:
        raise InputError(f"unknown illuminant '{name}' (valid: {', '.join(ILLUMINANTS)})")
    ybar = cmfs().values[:, 1]
    sd = sd.copy()
    sd.values = sd.values * (ybar.sum() / float(np.sum(sd.values * ybar)))
    return sd


@functools.lru_cache(maxsize=None)
def reflectance(name: str):
    """Reflectance ``name`` (see :func:`surfaces`) on Mitsuba's range."""
    if name == "apple":
        from colour.quality.datasets import SDS_TCS
        return _aligned(SDS_TCS["CIE 1995"]["TCS09"])
    if name not in PATCHES:
        raise InputError(f"unknown surface '{name}' (valid: {', '.join(surfaces())})")
    return _aligned(_colour().SDS_COLOURCHECKERS[CHECKER][PATCHES[name]])


def xyz(reflectance_sd, illuminant_sd) -> np.ndarray:
    """CIE XYZ (Y of a perfect white = 1) of a reflectance lit by an illuminant, by colour-science."""
    colour = _colour()
    # "Integration" over the whole 360-830 nm, as Mitsuba integrates (ASTM E308 would stop at 780)
    return colour.sd_to_XYZ(reflectance_sd, cmfs(), illuminant_sd, method="Integration") / 100.0


def chromaticity(reflectance_sd, illuminant_sd) -> np.ndarray:
    """CIE xy of a reflectance lit by an illuminant (colour's ``sd_to_XYZ`` → ``XYZ_to_xy``)."""
    return _colour().XYZ_to_xy(xyz(reflectance_sd, illuminant_sd))


@functools.lru_cache(maxsize=None)
def metamer(name: str, under: str = "D65"):
    """A reflectance with the colour of ``name`` under illuminant ``under``, built by
    colour's ``XYZ_to_sd`` (Meng 2015: the smoothest such spectrum): a metameric pair."""
    colour = _colour()
    target = xyz(reflectance(name), illuminant(under))
    coarse = colour.SpectralShape(START, END, 10.0)   # 48 unknowns: the optimisation converges in < 1 s
    sd = colour.XYZ_to_sd(target, method="Meng 2015", cmfs=cmfs().align(coarse),
                          illuminant=illuminant(under).copy().align(coarse))
    return _aligned(sd)


def to_mitsuba(sd, scale: float = 1.0) -> dict:
    """A Mitsuba ``spectrum`` dict (λ in nm, value) of a colour ``SpectralDistribution``."""
    return {"type": "spectrum",
            "value": [(float(w), float(v) * scale) for w, v in zip(sd.wavelengths, sd.values)]}
