"""Images at the boundary (compare.image.pixels.as_image, issue 24 item 15): read-only, complex and other non-real arrays."""

import numpy as np
import pytest

from compare import metrics
from compare.image.pixels import as_image
from local_shading.errors import InputError


def grey(value=0.5, dtype=np.float32):
    image = np.full((8, 8, 3), value, dtype=dtype)
    image[2:5, 3:6] = 0.9                       # not flat: FLIP has an edge to see
    return image


def test_read_only_arrays_are_measured_by_every_metric():
    """metrics.compute(g, h, 'all') with read-only float32 arrays (a memory-mapped EXR) -> the values of writable copies, not FLIP's raw TypeError"""
    g, h = grey(), grey(0.4)
    expected = metrics.compute(g.copy(), h.copy(), "all")
    g.setflags(write=False)
    h.setflags(write=False)
    got = metrics.compute(g, h, "all")
    assert got.keys() == expected.keys() and all(got[k] == expected[k] or (np.isnan(got[k]) and np.isnan(expected[k]))
                                                  for k in got), (got, expected)
    assert not g.flags.writeable                 # the caller's array is left as it was


def test_as_image_returns_a_writable_array_for_a_read_only_one():
    """as_image(read-only float32 HxWx3) -> a writable copy, the input untouched"""
    g = grey()
    g.setflags(write=False)
    out = as_image(g)
    assert out.flags.writeable and out.flags.c_contiguous and np.array_equal(out, g)


@pytest.mark.parametrize("array, kind", [(grey(dtype=np.complex64) + 1j, "complex"),
                                         (grey(dtype=np.complex128), "complex"),
                                         (np.full((4, 4, 3), "0.5"), "text"),
                                         (np.full((4, 4, 3), 0.5, dtype=object), "objects"),
                                         (np.ones((4, 4, 3), dtype=bool), "boolean")])
def test_non_real_images_are_refused_in_one_line(array, kind):
    """a complex (or text, object, boolean) image given to metrics.compute -> one InputError line naming the dtype, not a silent cast"""
    with pytest.raises(InputError) as caught:
        metrics.compute(array, grey(), ["mse"])
    message = str(caught.value)
    assert "\n" not in message and "real numbers" in message and kind in message, message


def test_integer_images_are_still_images():
    """an integer (uint16) HxWx3 array -> accepted as float32 values (a real dtype)"""
    out = as_image(np.full((4, 4, 3), 3, dtype=np.uint16))
    assert out.dtype == np.float32 and float(out[0, 0, 0]) == 3.0
