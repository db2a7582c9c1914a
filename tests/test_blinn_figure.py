"""§5's Blinn-against-Phong figure (compare/lecture/diagrams.py, blinn.py): the figure shows what the fit
measures (the hemisphere, by its two slices through R) and the caption states the measured n′/n and widths."""

import math
import re

import numpy as np
import pytest

from compare.lecture import blinn, diagrams


@pytest.fixture(scope="module")
def match(tmp_path_factory):
    return diagrams.blinn_match(tmp_path_factory.mktemp("blinn") / "blinn.png", 16.0)


def test_in_the_plane_of_incidence_4n_lies_on_phong_and_across_it_does_not_at_grazing(match):
    """The two slices the figure draws: the plane (Blinn's half angle α/2 makes 4n match at any light) and
    across it (Phong's lobe is round about R: its half-peak width is 2 arccos(0.5^(1/n)); Blinn's is not)."""
    phong_width = 2 * math.degrees(math.acos(0.5 ** (1 / 16)))
    for angle in (20.0, 80.0):
        view, phong, lobes = diagrams._lobes(angle, 16.0, (64.0,))
        near_peak = phong > 0.05
        assert np.max(np.abs(lobes[64.0] - phong)[near_peak]) < 0.03 * phong.max()
        assert match[angle]["width"][blinn.ACROSS]["phong"] == pytest.approx(phong_width, abs=0.5)
    assert match[80.0]["width"][blinn.ACROSS]["4n"] < 0.5 * phong_width           # much narrower across at 80°
    assert match[20.0]["width"][blinn.ACROSS]["4n"] == pytest.approx(phong_width, rel=0.1)


def test_the_fit_minimises_the_hemisphere_error_the_caption_quotes(match):
    for angle, m in match.items():
        errors = diagrams.lobe_error(angle, 16.0, (m["best"], 64.0, 0.8 * m["best"], 1.25 * m["best"]))
        assert errors[m["best"]] == pytest.approx(m["error_best"]) and min(errors, key=errors.get) == m["best"]
    text = blinn.caption(match)
    assert f"{match[20.0]['ratio']:.1f} n with the light at 20°" in text
    assert f"{match[80.0]['ratio']:.1f} n at 80°" in text
    share = match[80.0]["width"][blinn.ACROSS]["4n"] / match[80.0]["width"][blinn.ACROSS]["phong"]
    assert f"4n is {100 * share:.0f} % as wide as Phong's" in text
    assert f"{100 * match[80.0]['error_best']:.0f} % with the best n′" in text
    c = blinn.the_claim(match)
    assert c.holds and c.sentence == c.text and f"{100 * share:.0f} % of Phong's width" in c.text
    # the caption never says the lobes differ in the plane of incidence, where the plot shows them equal
    assert re.search(r"plane of incidence: there .* 4n lies on Phong's lobe", text)


def test_the_top_plots_mark_the_light_opposite_the_mirror_side_where_phong_peaks(match):
    """The sign convention the plot now states: L at −θ, R at +θ; Phong's lobe (max(R·E, 0)^n, recomputed here
    from the plotted slice) peaks at R, and the caption and claim say so."""
    for angle in (20.0, 80.0):
        view, phong, _ = diagrams._lobes(angle, 16.0, (64.0,))
        assert view[np.argmax(phong)] == pytest.approx(angle, abs=0.5)
        m = match[angle]
        assert m["light_at"] == -angle and m["mirror_at"] == angle and m["phong_peak_at"] == pytest.approx(angle, abs=0.5)
    text = blinn.caption(match)
    assert "light L is drawn at -20° and -80°" in text.replace("−", "-") and "R at +20° and +80°" in text
    assert blinn.mirror_side_claim(match).holds
    wrong = {a: {**m, "mirror_at": -a} for a, m in match.items()}        # R drawn on the light's side
    assert not blinn.mirror_side_claim(wrong).holds
