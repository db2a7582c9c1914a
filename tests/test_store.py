"""The render store's writer thread and its hits: a hit loads nothing, a later write is the same write."""

import importlib

import drjit as dr
import numpy as np
import pytest

from compare.render import SceneSpec, render
from compare.store import Store, render_key
from local_shading.errors import InputError

store_mod = importlib.import_module("compare.store")


@pytest.fixture(scope="module")
def result():
    return render("cornell-box", "local", 1, 3, resolution=16)


def test_put_later_writes_the_bytes_put_writes(tmp_path, result):
    now, later = Store(tmp_path / "now"), Store(tmp_path / "later")
    key = "ab" + "0" * 62
    now.put(key, result)
    later.put_later(key, result)
    later.flush()
    assert (tmp_path / "later" / "ab" / f"{key}.exr").read_bytes() == (tmp_path / "now" / "ab" / f"{key}.exr").read_bytes()
    assert (tmp_path / "later" / "ab" / f"{key}.json").read_text() == (tmp_path / "now" / "ab" / f"{key}.json").read_text()
    back = Store(tmp_path / "later").get(key)
    assert np.array_equal(back.image, result.image) and back.provenance == result.provenance


def test_a_later_write_that_fails_raises_at_flush(tmp_path, result):
    (tmp_path / "file").write_text("mine")
    store = Store(tmp_path / "file" / "cache")          # below a file: no folder can be made there
    with pytest.raises(InputError) as direct:
        store.put("cd" + "0" * 62, result)
    store.put_later("cd" + "0" * 62, result)            # returns at once ...
    with pytest.raises(InputError) as later:
        store.flush()                                   # ... and the error comes here, the same one
    assert str(later.value) == str(direct.value)
    store.flush()                                       # raised once; nothing is pending any more
    assert (tmp_path / "file").read_text() == "mine"
