"""The metric memo (compare/metrics/memo.py) and a warm `lightgap compare`: what a cold run computed and drew
is read back exactly, and a warm run's table and files are the cold run's, byte for byte."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import shutil

import numpy as np
import pytest

from compare import metrics
from compare.cli import main
from compare.engine.store import Store
from compare.image import display
from compare.metrics import memo

NAMES = ["mse", "relmse", "ssim", "flip", "missing_energy"]


def _pair(seed=1, size=24):
    rng = np.random.default_rng(seed)
    reference = rng.uniform(0.05, 1.0, (size, size, 3)).astype(np.float32)
    test = (reference * rng.uniform(0.5, 1.2, (size, size, 3))).astype(np.float32)
    return reference, test


def _refusing(monkeypatch, names):
    """Make each named metric fail if it is evaluated (same signature, so the same options and key): a memo
    hit must not evaluate it."""
    for name in names:
        metric = metrics.METRICS[name]

        @functools.wraps(metric.unchecked)
        def refuse(*args, **kwargs):
            raise AssertionError("evaluated although remembered")
        monkeypatch.setitem(metrics.METRICS, name, dataclasses.replace(metric, unchecked=refuse))


def test_a_remembered_metric_is_read_back_exactly_without_evaluating_it(tmp_path, monkeypatch):
    reference, test = _pair()
    plain, plain_maps = metrics.compute(reference, test, NAMES, return_maps=True, epsilon=0.01)
    with memo.remembering(tmp_path):
        cold = metrics.compute(reference, test, NAMES, return_maps=True, epsilon=0.01)
    _refusing(monkeypatch, NAMES)
    with memo.remembering(tmp_path):
        warm, warm_maps = metrics.compute(reference, test, NAMES, return_maps=True, epsilon=0.01)
    assert cold[0] == plain and warm == plain                      # bit for bit: floats compare exactly
    assert all(type(warm[n]) is float for n in NAMES)
    assert np.array_equal(warm_maps["flip"], plain_maps["flip"]) and warm_maps["flip"].dtype == plain_maps["flip"].dtype


def test_another_pixel_or_option_is_a_miss(tmp_path):
    reference, test = _pair()
    changed = test.copy()
    changed[3, 4, 1] += 0.25
    with memo.remembering(tmp_path):
        first = metrics.compute(reference, test, ["relmse"], epsilon=0.01)
        other_pixel = metrics.compute(reference, changed, ["relmse"], epsilon=0.01)
        other_epsilon = metrics.compute(reference, test, ["relmse"], epsilon=0.5)
    assert other_pixel == metrics.compute(reference, changed, ["relmse"], epsilon=0.01) != first
    assert other_epsilon == metrics.compute(reference, test, ["relmse"], epsilon=0.5) != first
    assert len(list(tmp_path.rglob("*.json"))) == 3


def test_an_undefined_value_is_remembered_with_its_reason(tmp_path, monkeypatch):
    black = np.zeros((8, 8, 3), np.float32)
    test = np.full((8, 8, 3), 0.5, np.float32)
    with memo.remembering(tmp_path):
        cold = metrics.compute(black, test, ["missing_energy"])["missing_energy"]
    _refusing(monkeypatch, ["missing_energy"])
    with memo.remembering(tmp_path):
        warm = metrics.compute(black, test, ["missing_energy"])["missing_energy"]
    assert isinstance(cold, metrics.Undefined) and isinstance(warm, metrics.Undefined) and warm.reason == cold.reason


def test_a_torn_entry_is_computed_again(tmp_path):
    reference, test = _pair()
    with memo.remembering(tmp_path):
        expected = metrics.compute(reference, test, ["mse"])
    (entry,) = tmp_path.rglob("*.json")
    whole = entry.read_bytes()
    entry.write_bytes(whole[:len(whole) // 2])
    with memo.remembering(tmp_path):
        assert metrics.compute(reference, test, ["mse"]) == expected
    assert entry.read_bytes() == whole                                 # written again, whole


def test_a_torn_map_is_computed_again(tmp_path):
    reference, test = _pair()
    with memo.remembering(tmp_path):
        expected = metrics.compute(reference, test, ["flip"], return_maps=True)
    (array,) = tmp_path.rglob("*.npy")
    whole = array.read_bytes()
    array.write_bytes(whole[:-100])
    with memo.remembering(tmp_path):
        values, drawn = metrics.compute(reference, test, ["flip"], return_maps=True)
    assert values == expected[0] and np.array_equal(drawn["flip"], expected[1]["flip"])
    assert array.read_bytes() == whole


def test_a_drawn_file_is_drawn_again_only_when_it_changed(tmp_path):
    out, calls = tmp_path / "out", []
    out.mkdir()

    def write():
        calls.append(1)
        (out / "a.txt").write_text("drawn")
        return [out / "a.txt"]

    image = np.ones((4, 4, 3), np.float32)
    with memo.remembering(tmp_path / "memo"):
        memo.drawn(out, "a", (image,), write)
        memo.drawn(out, "a", (image,), write)
        assert len(calls) == 1
        (out / "a.txt").write_text("edited by hand")
        memo.drawn(out, "a", (image,), write)
        assert len(calls) == 2 and (out / "a.txt").read_text() == "drawn"
        memo.drawn(out, "a", (image * 2,), write)                     # other inputs: drawn
        assert len(calls) == 3
        previous = display.set_current(display.Display(exposure=1.0))  # --exposure 1: other PNGs, drawn
        try:
            memo.drawn(out, "a", (image * 2,), write)
        finally:
            display.set_current(previous)
        assert len(calls) == 4


@pytest.fixture(scope="module")
def cold_and_warm(tmp_path_factory):
    """`lightgap compare cornell-box` (small) cold, then warm into the same folder and into a new one."""
    root = tmp_path_factory.mktemp("warm")
    argv = ["compare", "cornell-box", "--res", "24", "--spp", "2", "--ref-spp", "8", "--cache", str(root / "cache"), "-q"]
    outputs = {}
    for run, folder in (("cold", "a"), ("warm", "a"), ("warm_new", "b")):
        text = io.StringIO()
        with contextlib.redirect_stdout(text):
            assert main(argv + ["--out", str(root / folder)]) == 0
        files = {p.name: p.read_bytes() for p in sorted((root / folder).iterdir())}
        outputs[run] = (text.getvalue(), files, sorted((root / "cache" / "metrics").rglob("*.*")))
    return root, outputs


def test_a_warm_compare_prints_and_writes_what_the_cold_one_did(cold_and_warm):
    root, outputs = cold_and_warm
    cold_text, cold_files, cold_memo = outputs["cold"]
    assert "local" in cold_text and len(cold_files) >= 20
    for run, folder in (("warm", "a"), ("warm_new", "b")):
        text, files, remembered = outputs[run]
        assert text == cold_text
        # every file byte for byte (metrics.json lists the files by their path, so names the folder)
        files["metrics.json"] = files["metrics.json"].replace(str(root / folder).encode(), str(root / "a").encode())
        assert files == cold_files
        assert remembered == cold_memo                                  # nothing measured anew


def test_clearing_the_store_clears_the_metric_memo(cold_and_warm, tmp_path):
    root, _ = cold_and_warm
    shutil.copytree(root / "cache", tmp_path / "cache")
    store = Store(tmp_path / "cache")
    assert any(store.metrics_root.rglob("*.npy")) and any(store.metrics_root.rglob("*.json"))
    assert store.info()["bytes"] > sum(p.stat().st_size for p in store.root.glob("??/*"))
    store.clear()
    assert not store.metrics_root.exists()


def _counting(monkeypatch, names) -> dict:
    """Count the evaluations of each named metric (same signature, so the same options and key)."""
    calls = dict.fromkeys(names, 0)

    def counted(name, unchecked):
        @functools.wraps(unchecked)
        def count(*args, **kwargs):
            calls[name] += 1
            return unchecked(*args, **kwargs)
        return count
    for name in names:
        metric = metrics.METRICS[name]
        monkeypatch.setitem(metrics.METRICS, name, dataclasses.replace(metric, unchecked=counted(name, metric.unchecked)))
    return calls


def test_the_lectures_metric_is_remembered_in_the_store_and_read_back_exactly(tmp_path, monkeypatch):
    """The lecture's ``ctx.metric`` (compare/lecture/context.py) goes through the memo in the store's metrics/
    folder, as ``lightgap compare`` does: each value equals the metric called directly, bit for bit, and a warm
    build (a new Context on the same store) evaluates none of them again; the dry pass evaluates nothing."""
    from compare.lecture import quality
    from compare.lecture.context import Context
    reference, test = _pair()
    region = np.zeros(reference.shape[:2], bool)
    region[4:12, 2:20] = True
    cases = [("relmse", {}), ("relmse", {"mask": region}), ("relmse", {"epsilon": 0.5}), ("mse", {}),
             ("missing_energy", {}), ("missing_reflected", {"emitters": region}), ("flip", {})]
    direct = [metrics.METRICS[name].function(reference, test, **options) for name, options in cases]
    calls = _counting(monkeypatch, {name for name, _ in cases})
    draft = quality.get("draft")
    assert Context(tmp_path / "out", draft, Store(tmp_path / "cache"), dry=True).metric("flip", reference, test) == 0.0
    cold = [Context(tmp_path / "out", draft, Store(tmp_path / "cache")).metric(name, reference, test, **options)
            for name, options in cases]
    assert cold == direct and all(type(v) is float for v in cold)
    computed = dict(calls)          # (missing_reflected evaluates missing_energy inside: counted there too)
    assert computed == {"relmse": 3, "mse": 1, "missing_energy": 2, "missing_reflected": 1, "flip": 1}
    assert len(list((tmp_path / "cache" / "metrics").rglob("*.json"))) == len(cases)
    warm = [Context(tmp_path / "out", draft, Store(tmp_path / "cache")).metric(name, reference, test, **options)
            for name, options in cases]
    assert warm == direct                                                # read back exactly
    assert calls == computed                                             # and nothing computed again


def test_flip_after_display_is_remembered_inside_the_memo_and_read_back_exactly(tmp_path, monkeypatch):
    """FLIP after each display (the lecture's camera-response numbers, measured through ``ctx.measured``) is
    remembered row by row: inside :func:`memo.remembering` a second evaluation runs no FLIP and returns the
    rows computed without the memo, exactly."""
    import flip_evaluator
    reference, test = _pair(seed=3)
    plain = metrics.flip_after_display(reference, test)
    runs = []
    original = flip_evaluator.evaluate
    monkeypatch.setattr(flip_evaluator, "evaluate", lambda *args, **kwargs: runs.append(1) or original(*args, **kwargs))
    with memo.remembering(tmp_path):
        cold = metrics.flip_after_display(reference, test)
    evaluated = len(runs)
    assert evaluated >= len(plain)               # one LDR-FLIP per display, HDR-FLIP one per exposure
    with memo.remembering(tmp_path):
        warm = metrics.flip_after_display(reference, test)
    assert cold == plain and warm == plain and len(runs) == evaluated
    shown = [display.Display(-1.0, "aces")]          # another display is another key
    with memo.remembering(tmp_path):
        other = metrics.flip_after_display(reference, test, shown)
    assert len(runs) == evaluated + 1 and other[0]["flip_ldr"] == metrics.flip_after_display(reference, test, shown)[0]["flip_ldr"]
