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


def test_a_store_hit_loads_no_scene_and_launches_no_kernel(tmp_path, monkeypatch):
    params = {"resolution": 16, "wall_albedo": 0.7}
    first = Store(tmp_path).render("cornell-box", "local", 2, 1, **params)

    def no_scene(spec):
        raise AssertionError(f"a store hit asked for the loaded scene of {spec.label}")

    monkeypatch.setattr(store_mod, "load_scene", no_scene)
    store = Store(tmp_path)                          # a new store on the same folder: nothing in memory
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        again = store.render("cornell-box", "local", 2, 1, **params)
        history = dr.kernel_history()
    assert store.hits == 1 and store.misses == 0
    assert not [k for k in history if k["type"] == dr.KernelType.JIT]
    assert np.array_equal(first.image, again.image) and again.provenance == first.provenance


def test_an_entry_rendered_for_another_request_is_checked_on_the_loaded_scene(tmp_path, monkeypatch, result):
    # the robustness case plants a render of another scene; here the scene is the same but the seed differs
    spec = SceneSpec.of("cornell-box", resolution=16)
    Store(tmp_path).put(render_key(spec, "local", 1, 4), result)       # result is seed 3's
    asked = []
    real = store_mod.load_scene
    monkeypatch.setattr(store_mod, "load_scene", lambda s: asked.append(s) or real(s))
    served = Store(tmp_path).render(spec, "local", 1, 4)
    assert asked == [spec] and served.seed == 3                        # checked, then served as stored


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
