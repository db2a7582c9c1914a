"""The render store's hits: one rendered for the very request loads no scene; any other is checked."""

import importlib

import drjit as dr
import numpy as np
import pytest

from compare.engine.render import SceneSpec, render
from compare.engine.store import Store, render_key

store_mod = importlib.import_module("compare.engine.store")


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


def test_an_entry_holding_another_seed_is_a_miss(tmp_path, monkeypatch, result):
    # a render of seed 3 planted under seed 4's key (its files intact): never served for seed 4 (issue 24,
    # item 4); it is rendered again, with one warning that the entry is damaged
    spec = SceneSpec.of("cornell-box", resolution=16)
    Store(tmp_path).put(render_key(spec, "local", 1, 4), result)       # result is seed 3's
    monkeypatch.setattr(store_mod, "_DAMAGED_WARNED", set())
    with pytest.warns(UserWarning, match="is damaged"):
        served = Store(tmp_path).render(spec, "local", 1, 4)
    assert served.seed == 4 and served.spp == 1


def test_the_key_follows_the_code_that_draws_the_pixels(monkeypatch, tmp_path):
    # an edited scene or plugin is a new render even at the same lightgap version: the code's digest is in
    # the key, it covers the scenes, the plugins and the meshes, and one changed byte changes it
    render_mod = importlib.import_module("compare.engine.render")
    names = {name for name, _ in render_mod.pixel_code_files()}
    assert {"mitsuba_scenes/cornell.py", "mitsuba_scenes/data/uv_sphere_48.obj", "local_shading/phong.py",
            "global_shading/bdpt/loop.py", "compare/engine/methods.py"} <= names
    spec = SceneSpec.of("cornell-box", resolution=16)
    before = render_key(spec, "path", 4, 0)
    monkeypatch.setattr(store_mod, "code_digest", lambda: "0" * 64)
    assert render_key(spec, "path", 4, 0) != before
    scene = tmp_path / "scene.py"
    scene.write_bytes(b"WIDTH = 16\n")
    first = render_mod.digest_files([("mitsuba_scenes/scene.py", scene)])
    scene.write_bytes(b"WIDTH = 17\n")
    assert render_mod.digest_files([("mitsuba_scenes/scene.py", scene)]) != first
