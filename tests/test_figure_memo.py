"""A warm report keeps the lecture's figures and images: compare/image/plots.figure_digest keys a matplotlib
figure by what it would draw, and compare/lecture figures.save / Context.image draw again only what changed.

Each test could fail: a digest that missed a change would keep a stale figure (the change tests), one that
kept process state (addresses, figure numbers) would redraw every figure in every build (the subprocess
test), and a save that drew anyway would call savefig (the counting tests)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from compare.engine.store import Store
from compare.image.plots import figure_digest, pyplot
from compare.lecture import figures, quality
from compare.lecture.context import Context
from compare.metrics import memo

_FIGURE = """
import numpy as np
from compare.image.plots import figure_digest, pyplot
plt = pyplot()
fig, axes = plt.subplots(1, 2, sharey=True)
axes[0].imshow(np.linspace(0, 1, 48).reshape(4, 4, 3))
axes[1].loglog([1, 10, 100], [1.0, 0.1, 0.01], label="relMSE")
axes[1].legend()
fig.suptitle("θ and α")
print(figure_digest(fig))
"""


def _figure(change: str = ""):
    """One figure with an image, a log-log line, a legend, a title; ``change`` alters one thing in it."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, sharey=True)
    image = np.linspace(0, 1, 48).reshape(4, 4, 3)
    if change == "pixel":
        image = image.copy()
        image[2, 1, 0] += 1e-6
    axes[0].imshow(image)
    axes[1].loglog([1, 10, 100], [1.0, 0.1, 0.01 if change != "data" else 0.011], label="relMSE",
                   color="C1" if change == "colour" else None)
    axes[1].legend()
    fig.suptitle("θ and α" if change != "text" else "θ and β")
    return fig


def test_the_same_figure_has_the_same_digest_in_two_processes_and_in_this_one():
    runs = [subprocess.run([sys.executable, "-c", _FIGURE], capture_output=True, text=True, check=True).stdout.strip()
            for _ in range(2)]
    here = figure_digest(_figure())
    pyplot().close("all")
    assert len(set(runs)) == 1 and runs[0] == here and len(here) == 64


@pytest.mark.parametrize("change", ["pixel", "data", "colour", "text"])
def test_a_figure_that_draws_anything_else_has_another_digest(change):
    plt = pyplot()
    same, other = figure_digest(_figure()), figure_digest(_figure(change))
    plt.close("all")
    assert same != other


def _counting_savefig(monkeypatch):
    calls = []
    from matplotlib.figure import Figure
    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)
    monkeypatch.setattr(Figure, "savefig", savefig)
    return calls


def test_a_saved_figure_is_drawn_again_only_when_it_or_its_files_changed(tmp_path, monkeypatch):
    calls = _counting_savefig(monkeypatch)
    png = tmp_path / "out" / "plot.png"
    png.parent.mkdir()
    with memo.remembering(tmp_path / "memo"):
        first = figures.save(_figure(), png)
        cold = {p.name: p.read_bytes() for p in first}
        assert len(calls) == 2 and sorted(cold) == ["plot.png", "plot.svg"]       # PNG and SVG drawn
        assert figures.save(_figure(), png) == first and len(calls) == 2          # kept: nothing drawn
        assert {p.name: p.read_bytes() for p in first} == cold
        figures.save(_figure("text"), png)                                        # another title: drawn
        assert len(calls) == 4
        png.with_suffix(".svg").unlink()                                          # a file gone: drawn
        figures.save(_figure("text"), png)
        assert len(calls) == 6 and png.with_suffix(".svg").is_file()
    figures.save(_figure("text"), png)                                            # no memo open: drawn
    assert len(calls) == 8


def test_a_lecture_image_is_written_again_only_when_its_pixels_or_exposure_changed(tmp_path, monkeypatch):
    from compare.lecture import context
    writes = []
    original = context._write_image
    monkeypatch.setattr(context, "_write_image", lambda *a: writes.append(a[1]) or original(*a))
    store = Store(tmp_path / "cache")
    ctx = Context(tmp_path / "out", quality.get("draft"), store)
    ctx.section = "phong-terms"
    image = np.full((6, 8, 3), 0.25, np.float32)
    with memo.remembering(store.metrics_root):
        assert ctx.image("a", image) == "phong-terms/a.png"
        png = (tmp_path / "out" / "phong-terms" / "a.png").read_bytes()
        ctx.image("a", image)
        assert writes == ["a"]
        ctx.image("a", image, exposure=1.0)
        assert writes == ["a", "a"] and (tmp_path / "out" / "phong-terms" / "a.png").read_bytes() != png
        ctx.image("a", image * 2, exposure=1.0)
        assert writes == ["a", "a", "a"]
    assert (tmp_path / "out" / "phong-terms" / "a.exr").is_file()


def test_a_formula_is_typeset_once_per_machine_and_read_back_as_it_was(tmp_path, monkeypatch):
    from compare.lecture import formulas
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path))
    formulas.svg.cache_clear()
    tex = r"I = k_a I_a + k_d \max(L\cdot N, 0)"
    first = formulas.svg(tex)
    assert formulas.tex_of(first) == tex and len(list((tmp_path / "formulas").glob("*.svg"))) == 1
    formulas.svg.cache_clear()                         # a new process: only the folder is left

    def refuse(*args):
        raise AssertionError("typeset again although kept")
    monkeypatch.setattr(formulas, "_typeset", refuse)
    assert formulas.svg(tex) == first
    formulas.svg.cache_clear()
    with pytest.raises(AssertionError):                # another size is another picture
        formulas.svg(tex, 12.0)
    formulas.svg.cache_clear()
