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
    # a converging method's odd e beyond its noise is light the reference lacks, not drawing other light
    converging = note[note.index("bdpt"):]
    assert "indirect 2.80 ± 0.33" in converging and "more light there than the path-traced reference" in converging
    assert "shade the mirror" not in pbp.outside_note("mirror-and-glass", {"bdpt": bdpt}, SHARES)
    # one within its noise of 1 is a small class the fit does not tell apart
    wide = _fit({"direct": 1.0, "indirect": 2.80}, {"direct": 0.005, "indirect": 1.5},
                {"direct": "renders", "indirect": "too little to tell"})
    note = pbp.outside_note("mirror-and-glass", {"bdpt": wide}, SHARES)
    assert "1 within its noise" in note and "more light there" not in note


def test_light_the_reference_lacks_is_measured_on_the_images():
    """bdpt's e_c beyond 1 on mirror-and-glass (the page's numbers): the sentence holds when its image is ≥ 1 %
    brighter than the reference while path's own is within 1 %, and says otherwise when bdpt is not brighter."""
    bdpt = _fit({"direct": 1.027, "caustics": 1.187}, {"direct": 0.0055, "caustics": 0.018},
                {"direct": "renders", "caustics": "renders"})
    path = _fit({"direct": 0.999, "caustics": 1.004}, {"direct": 0.002, "caustics": 0.008},
                {"direct": "renders", "caustics": "renders"})
    c = pbp.excess_claim("mirror-and-glass", {"path": path, "bdpt": bdpt}, {"path": 0.0004, "bdpt": 0.051})
    assert c.holds and "5.1 % more light" in c.sentence and "caustics 1.19 ± 0.02" in c.sentence
    assert "direct" not in c.sentence.split("(")[1].split(")")[0]          # 1.027 is within 0.05 + z σ of 1
    c = pbp.excess_claim("mirror-and-glass", {"path": path, "bdpt": bdpt}, {"path": 0.0004, "bdpt": 0.002})
    assert not c.holds and "do not separate" in c.sentence
    assert pbp.excess_claim("cornell-box", {"path": path, "bdpt": path}, {"path": 0.0, "bdpt": 0.0}) is None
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
