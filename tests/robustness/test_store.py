"""The render cache and the render call under bad input and faults: foreign folders, stale keys, torn entries."""

import importlib
import json
import os
import time
import warnings

import numpy as np
import pytest

from compare.cli import main
from compare.engine import scenefiles
from compare.engine.render import Render, SceneSpec, check_seed, check_spp, render
from compare.engine.store import MARKER, TEMP_MAX_AGE_S, Store, render_key
from compare.image.io import read_render_exr
from local_shading.errors import InputError

render_mod = importlib.import_module("compare.engine.render")    # the module; compare.engine.render is also the function

QUAD = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n"
SMALL_QUAD = "v -0.3 -0.3 0\nv 0.3 -0.3 0\nv 0.3 0.3 0\nv -0.3 0.3 0\nf 1 2 3\nf 1 3 4\n"
XML = """<scene version="3.0.0">
  <default name="power" value="10"/>
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
  </sensor>
  <shape type="obj"><string name="filename" value="{mesh}"/><bsdf type="diffuse"/></shape>
  <emitter type="point" id="lamp"><point name="position" x="0" y="0" z="3"/><rgb name="intensity" value="$power"/></emitter>
  {extra}
</scene>
"""


@pytest.fixture(scope="module")
def result():
    """One small render with AOVs (3-channel diffuse + 1-channel depth), reused by the store tests."""
    return render("lit-plane", "local:aovs=diffuse", 1, 0, resolution=8)


@pytest.fixture
def user_scene(tmp_path):
    (tmp_path / "mesh.obj").write_text(QUAD)
    xml = tmp_path / "scene.xml"
    xml.write_text(XML.format(mesh="mesh.obj", extra=""))
    return xml


def entry_files(root):
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file() and p.name != MARKER)


def cli(capsys, *args):
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, [line for line in captured.err.splitlines() if line.strip()]


# -- 1. cache clear never deletes what it does not own ------------------------------------------

def test_clear_refuses_a_folder_that_is_not_a_cache(tmp_path, capsys):
    """`cache clear --cache p` where p holds a user's thesis.tex and no marker -> one error line, exit 2, p untouched."""
    folder = tmp_path / "p"
    folder.mkdir()
    (folder / "thesis.tex").write_text("x")
    code, out, err = cli(capsys, "cache", "clear", "--cache", folder)
    assert code == 2 and len(err) == 1 and "is not a lightgap render cache" in err[0]
    assert (folder / "thesis.tex").read_text() == "x"


@pytest.mark.parametrize("action", ["clear", "info"])
def test_empty_cache_argument_is_refused(tmp_path, capsys, monkeypatch, action):
    """`cache clear|info --cache ''` (an unset $VAR) -> one error line, exit 2, the current folder untouched."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("x")
    code, out, err = cli(capsys, "cache", action, "--cache", "")
    assert code == 2 and len(err) == 1 and "empty" in err[0]
    assert (tmp_path / "keep.txt").is_file()


def test_empty_cache_variable_is_refused_for_render(tmp_path, capsys, monkeypatch):
    """LIGHTGAP_CACHE_DIR='' for `render` and `cache clear` -> one error line, exit 2, nothing rendered or removed."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("x")
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", "")
    code, _, err = cli(capsys, "render", "lit-plane", "--res", 8, "--spp", 1, "-o", tmp_path / "o.exr")
    assert code == 2 and len(err) == 1 and "LIGHTGAP_CACHE_DIR is set but empty" in err[0]
    code, _, err = cli(capsys, "cache", "clear")
    assert code == 2 and len(err) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_clear_removes_only_the_stores_own_files(tmp_path, result):
    """a marked cache that also holds a user's files (at its root and inside a shard) -> clear removes only entries."""
    store = Store(tmp_path)
    store.put("ab" + "0" * 62, result)
    store.put("cd" + "1" * 62, result)
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "ab" / "photo.jpg").write_text("mine")
    (tmp_path / "ab" / ("ab" + "2" * 62 + ".txt")).write_text("mine, despite the name")
    assert store.clear() == 2
    assert (tmp_path / "notes.txt").is_file() and (tmp_path / "ab" / "photo.jpg").is_file()
    assert (tmp_path / "ab" / ("ab" + "2" * 62 + ".txt")).is_file()
    assert not (tmp_path / "cd").exists()               # emptied shard folders go
    assert (tmp_path / MARKER).is_file()                 # still a cache
    assert Store(tmp_path).info()["renders"] == 0


def test_clear_of_the_default_cache_from_before_markers(tmp_path, monkeypatch):
    """the default cache folder written by format 1 (no marker, per-AOV EXRs) -> clear removes its entries, nothing else."""
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path))
    shard = tmp_path / "renders" / "ab"
    shard.mkdir(parents=True)
    key = "ab" + "d" * 62
    for name in (f"{key}.exr", f"{key}.json", f"{key}.diffuse.R.exr", "mine.txt"):
        (shard / name).write_text("x")
    assert Store().clear() == 0                         # format 1 entries are not intact entries of format 2
    assert sorted(p.name for p in shard.iterdir()) == ["mine.txt"]


def test_clear_of_a_file_is_refused(tmp_path):
    """`--cache` naming a regular file -> InputError, the file kept."""
    path = tmp_path / "report.pdf"
    path.write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        Store(path).clear()
    assert path.read_text() == "x"


# -- 2. a user's XML is keyed by every file it loads ----------------------------------------------

def test_editing_the_mesh_gives_a_new_render(user_scene, tmp_path):
    """a user's XML whose OBJ mesh is edited after a cached render -> a new key and a new image, not the old one."""
    store = Store(tmp_path / "cache")
    before = store.render(user_scene, "path", spp=1)
    (tmp_path / "mesh.obj").write_text(SMALL_QUAD)
    after = store.render(user_scene, "path", spp=1)
    assert store.misses == 2 and store.hits == 0
    assert (after.image > 0).sum() < (before.image > 0).sum()    # the smaller quad covers fewer pixels
    assert store.render(user_scene, "path", spp=1).provenance == after.provenance and store.hits == 1


def test_editing_an_included_file_or_texture_changes_the_key(user_scene, tmp_path):
    """an <include>d XML or a bitmap texture edited -> the render key changes; the XML's bytes alone did not."""
    (tmp_path / "part.xml").write_text('<scene version="3.0.0"><bsdf type="diffuse" id="x"/></scene>')
    (tmp_path / "tex.png").write_bytes(b"one")
    user_scene.write_text(XML.format(mesh="mesh.obj", extra='<include filename="part.xml"/>'
                                     '<texture type="bitmap" id="t"><string name="filename" value="tex.png"/></texture>'))
    spec = SceneSpec.of(user_scene)
    first = render_key(spec, "path", 1, 0)
    (tmp_path / "part.xml").write_text('<scene version="3.0.0"><bsdf type="conductor" id="x"/></scene>')
    second = render_key(spec, "path", 1, 0)
    (tmp_path / "tex.png").write_bytes(b"two")
    third = render_key(spec, "path", 1, 0)
    assert len({first, second, third}) == 3
    files = [p.name for _, p in scenefiles.scene_files(user_scene)]
    assert files == ["scene.xml", "mesh.obj", "part.xml", "tex.png"]


def test_a_search_path_tag_resolves_meshes_as_mitsuba_does(tmp_path):
    """<path value="../common"/> (Mitsuba's data scenes) and an include that names meshes/q.obj -> keyed by that mesh, not 'not a file'."""
    (tmp_path / "common" / "meshes").mkdir(parents=True)
    (tmp_path / "scenes" / "include").mkdir(parents=True)
    mesh = tmp_path / "common" / "meshes" / "q.obj"
    mesh.write_text(QUAD)
    (tmp_path / "scenes" / "include" / "part.xml").write_text(
        '<scene version="3.0.0"><shape type="obj"><string name="filename" value="meshes/q.obj"/></shape></scene>')
    xml = tmp_path / "scenes" / "s.xml"
    xml.write_text('<scene version="3.0.0"><path value="../common"/><include filename="include/part.xml"/></scene>')
    found = [(written, path) for written, path in scenefiles.scene_files(xml)]
    assert found[-1] == ("meshes/q.obj", mesh.resolve()) and len(found) == 3
    before = scenefiles.content_key(xml)
    mesh.write_text(SMALL_QUAD)
    assert scenefiles.content_key(xml) != before


def test_an_unkeyable_scene_is_warned_about_once_per_command(tmp_path, monkeypatch, result, user_scene):
    """four renders of one scene that cannot be keyed (a compare: reference halves, method, ambient fit) -> one 'not cached' warning."""
    store = Store(tmp_path / "cache")
    monkeypatch.setattr("compare.engine.store._UNKEYABLE_WARNED", set())

    def unkeyable(*args, **kwargs):
        raise scenefiles.Unkeyable("once.xml: references 'y.obj', which is not a file")
    monkeypatch.setattr(scenefiles, "content_key", unkeyable)
    monkeypatch.setattr("compare.engine.store.render", lambda *a, **k: result)
    with pytest.warns(UserWarning) as caught:
        for seed in range(4):
            store.render(user_scene, "path", spp=1, seed=seed)
    assert [str(w.message) for w in caught] == ["not cached: once.xml: references 'y.obj', which is not a file"]


def test_a_mesh_named_by_a_parameter_is_keyed_by_that_file(tmp_path):
    """filename="$mesh" with mesh=a.obj or b.obj -> each keyed by its own file's contents; no value -> Unkeyable."""
    (tmp_path / "a.obj").write_text(QUAD)
    (tmp_path / "b.obj").write_text(SMALL_QUAD)
    xml = tmp_path / "s.xml"
    xml.write_text(XML.format(mesh="$mesh", extra=""))
    assert scenefiles.content_key(xml, {"mesh": "a.obj"}) != scenefiles.content_key(xml, {"mesh": "b.obj"})
    with pytest.raises(scenefiles.Unkeyable, match=r"\$mesh"):
        scenefiles.content_key(xml)


def test_an_unresolvable_reference_is_rendered_but_not_cached(tmp_path, monkeypatch, result, user_scene):
    """a scene whose referenced file cannot be identified -> rendered, not cached, one 'not cached' warning."""
    store = Store(tmp_path / "cache")

    def unkeyable(*args, **kwargs):
        raise scenefiles.Unkeyable("s.xml: references 'x.obj', which is not a file")
    monkeypatch.setattr(scenefiles, "content_key", unkeyable)
    monkeypatch.setattr("compare.engine.store.render", lambda *a, **k: result)
    with pytest.warns(UserWarning, match="not cached: s.xml: references 'x.obj'"):
        assert store.render(user_scene, "path", spp=1) is result
    assert not (tmp_path / "cache").exists()


def test_the_loaded_scene_cache_sees_an_edited_mesh(user_scene, tmp_path):
    """the same XML loaded twice in one process with its mesh edited in between -> two different scenes (lru_cache key has the content)."""
    spec = SceneSpec.of(user_scene)
    first = render_mod.load_scene(spec)
    assert render_mod.load_scene(spec) is first
    (tmp_path / "mesh.obj").write_text(SMALL_QUAD)
    assert render_mod.load_scene(spec) is not first
    assert render_mod._load.cache_info().maxsize == render_mod.LOADED_SCENES


# -- 3. a bad entry is a miss, never an error ---------------------------------------------------

@pytest.mark.parametrize("sidecar", ["{}", "[]", "null", '"x"', '{"format": 2}', "{", ""])
def test_an_incomplete_sidecar_is_a_miss_and_is_replaced(tmp_path, result, sidecar):
    """a sidecar that is {} / [] / null / a string / missing fields / torn / empty -> get() is a miss; put() replaces it."""
    store = Store(tmp_path)
    key = "ef" + "3" * 62
    store.put(key, result)
    exr, side = store._paths(key)
    side.write_text(sidecar)
    assert store.get(key) is None and store.info()["renders"] == 0
    store.put(key, result)
    assert np.array_equal(store.get(key).image, result.image)


@pytest.mark.parametrize("damage", ["truncate", "delete", "flip-a-byte"])
def test_a_damaged_exr_is_a_miss_and_the_render_is_redone(tmp_path, damage):
    """the EXR truncated, deleted or with one byte changed (AOVs included: one file) -> a miss; render() redoes and replaces it."""
    store = Store(tmp_path)
    first = store.render("lit-plane", "local:aovs=diffuse", spp=1, resolution=8)
    exr = next(tmp_path.rglob("*.exr"))
    data = exr.read_bytes()
    if damage == "truncate":
        exr.write_bytes(data[: len(data) // 2])
    elif damage == "delete":
        exr.unlink()
    else:
        exr.write_bytes(data[:-20] + bytes([data[-20] ^ 0xFF]) + data[-19:])
    again = store.render("lit-plane", "local:aovs=diffuse", spp=1, resolution=8)
    assert store.misses == 2 and store.hits == 0
    assert np.array_equal(again.image, first.image) and sorted(again.aovs) == sorted(first.aovs)
    assert store.render("lit-plane", "local:aovs=diffuse", spp=1, resolution=8) is not None and store.hits == 1


def test_an_empty_folder_where_an_entry_belongs_is_replaced(tmp_path, result):
    """an empty folder named <key>.exr / <key>.json -> a miss, then put() replaces it with the entry."""
    store = Store(tmp_path)
    key = "aa" + "4" * 62
    exr, side = store._paths(key)
    exr.mkdir(parents=True)
    side.mkdir()
    assert store.get(key) is None
    store.put(key, result)
    assert exr.is_file() and side.is_file() and store.get(key) is not None


def test_a_non_empty_folder_in_the_way_is_left_alone(tmp_path, monkeypatch, result):
    """a non-empty folder where an entry belongs -> the render is still returned, one 'not cached' warning, the folder kept."""
    store = Store(tmp_path)
    monkeypatch.setattr("compare.engine.store.render", lambda *a, **k: result)
    spec = SceneSpec.of("lit-plane", resolution=8)
    exr, _ = store._paths(render_key(spec, "local", 1, 0))
    exr.mkdir(parents=True)
    (exr / "keep.txt").write_text("x")
    with pytest.warns(UserWarning, match="render not cached"):
        assert store.render(spec, "local", spp=1) is result
    assert (exr / "keep.txt").is_file()


def test_info_counts_only_real_entries(tmp_path, result):
    """junk .json files, a sidecar without EXR, leftover temporaries -> `cache info` counts only intact entries."""
    store = Store(tmp_path)
    store.put("ab" + "5" * 62, result)
    (tmp_path / "junk.json").write_text("{}")
    (tmp_path / "ab" / "notes.json").write_text("{}")
    (tmp_path / "ab" / ("ab" + "6" * 62 + ".json")).write_text(
        json.dumps({"format": 2, "exr_sha256": "0" * 64, "exr_bytes": 10, "aovs": []}))   # no EXR beside it
    (tmp_path / "ab" / (".ab" + "7" * 62 + ".exr.x1y2z3.exr")).write_bytes(b"partial")
    info = store.info()
    assert info["renders"] == 1 and info["marked"]


def test_killed_writers_temporaries_are_swept_once_old(tmp_path, result):
    """temporaries of a killed writer -> one older than TEMP_MAX_AGE_S is swept on the next put, a young one (a live writer) kept."""
    store = Store(tmp_path)
    store.put("ab" + "8" * 62, result)
    old = tmp_path / "ab" / (".ab" + "9" * 62 + ".exr.old123.exr")
    young = tmp_path / "ab" / (".ab" + "9" * 62 + ".json.new456.json")
    old.write_bytes(b"partial")
    young.write_bytes(b"partial")
    stale = time.time() - TEMP_MAX_AGE_S - 60
    os.utime(old, (stale, stale))
    Store(tmp_path).put("ab" + "a" * 62, result)
    assert not old.exists() and young.exists()


# -- section 5: one multi-channel EXR per render ---------------------------------------------------

def test_one_multichannel_exr_per_render_with_metadata(tmp_path, result):
    """a render with AOVs -> exactly one EXR (R, G, B + AOV channels) and one sidecar; spp, seed, seconds in the EXR header."""
    store = Store(tmp_path)
    key = "bb" + "b" * 62
    store.put(key, result)
    assert entry_files(tmp_path) == [f"bb/{key}.exr", f"bb/{key}.json"]
    image, aovs, attributes = read_render_exr(tmp_path / "bb" / f"{key}.exr")
    assert np.array_equal(image.view(np.uint32), result.image.view(np.uint32))
    assert sorted(aovs) == sorted(result.aovs) and {"diffuse.R", "diffuse.G", "diffuse.B"} <= set(aovs)
    for name in aovs:
        assert np.array_equal(aovs[name], result.aovs[name])
    assert int(attributes["spp"]) == 1 and int(attributes["seed"]) == 0
    assert float(attributes["seconds"]) == result.seconds
    assert json.loads(attributes["lightgap_provenance"]) == result.provenance


def test_the_largest_seed_survives_the_exr_header(tmp_path, result):
    """seed 2^32-1 (beyond a 32-bit EXR int) and exact seconds -> read back unchanged from the store."""
    store = Store(tmp_path)
    big = Render(result.image, result.aovs, 0.1234567890123, result.spp, render_mod.MAX_SEED, result.provenance)
    store.put("cc" + "c" * 62, big)
    back = store.get("cc" + "c" * 62)
    assert back.seed == render_mod.MAX_SEED and back.seconds == 0.1234567890123


# -- item 13, section 5/6 of issue 11: the render call ---------------------------------------------

def test_a_nan_light_intensity_names_the_parameter(user_scene, tmp_path):
    """a NaN light intensity written in a user's XML -> InputError naming the file and the NaN's parameter, not an internal cache file."""
    user_scene.write_text(user_scene.read_text().replace('<default name="power" value="10"/>',
                                                         '<default name="power" value="nan"/>'))
    store = Store(tmp_path / "cache")
    with pytest.raises(InputError) as info:
        store.render(user_scene, "path", spp=1)
    message = str(info.value)
    assert str(user_scene) in message and "'power'" in message and "NaN or infinite" in message
    assert "renders" not in message and ".exr" not in message
    assert Store(tmp_path / "cache").info()["renders"] == 0


def test_a_nan_parameter_override_is_refused_by_name(user_scene, tmp_path):
    """power=nan given as a parameter of a user's XML -> InputError naming 'power', before loading or rendering."""
    with pytest.raises(InputError, match=r"parameter 'power' = nan is NaN or infinite"):
        Store(tmp_path / "cache").render(user_scene, "path", spp=1, power="nan")
    assert Store(tmp_path / "cache").info()["renders"] == 0


def test_nan_pixels_name_the_render():
    """a render whose pixels come out NaN although no parameter is (a plugin's arithmetic) -> InputError naming scene and method."""
    spec = SceneSpec.of("lit-plane", resolution=8)
    scene = render_mod.load_scene(spec)
    method = importlib.import_module("compare.engine.methods").parse("local")
    data = np.full((8, 8, 3), np.nan, np.float32)
    with pytest.raises(InputError, match=r"rendering 'lit-plane' with local gave 64 NaN or infinite pixel\(s\)"):
        render_mod._check_finite(data, scene, spec, method)


def test_non_mesh_warning_is_once_even_after_the_scene_is_reloaded():
    """flat shading of a scene with analytic shapes, reloaded (a new scene object, maybe a reused id) -> warned once, not per object."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        render("furnace", "local:shading=flat", 1, 3, resolution=8)
        render_mod._load.cache_clear()
        render("furnace", "local:shading=flat", 1, 3, resolution=8)
    assert len([w for w in caught if "needs triangle meshes" in str(w.message)]) == 1


@pytest.mark.parametrize("spp", ["²", "1.5", "-1", True, "", "0"])
def test_bad_spp_is_an_input_error(spp):
    """spp '²' (isdigit accepts it, int() does not), '1.5', '-1', True, '' or 0 -> InputError, never ValueError from int()."""
    with pytest.raises(InputError, match="spp must"):
        check_spp(spp)


@pytest.mark.parametrize("seed", [-1, render_mod.MAX_SEED + 1, "x"])
def test_bad_seed_is_an_input_error(seed):
    """seed -1, 2^32 or 'x' -> InputError naming the range 0..2^32-1."""
    with pytest.raises(InputError, match="seed must"):
        check_seed(seed)


def test_reason_is_the_plugins_own_message():
    """a Mitsuba error whose plugin message is its last line -> that line is what the error shows."""
    exc = RuntimeError("[xml.cpp:123] Error while loading plugin 'phong':\n  Traceback ...\nexponent must be > 0, got -1")
    assert render_mod.failure_reason(exc) == "exponent must be > 0, got -1"
    assert render_mod.failure_reason(RuntimeError("")) == "RuntimeError"


def test_a_zero_pixel_film_in_a_users_xml_is_refused_before_rendering(user_scene, tmp_path):
    """a user's XML with <integer name="width" value="0"/> -> InputError naming the film's size, not drjit's 'see above'."""
    user_scene.write_text(XML.format(mesh="mesh.obj", extra="").replace('name="width" value="8"', 'name="width" value="0"'))
    with pytest.raises(InputError, match=r"film is 0x8 pixels"):
        Store(tmp_path / "cache").render(user_scene, "path", spp=1)


def test_info_and_clear_of_a_missing_folder_create_nothing(tmp_path, capsys):
    """`cache info` / `cache clear` on a folder that does not exist -> 0 renders, exit 0, no folder created."""
    missing = tmp_path / "nope"
    assert cli(capsys, "cache", "info", "--cache", missing)[0] == 0
    code, out, _ = cli(capsys, "cache", "clear", "--cache", missing)
    assert code == 0 and "removed 0" in out and not missing.exists()


def test_clear_does_not_follow_a_symlinked_shard(tmp_path, result):
    """a shard folder that is a symlink to a user's folder holding entry-like names -> clear leaves the user's folder alone."""
    cache, elsewhere = tmp_path / "cache", tmp_path / "elsewhere"
    elsewhere.mkdir()
    victim = elsewhere / ("ab" + "e" * 62 + ".exr")
    victim.write_text("the user's")
    store = Store(cache)
    store.put("cd" + "f" * 62, result)
    (cache / "ab").symlink_to(elsewhere, target_is_directory=True)
    assert store.clear() == 1
    assert victim.read_text() == "the user's" and (cache / "ab").is_symlink()


def test_two_entries_whose_files_were_swapped_are_misses(tmp_path, monkeypatch):
    """the .exr and .json of the seed-0 and seed-1 entries swapped (each pair intact) -> render(seed=0) renders seed 0 again, one 'damaged' warning; never the seed-1 image."""
    import shutil
    from compare.engine import store as store_mod
    monkeypatch.setattr(store_mod, "_DAMAGED_WARNED", set())
    store = Store(tmp_path)
    first = store.render("lit-plane", "local", spp=1, seed=0, resolution=8)
    second = store.render("lit-plane", "local", spp=1, seed=1, resolution=8)
    assert not np.array_equal(first.image, second.image)
    spec = SceneSpec.of("lit-plane", resolution=8)
    paths = [store._paths(render_key(spec, "local", 1, seed)) for seed in (0, 1)]
    for a, b in zip(*paths):
        shutil.move(a, tmp_path / "x")
        shutil.move(b, a)
        shutil.move(tmp_path / "x", b)
    with pytest.warns(UserWarning, match="is damaged") as caught:
        again = store.render("lit-plane", "local", spp=1, seed=0, resolution=8)
        store.render("lit-plane", "local", spp=1, seed=1, resolution=8)
    assert again.seed == 0 and np.array_equal(again.image, first.image)
    assert len([w for w in caught if "is damaged" in str(w.message)]) == 2      # one per entry


def test_report_numbers_kept_in_an_unwritable_store_are_computed_and_not_cached(tmp_path, monkeypatch):
    """a report section's solve numbers (patch_mesh.stored_numbers) with a store whose writes fail -> the numbers, a 'not cached' warning, no exception"""
    from compare.lecture import patch_mesh, quality
    from compare.lecture.context import Context

    store = Store(tmp_path / "cache")
    monkeypatch.setattr(store, "put", lambda key, result: (_ for _ in ()).throw(OSError("disk full")))
    ctx = Context(tmp_path / "out", quality.get("draft"), store)
    spec = SceneSpec.of("cornell-box", resolution=8)
    calls = []
    with pytest.warns(UserWarning, match="not cached: disk full"):
        values = patch_mesh.stored_numbers(ctx, "noise", spec, "radiosity", lambda: calls.append(1) or {"noise": 0.5})
    assert values == {"noise": 0.5} and calls == [1]
