"""The render cache on a full disk (issue 24 item 22): a failed write costs the caching, never the command."""

import json

import pytest

from compare.cli import main
from compare.engine import store as store_mod
from compare.engine import methods
from compare.engine.render import SceneSpec, render
from compare.engine.store import Store, render_key


def full_disk(*args, **kwargs):
    raise RuntimeError("Failed to write pixel data")


@pytest.fixture(scope="module")
def result():
    return render("lit-plane", "local", 1, 0, resolution=8)


def test_a_full_disk_under_the_cache_raises_oserror_and_leaves_no_entry(tmp_path, monkeypatch, result):
    """Store.put when OpenEXR raises RuntimeError 'Failed to write pixel data' -> OSError naming it (as an unwritable folder), no EXR or sidecar left, get() a miss"""
    monkeypatch.setattr(store_mod, "write_render_exr", full_disk)
    store = Store(tmp_path / "cache")
    key = render_key(SceneSpec.of("lit-plane", resolution=8), methods.parse("local"), 1, 0)
    with pytest.raises(OSError, match="Failed to write pixel data"):
        store.put(key, result)
    assert [p.name for p in (tmp_path / "cache").rglob("*") if p.suffix in (".exr", ".json")] == []
    assert store.get(key) is None


def test_a_full_disk_under_the_cache_is_a_warning_for_compare(tmp_path, monkeypatch, capsys):
    """`compare lit-plane` whose every cache write fails with OpenEXR's 'Failed to write pixel data' -> exit 0, results written, a 'render not cached' warning"""
    monkeypatch.setattr(store_mod, "write_render_exr", full_disk)
    out = tmp_path / "out"
    code = main(["compare", "lit-plane", "--res", "8", "--spp", "1", "--ref-spp", "2", "--methods", "local",
                 "--metrics", "mse", "--out", str(out), "--cache", str(tmp_path / "cache"), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "not cached" in captured.err and "Failed to write pixel data" in captured.err, captured.err
    assert "mse" in json.dumps(json.loads(captured.out))
