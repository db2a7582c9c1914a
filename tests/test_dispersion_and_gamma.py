"""§1's dispersion sentence and §9's sRGB sentence, recomputed here from published values and the sRGB standard."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from compare.lecture import dispersion, gi_phenomena
from compare.lecture.model import Section

import mitsuba_scenes


def test_sellmeier_gives_schotts_published_indices_of_n_bk7():
    # Schott's data sheet: n_d (587.56 nm) 1.51680, n_F (486.13 nm) 1.52238, n_C (656.27 nm) 1.51432
    for nm, n in ((587.56, 1.51680), (486.13, 1.52238), (656.27, 1.51432)):
        assert dispersion.sellmeier_index(nm) == pytest.approx(n, abs=2e-5)


def test_the_dispersion_sentence_states_snells_angles_for_violet_and_red():
    c = dispersion.dispersion_claim()
    assert c.holds
    for nm, colour in ((400, "violet"), (700, "red")):
        n = c.values[f"n at {nm} nm"]
        assert n == pytest.approx(dispersion.sellmeier_index(nm))
        angle = math.degrees(math.asin(math.sin(math.radians(45)) / n))
        assert c.values[f"angle at {nm} nm"] == pytest.approx(angle)
        assert f"{n:.4f} at {nm} nm" in c.sentence and f"{angle:.2f}° in {colour}" in c.sentence


def test_every_glass_the_page_renders_has_the_one_index_the_sentence_names():
    """"every glass on this page has n = 1.5": each scene with an ior parameter defaults to 1.5 and no lecture
    section sets it."""
    with_ior = [n for n in mitsuba_scenes.names() if "ior" in mitsuba_scenes.get(n).defaults()]
    assert with_ior and all(mitsuba_scenes.get(n).defaults()["ior"] == 1.5 for n in with_ior)
    lecture = Path(gi_phenomena.__file__).parent
    assert not [p.name for p in lecture.glob("*.py") if re.search(r"\bior\s*=", p.read_text(encoding="utf-8"))]


def _srgb(x: float) -> float:
    """IEC 61966-2-1's encoding, written out here."""
    return 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055


def test_the_srgb_sentence_gives_the_levels_of_the_standards_curve():
    s = Section("x", 9, "t", [])
    gi_phenomena._srgb_step(s)
    c = s.claims[-1]
    assert c.holds
    assert c.values["mid grey, sRGB"] == round(255 * _srgb(0.18)) == 118
    assert c.values["mid grey, linear"] == round(255 * 0.18) == 46
    assert c.values["x = 0.1, sRGB"] == round(255 * _srgb(0.1))
    assert c.values["x = 0.1, linear"] == math.floor(255 * 0.1 + 0.5)
    assert f"level {118}, not the {46}" in c.sentence
    assert f"gets {int(c.values['x = 0.1, sRGB']) + 1} levels instead of {int(c.values['x = 0.1, linear']) + 1}" \
        in c.sentence
