"""Issue 28, the page a lecturer hands to students: each check compares a caption or a headline with the
numbers of the very images it stands beside, or a method with an independent computation."""

import numpy as np
import pytest

from compare import metrics
from compare.image.pixels import luminance
from compare.studies import analysis, comparison


@pytest.fixture(scope="module")
def cornell(store):
    """The Cornell box measured as the report measures it (small: 48 px, 4 spp, a 32-spp reference)."""
    result = comparison.run("cornell-box", ["local"], spp=4, ref_spp=32, resolution="48x48", store=store,
                            write_error_maps=False, fit_ambient=False)
    return result, analysis.emitter_mask(store, result.scene)


def test_missing_reflected_leaves_the_lamp_out_and_is_the_larger_gap(cornell):
    result, lamp = cornell
    row = result.rows[0]
    # the lamp is a few pixels of the image, and a large share of its light
    assert 0 < lamp.mean() < 0.03
    y_ref = luminance(result.reference.image).astype(np.float64)
    y_local = luminance(result.renders["local"].image).astype(np.float64)
    assert y_ref[lamp].sum() > 0.3 * y_ref.sum()
    # by hand: one minus the local's light over the reference's, on the pixels that see no emitter first
    by_hand = 1 - y_local[~lamp].sum() / y_ref[~lamp].sum()
    assert row.values["missing_reflected"] == pytest.approx(by_hand, rel=1e-5)
    assert row.values["missing_reflected"] > row.values["missing_energy"] + 0.15


def test_the_emitter_mask_is_the_lamp_alone_rung():
    """The mask is where the emission-only render has light: a lamp-less pixel is never in it."""
    image = np.zeros((4, 4, 3), np.float32)
    image[1, 2] = 5.0
    reference = np.full((4, 4, 3), 0.5, np.float32)
    reference[1, 2] = 5.0
    test = reference * 0.5
    test[1, 2] = 5.0
    mask = luminance(image) > 0
    assert metrics.missing_reflected(reference, test, emitters=mask) == pytest.approx(0.5)
    assert metrics.missing_energy(reference, test) < 0.5
