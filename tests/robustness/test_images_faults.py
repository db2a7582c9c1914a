"""Image files and atomic writes under faults: file modes, bad images, corrupt EXRs."""

import json
import os
import stat
import warnings

import numpy as np
import pytest

from compare.image import io as images
from local_shading import atomic


@pytest.fixture
def umask():
    """Set the umask for one test, restoring the old one after."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda mask: os.umask(mask)
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077])
def test_atomic_writes_respect_the_umask(tmp_path, umask, mask):
    """EXR, PNG and JSON written atomically under umask 022/002/077 -> mode 0666 & ~umask, as open() gives, not mkstemp's 0600."""
    umask(mask)
    assert atomic.current_umask() == mask
    img = np.full((4, 4, 3), 0.5, np.float32)
    files = [images.write_exr(tmp_path / "a.exr", img), images.write_png(tmp_path / "a.png", img)]
    with atomic.open_text(tmp_path / "a.json") as f:
        json.dump({}, f)
    files.append(tmp_path / "a.json")
    with open(tmp_path / "plain.txt", "w") as f:    # what an ordinary open() gives
        f.write("x")
    for path in files:
        assert _mode(path) == 0o666 & ~mask == _mode(tmp_path / "plain.txt"), path


def test_a_killed_text_write_leaves_no_temporary(tmp_path):
    """an exception inside atomic.open_text -> no file under the name, no hidden temporary left."""
    with pytest.raises(KeyboardInterrupt):
        with atomic.open_text(tmp_path / "x.json") as f:
            f.write("{")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("shape", [(0, 0, 3), (0, 5, 3), (5, 0, 3), (0, 0)])
def test_zero_size_images_are_an_input_error(shape):
    """a 0x0, 0xN or Nx0 image given to the Python API's metrics -> InputError 'empty', no NaN, no numpy warning or ValueError."""
    from compare import metrics
    from local_shading.errors import InputError
    empty = np.zeros(shape, np.float32)
    with pytest.raises(InputError, match="empty"):
        images.as_image(empty)
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # a "Mean of empty slice" would fail here
        for name in metrics.METRICS:
            with pytest.raises(InputError, match="empty"):
                metrics.compute(empty, empty, [name])


def test_zero_size_image_is_not_written(tmp_path):
    """write_exr / write_png / write_render_exr of a 0x0 image -> InputError (not matplotlib's ValueError) and no file."""
    from local_shading.errors import InputError
    empty = np.zeros((0, 0, 3), np.float32)
    for write in (lambda: images.write_exr(tmp_path / "e.exr", empty), lambda: images.write_png(tmp_path / "e.png", empty),
                  lambda: images.write_png(tmp_path / "f.png", empty, encoded=True),
                  lambda: images.write_render_exr(tmp_path / "r.exr", empty, {}, {})):
        with pytest.raises(InputError, match="empty"):
            write()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("cut", [0.5, 0.9, 40])
def test_truncated_exr_is_one_error_without_openexr_noise(tmp_path, capfd, cut):
    """an EXR cut to half / 90 % / 40 bytes -> one InputError line; nothing from OpenEXR's C++ side on stdout or stderr."""
    from local_shading.errors import InputError
    path = tmp_path / "cut.exr"
    images.write_exr(path, np.random.default_rng(0).random((64, 64, 3)).astype(np.float32))
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * cut) if cut < 1 else cut])
    capfd.readouterr()
    with pytest.raises(InputError, match="not a readable OpenEXR file") as info:
        images.read_exr(path)
    assert "\n" not in str(info.value)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_truncated_exr_in_diff_is_one_line(tmp_path, run_cli):
    """`lightgap diff` with a truncated EXR -> exactly one 'lightgap: error' line on stderr, exit 2, empty stdout."""
    good = images.write_exr(tmp_path / "good.exr", np.random.default_rng(1).random((32, 32, 3)).astype(np.float32))
    bad = tmp_path / "bad.exr"
    bad.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    code, out, err = run_cli("diff", good, bad)
    assert code == 2 and out == ""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error:") and "bad.exr" in lines[0]


def test_an_unwritable_or_too_long_target_is_one_input_error(tmp_path):
    """writing under a regular file, or a name that is too long once the temporary suffix is added -> InputError, nothing written."""
    from local_shading.errors import InputError
    blocker = tmp_path / "file"
    blocker.write_text("x")
    img = np.ones((2, 2, 3), np.float32)
    with pytest.raises(InputError, match="cannot write"):
        images.write_exr(blocker / "a.exr", img)
    with pytest.raises(InputError, match="too long"):
        images.write_exr(tmp_path / ("n" * 250 + ".exr"), img)     # 254 chars fit, the temporary's do not
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_reading_an_exr_with_stdout_closed_still_works(tmp_path):
    """a process whose stdout descriptor is closed (a daemon) reads a good EXR -> the pixels, not a bogus 'not readable' error."""
    import subprocess
    import sys
    good = images.write_exr(tmp_path / "g.exr", np.full((4, 4, 3), 0.25, np.float32))
    code = ("import os, sys\nimport local_shading\nfrom compare.image import io as images\nos.close(1)\n"
            f"img = images.read_exr({str(good)!r})\nsys.stderr.write(str(float(img.mean())))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode in (0, 120) and out.stderr.strip().endswith("0.25"), out.stderr


@pytest.mark.parametrize("emitters", [np.zeros((3, 4), bool), np.ones((4, 4), bool)])
def test_missing_reflected_with_a_bad_emitter_mask(emitters):
    """an emitter mask of another size, or one that covers every pixel -> InputError naming the sizes, or Undefined saying why."""
    from compare import metrics
    from local_shading.errors import InputError
    image = np.full((4, 4, 3), 0.5, np.float32)
    if emitters.shape != image.shape[:2]:
        with pytest.raises(InputError, match=r"emitter mask is \(4, 3\), images are 4x4"):
            metrics.missing_reflected(image, image, emitters=emitters)
    else:
        value = metrics.missing_reflected(image, image, emitters=emitters)
        assert isinstance(value, metrics.Undefined) and "every pixel sees an emitter" in value.reason
