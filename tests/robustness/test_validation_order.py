"""Every argument is checked before the first render (issue 24 item 16): a bad --res or --spp is refused at once, nothing rendered."""

import importlib

import mitsuba as mi
import pytest

from compare.cli import main

render_mod = importlib.import_module("compare.engine.render")


@pytest.fixture
def no_render(monkeypatch):
    """Rendering fails the test: Mitsuba's render and lightgap's render_loaded raise if called."""
    calls = []

    def refuse(*args, **kwargs):
        calls.append(args[:1])
        raise AssertionError("a render started before every argument was checked")
    monkeypatch.setattr(mi, "render", refuse)
    monkeypatch.setattr(render_mod, "render_loaded", refuse)
    return calls


@pytest.mark.parametrize("args, part", [
    (["report", "--scenes", "lit-plane", "--res", "0"], "--res"),
    (["report", "--scenes", "lit-plane", "--res", "abc"], "--res"),
    (["report", "--scenes", "lit-plane", "--spp", "0"], "spp"),
    (["report", "--scenes", "lit-plane", "--ref-spp", "abc"], "spp"),
    (["compare", "lit-plane", "--res", "0"], "resolution"),
    (["compare", "lit-plane", "--res", "abc"], "resolution"),
    (["compare", "lit-plane", "--seed", "1.5"], "seed"),
    (["compare", "lit-plane", "--methods", "whitted:fog=exp2,fog_colour=-1,0,0"], "fog_colour"),
    (["render", "lit-plane", "--res", "0", "-o", "{tmp}/x.exr"], "resolution"),
    (["render", "lit-plane", "--seed", "-1", "-o", "{tmp}/x.exr"], "seed"),
    (["render", "lit-plane", "--method", "whitted:fog=exp2,fog_colour=-1,0,0", "-o", "{tmp}/x.exr"], "fog_colour"),
    (["render", "cornell-box", "--method", "bdpt:max_depth=1000", "-o", "{tmp}/x.exr"], "max_depth"),
    (["converge", "lit-plane", "--res", "abc", "--methods", "local"], "resolution"),
    (["converge", "lit-plane", "--seeds", "0", "--methods", "local"], "seeds"),
])
def test_bad_arguments_are_refused_before_any_render(args, part, tmp_path, capsys, no_render):
    """`report --scenes lit-plane --res 0` (or abc), a bad --spp/--seed/--seeds, fog_colour=-1,0,0, bdpt:max_depth=1000 -> exit 2, one line naming it, no render started"""
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if args[0] in ("report", "compare", "converge"):
        args += ["--out", str(tmp_path / "out")]
    code = main(args + ["--cache", str(tmp_path / "cache")])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert no_render == [], "rendered before refusing"
    assert code == 2 and len(err) == 1 and err[0].startswith("lightgap: error:") and part in err[0], err
