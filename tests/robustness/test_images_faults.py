"""Image files and atomic writes under faults: file modes, bad images, corrupt EXRs."""

import json
import os
import stat

import numpy as np
import pytest

from compare import atomic, images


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
