"""Error maps drawn without matplotlib: the colour lookup equals matplotlib's, and the picture holds it."""

import numpy as np
import pytest
from PIL import Image

from compare.image import colourmaps, plots


@pytest.mark.parametrize("name", colourmaps.NAMES)
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_the_lookup_is_matplotlibs(name, dtype):
    """apply(values, name, vmin, vmax) == matplotlib's cmap(Normalize(vmin, vmax)(values), bytes=True), RGB,
    for random values, the range's ends, the boundaries between entries and values outside the range."""
    import matplotlib      # heavy: the reference the lookup is checked against
    rng = np.random.default_rng(3)
    vmin, vmax = -0.37, 1.91
    edges = vmin + (vmax - vmin) * np.arange(257) / 256
    values = np.concatenate([rng.uniform(vmin - 0.5, vmax + 0.5, 4000), edges, np.nextafter(edges, -np.inf),
                             [vmin, vmax, -1e9, 1e9]]).astype(dtype).reshape(-1, 2)
    expected = matplotlib.colormaps[name](matplotlib.colors.Normalize(vmin, vmax)(values), bytes=True)[..., :3]
    np.testing.assert_array_equal(colourmaps.apply(values, name, vmin, vmax), expected)


def test_the_picture_holds_the_looked_up_colours(tmp_path):
    """map_png of an 8x4 map: each value a block of pixels of exactly its looked-up colour (no smoothing)."""
    values = np.arange(32, dtype=np.float64).reshape(4, 8) / 31
    path = plots.map_png(tmp_path / "m.png", values, "title", "label", "viridis", 0.0, 1.0)
    picture = np.asarray(Image.open(path).convert("RGB"))
    colours = colourmaps.apply(values, "viridis", 0.0, 1.0)
    block = plots.MAP_SIDE / 8
    top = next(y for y in range(picture.shape[0]) if (picture[y, 10 + int(block / 2)] == colours[0, 0]).all())
    for row in range(4):
        for col in range(8):
            y, x = top + int((row + 0.5) * block), 10 + int((col + 0.5) * block)
            assert (picture[y, x] == colours[row, col]).all(), (row, col)


def test_ticks_are_round_and_inside_the_range():
    """_ticks(0, 0.886) -> 0.0, 0.1, ..., 0.8; a symmetric signed range has 0 and no −0."""
    assert plots._ticks(0.0, 0.886) == [round(0.1 * k, 12) for k in range(9)]
    signed = plots._ticks(-0.107, 0.107)
    assert 0.0 in signed and all(-0.107 <= t <= 0.107 for t in signed)
    assert "−0.0" not in {plots._tick_text(t, signed[1] - signed[0]) for t in signed}


def test_the_srgb_encoding_is_colour_sciences():
    """pixels.srgb_encode == colour.cctf_encoding(·, "sRGB") as float32, bit for bit, over [−0.1, 1.2] and the knee."""
    import colour          # heavy: the reference the encoding is checked against
    from compare.image.pixels import srgb_encode
    values = np.concatenate([np.linspace(-0.1, 1.2, 20001), np.nextafter(0.0031308, [-1.0, 1.0]), [0.0031308, 0, 1]])
    for linear in (values, values.astype(np.float32)):
        expected = np.asarray(colour.cctf_encoding(linear, function="sRGB"), dtype=np.float32)
        np.testing.assert_array_equal(srgb_encode(linear), expected)
