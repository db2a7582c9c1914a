"""EXR and PNG files: lossless round trips, atomic writes, clear errors on bad files."""

import numpy as np
import pytest

from compare.image import io as images
from local_shading.errors import InputError


def random_image(rng, h=17, w=23):
    # values over many octaves, including tiny and huge ones, to catch any lossy path
    return (rng.random((h, w, 3)) * 10.0 ** rng.integers(-30, 30, (h, w, 3))).astype(np.float32)


def test_exr_round_trip_is_bit_exact(tmp_path):
    img = random_image(np.random.default_rng(1))
    images.write_exr(tmp_path / "a.exr", img)
    back = images.read_exr(tmp_path / "a.exr")
    assert back.dtype == np.float32 and back.shape == img.shape
    assert np.array_equal(back.view(np.uint32), img.view(np.uint32))


def test_non_contiguous_input_writes_the_right_pixels(tmp_path):
    img = random_image(np.random.default_rng(2), 20, 20)
    view = img.transpose(1, 0, 2)            # not C-contiguous
    assert not view.flags["C_CONTIGUOUS"]
    images.write_exr(tmp_path / "t.exr", view)
    assert np.array_equal(images.read_exr(tmp_path / "t.exr"), np.ascontiguousarray(view))


def test_corrupt_exr_is_an_input_error(tmp_path):
    path = tmp_path / "bad.exr"
    images.write_exr(path, np.ones((8, 8, 3), np.float32))
    path.write_bytes(path.read_bytes()[:40])      # truncated
    with pytest.raises(InputError, match="not a readable OpenEXR"):
        images.read_exr(path)
    (tmp_path / "junk.exr").write_bytes(b"hello")
    with pytest.raises(InputError):
        images.read_exr(tmp_path / "junk.exr")


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch):
    import OpenEXR
    target = tmp_path / "out.exr"
    images.write_exr(target, np.ones((4, 4, 3), np.float32))
    before = target.read_bytes()

    def crash(self, path):
        open(path, "wb").write(b"partial")
        raise KeyboardInterrupt("killed mid-write")
    monkeypatch.setattr(OpenEXR.File, "write", crash)
    with pytest.raises(KeyboardInterrupt):
        images.write_exr(target, np.zeros((4, 4, 3), np.float32))
    assert target.read_bytes() == before                  # the old file is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.exr"]   # no temporary left


@pytest.mark.parametrize("bad, message", [
    (np.full((4, 4, 3), np.nan, np.float32), "NaN"),
    (np.full((4, 4, 3), -1.0, np.float32), "negative"),
    (np.ones((4, 4, 5), np.float32), "HxWx3"),
])
def test_bad_images_are_refused(bad, message):
    with pytest.raises(InputError, match=message):
        images.as_image(bad)


def test_srgb_matches_iec_61966_2_1():
    x = np.array([0.0, 0.001, 0.0031308, 0.2, 0.5, 1.0, 2.0])
    expected = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.minimum(x, 1) ** (1 / 2.4) - 0.055)
    assert np.allclose(images.srgb(x), expected, atol=1e-6)


def test_png_preview_decodes_back_to_the_linear_image(tmp_path):
    img = np.linspace(0, 1, 16 * 16 * 3, dtype=np.float32).reshape(16, 16, 3)
    images.write_png(tmp_path / "p.png", img)
    back = images.read_image(tmp_path / "p.png")
    assert np.abs(images.srgb(back) - images.srgb(img)).max() <= 0.5 / 255 + 1e-6
