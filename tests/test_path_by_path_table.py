"""§2b's rendered-by table (compare/lecture/path_by_path.py): no unexplained number in it. A class with too
little light is not judged, e is printed with its standard error, an e far outside [0, 1] is explained on
the page, and a rasterizer that lights nothing (area lamps) says why."""

import types

from compare.lecture import path_by_path as pbp

SHARES = {"emitters": 0.0, "direct": 0.62, "indirect": 0.056, "caustics": 0.05, "mirrors": 0.27, "rest": 0.0022}
ABSENT = "not in the scene"


def _fit(fraction, error, verdict):
    return types.SimpleNamespace(fraction=fraction, error=error, verdict=verdict)


# the review's mirror-and-glass raster row: e = 0.30, 10.16, 7.03, 0.00, −165.59 (rest: 0.2 % of the light)
RASTER = _fit({"emitters": float("nan"), "direct": 0.296, "indirect": 10.16, "caustics": 7.03, "mirrors": 0.0015,
               "rest": -165.59},
              {"emitters": float("nan"), "direct": 0.016, "indirect": 1.07, "caustics": 0.059, "mirrors": 0.0005,
               "rest": 27.3},
              {"emitters": ABSENT, "direct": "partly", "indirect": "partly", "caustics": "partly",
               "mirrors": "misses", "rest": "partly"})


def test_a_class_with_too_little_light_is_named_not_fitted():
    _, marks, detail = pbp.rendered_row("mirror-and-glass", "raster", RASTER, SHARES, {})
    assert "-165.59" not in detail and "−165" not in detail
    assert "not judged, too little light: rest (0.2 % of the light)" in detail and "rest ?" in marks
    assert "indirect 10.16 ± 1.07" in detail and "emitters" not in marks


def test_an_e_outside_zero_one_is_explained_with_the_scenes_numbers():
    bdpt = _fit({"direct": 1.04, "indirect": 2.80}, {"direct": 0.005, "indirect": 0.33},
                {"direct": "renders", "indirect": "partly"})
    note = pbp.outside_note("mirror-and-glass", {"raster": RASTER, "bdpt": bdpt}, SHARES)
    assert "indirect 10.16 ± 1.07" in note and "caustics 7.03" in note and "rest" not in note
    assert "coefficient" in note and "shade the mirror and glass balls" in note
    # an unbiased method's odd e is not blamed on drawing other light: it converges, every e_c is 1 in the limit
    converging = note[note.index("bdpt"):]
    assert "indirect 2.80 ± 0.33" in converging and "1 in the limit" in converging
    assert "shade the mirror" not in pbp.outside_note("mirror-and-glass", {"bdpt": bdpt}, SHARES)
    inside = _fit({"direct": 0.99}, {"direct": 0.01}, {"direct": "renders"})
    assert pbp.outside_note("cornell-box", {"path": inside}, {"direct": 0.5}) == ""


def test_the_rasterizer_that_lights_nothing_says_why():
    provenance = {"integrator": {"left_out": [pbp.AREA_LIGHTS, "no shadows (a rasterizer has no shadow rays)"]}}
    fit = _fit({"emitters": 1.02, "direct": -0.0}, {"emitters": 0.003, "direct": 3e-7},
               {"emitters": "renders", "direct": "misses"})
    render = types.SimpleNamespace(provenance=provenance)
    note = pbp.area_light_note("cornell-box", render, fit)
    assert "area light" in note and "lights nothing" in note and "e_direct = -0.00" in note
    assert pbp.AREA_LIGHTS in pbp.rendered_row("cornell-box", "raster", fit, {"emitters": 0.5, "direct": 0.25},
                                               provenance)[2]
    lit = _fit({"direct": 0.99}, {"direct": 0.01}, {"direct": "renders"})      # a point-lit scene: nothing to say
    assert pbp.area_light_note("cornell-box-point", render, lit) == ""
    assert pbp.area_light_note("cornell-box", types.SimpleNamespace(provenance={}), fit) == ""
