"""The few places where the ``local`` integrator's arithmetic differs between RGB and spectral variants.

In RGB variants a light's colour *is* its spectrum and an AOV is its three channels. In spectral
variants (``llvm_ad_spectral``) a ``Spectrum`` holds values at the sample's four wavelengths, so

- an RGB light (the ambient I_a, a fog colour) becomes Mitsuba's spectrum for an RGB emitter:
  the colour upsampled and multiplied by D65 (the ``d65`` plugin with ``color``), so that a grey
  light looks grey, as Mitsuba does for every RGB emitter;
- an AOV of spectral values is converted to linear sRGB with Mitsuba's ``spectrum_to_srgb`` at the
  ray's wavelengths, weighted by 1 / pdf of those wavelengths as the film weighs the image (Mitsuba's
  sensor samples them with ``sample_rgb_spectrum``).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

__all__ = ["Light", "to_rgb", "unit_light"]


class Light:
    """An RGB radiance (three floats) usable as a ``Spectrum`` at a surface interaction."""

    def __init__(self, rgb):
        self.rgb = [float(c) for c in rgb]
        self.texture = None
        if mi.is_spectral and any(self.rgb):
            self.texture = mi.load_dict({"type": "d65", "color": self.rgb})

    def __bool__(self):
        return any(self.rgb)

    def eval(self, si, active=True) -> mi.Spectrum:
        """The light's radiance as a Spectrum at ``si`` (its RGB, or D65-weighted in spectral variants)."""
        if self.texture is None:
            return mi.Spectrum(0.0) if mi.is_spectral else mi.Spectrum(self.rgb)
        return self.texture.eval(si, active)


def unit_light(si, active=True) -> mi.Spectrum:
    """The spectrum of an RGB light of (1, 1, 1): 1 in RGB variants, normalized D65 in spectral ones."""
    if not mi.is_spectral:
        return mi.Spectrum(1.0)
    return mi.load_dict({"type": "d65", "color": [1.0, 1.0, 1.0]}).eval(si, active)


def to_rgb(value, wavelengths, active=True):
    """A colour AOV as three linear-sRGB channels (spectral: Mitsuba's ``spectrum_to_srgb``)."""
    if mi.is_spectral:
        # the film weighs each sample by 1 / pdf of its wavelengths (the sensor's ray weight, which
        # a SamplingIntegrator does not see): the same weight here
        pdf = mi.pdf_rgb_spectrum(wavelengths)
        weight = dr.select(pdf > 0, dr.rcp(pdf), 0.0)
        return mi.spectrum_to_srgb(mi.UnpolarizedSpectrum(value) * weight, wavelengths, active)
    return value

