"""§1's sky colour: Rayleigh's λ⁻⁴ makes the scattered light blue and the light left at sunset orange-red,
recomputed here with numpy from the CIE 1931 colour-matching functions and Planck's law."""

from pathlib import Path

import numpy as np
import pytest

from compare.lecture import sky_colour
from compare.lecture.model import Section

H, C, K = 6.62607015e-34, 2.99792458e8, 1.380649e-23


def _xy(lam_nm, power):
    """CIE xy of a spectrum by a plain sum against the CMFs (no colour-science)."""
    import colour
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    bar = np.stack([np.interp(lam_nm, cmfs.wavelengths, cmfs.values[:, i]) for i in range(3)], axis=1)
    XYZ = (power[:, None] * bar).sum(axis=0)
    return XYZ[:2] / XYZ.sum()


@pytest.fixture(scope="module")
def numbers():
    return sky_colour.sky_numbers()


def test_sky_and_sunset_xy_match_an_independent_integration(numbers):
    lam = np.arange(360.0, 831.0)
    sun = 1.0 / (lam * 1e-9) ** 5 / np.expm1(H * C / (lam * 1e-9 * K * sky_colour.SUN_K))   # Planck
    tau = sky_colour.TAU_550 * (550.0 / lam) ** 4
    expected = {"sun": sun, "sky": sun * lam ** -4.0, "sunset": sun * np.exp(-tau * sky_colour.AIR_MASS_SUNSET)}
    for name, power in expected.items():
        assert numbers[name]["xy"] == pytest.approx(_xy(lam, power), abs=2e-3), name
    # the sky is bluer than the sun (x, y both lower), the sunset redder (x higher)
    assert numbers["sky"]["xy"][0] < numbers["sun"]["xy"][0] - 0.05
    assert numbers["sunset"]["xy"][0] > numbers["sun"]["xy"][0] + 0.2
    assert numbers["ratio 450/650"] == pytest.approx((650 / 450) ** 4) and 4.3 < numbers["ratio 450/650"] < 4.4


def test_swatches_are_blue_and_orange(numbers):
    sky, sunset = numbers["sky"]["swatch"], numbers["sunset"]["swatch"]
    assert sky[2] == pytest.approx(1.0) and sky[0] < sky[1] < sky[2]            # blue the largest, red least
    assert sunset[0] == pytest.approx(1.0) and sunset[0] > sunset[1] > sunset[2]  # red, then green, no blue


class _Ctx:
    """The section's context as far as the sky part uses it: a folder, and measured() that computes."""
    def __init__(self, out: Path):
        self.out = out

    def measured(self, compute, dry=None):
        return compute()

    def path(self, name):
        return self.out / name

    def rel(self, path):
        return Path(path).relative_to(self.out).as_posix()


def test_the_section_claims_and_caption(tmp_path, numbers):
    s = Section("light-meets-matter", 1, "t", [])
    sky_colour.add(_Ctx(tmp_path), s)
    assert (tmp_path / "sky-colour.png").is_file() and (tmp_path / "sky-colour.svg").is_file()
    sky, sunset = (c for c in s.claims)
    assert sky.holds and 450 <= sky.values["dominant nm"] <= 495
    assert sunset.holds and 585 <= sunset.values["dominant nm"] <= 650
    caption = s.figures[0].caption
    assert f"{(650 / 450) ** 4:.1f}× as strongly" in caption
    assert f"dominant wavelength {numbers['sky']['dominant nm']:.0f} nm" in caption
    # the predicates would fail on a sky that were not blue and a sunset that were not red
    assert not sky.predicate({"dominant nm": 580.0, "ratio": 4.35})
    assert not sunset.predicate({"dominant nm": 480.0, "x": 0.25, "sun x": 0.33})
