"""The explorer's table look-up gives exactly the pixels of compare.image.display.encode (issue 17's latency)."""

import numpy as np
import pytest

from compare.explore import encode
from compare.image import display

DISPLAYS = [display.Display(), display.Display(1.3, "aces"), display.Display(-2.0, "reinhard"),
            display.Display(0.5, "filmic"), display.Display(8.0, "clip"), display.Display(-8.0, "filmic")]


@pytest.mark.parametrize("shown", DISPLAYS, ids=lambda d: d.label)
def test_levels_equal_the_per_pixel_pipeline_everywhere_it_matters(shown):
    base, extra = encode._tables(shown.exposure, shown.tonemap)
    thresholds = extra[np.isfinite(extra)]
    near = np.concatenate([thresholds, np.nextafter(thresholds, np.float32(0)),
                           np.nextafter(thresholds, np.float32(np.inf))])
    # every 4093rd float32 from 0 to 2^8 (all exponents of pixel values), the thresholds ±1 ulp, zeros
    dense = (np.arange(0, np.float32(256.0).view(np.int32), 4093, dtype=np.int32)).view(np.float32)
    values = np.concatenate([dense, near, np.float32([0.0, -0.0, 1.0, 1e-30])]).astype(np.float32)
    assert np.array_equal(encode.to_uint8(values, shown), encode.reference_levels(values, shown))


def test_an_image_encodes_as_compare_display_does_and_nan_is_refused():
    from local_shading.errors import InputError
    from compare.image.io import PNG_LEVELS
    image = (np.random.default_rng(3).random((40, 30, 3)) ** 3 * 2).astype(np.float32)
    for shown in DISPLAYS:
        assert np.array_equal(encode.to_uint8(image, shown),
                              (display.encode(image, shown) * PNG_LEVELS + 0.5).astype(np.uint8))
    image[3, 4, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        encode.to_uint8(image, DISPLAYS[0])
