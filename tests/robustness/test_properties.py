"""Property-based tests (issue 24): every parser a user reaches returns a valid value or raises the one
InputError, never anything else: the explorer's JSON messages, method texts with options, --inset, memo.json."""

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from compare.engine import methods
from compare.research import calibrate, measure, memo as memo_mod
from compare.research.plan import parse_inset
from local_shading.errors import InputError

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
from compare.explore import messages, session  # noqa: E402

SOME = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.floats(allow_nan=True),
                    st.text(max_size=12))
JSON = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                                         max_size=4), max_leaves=12)
SCENE_NAMES = st.sampled_from(["lit-plane", "cornell-box", "kitchen", "", "fog"])
PARAM_NAMES = st.sampled_from(["resolution", "albedo", "intensity", "wall_albedo", "material", "x"])
METHOD_WORDS = st.sampled_from(list(methods.NAMES) + ["depth:2", "bdpt:max_depth=1000", "local:fog_colour=-1,0,0",
                                                      "whitted:fog=exp2,fog_colour=1,0,0", "path:max_depth=1e9",
                                                      "radiosity:patches=0", "local:ambient=nan", "x"])
VIEWS = st.fixed_dictionaries({}, optional={
    "type": st.sampled_from(["view", "save", "ladder", 3]),
    "scene": st.one_of(SCENE_NAMES, SCALARS),
    "params": st.one_of(st.dictionaries(PARAM_NAMES, st.one_of(SCALARS, st.lists(SCALARS, max_size=4)), max_size=3),
                        JSON),
    "methods": st.one_of(st.lists(METHOD_WORDS, min_size=0, max_size=3), JSON),
    "exposure": st.one_of(SCALARS, st.floats(-20, 20)),
    "tonemap": st.one_of(st.sampled_from(["clip", "aces", "sepia"]), SCALARS),
    "spp": st.one_of(SCALARS, st.integers(0, 5000)), "max_spp": st.one_of(SCALARS, st.integers(0, 5000)),
    "seed": SCALARS, "pane": st.one_of(st.sampled_from(["a", "b", "c"]), SCALARS),
    "max_depth": SCALARS, "ladder_spp": SCALARS})


def value_or_input_error(function, *args):
    try:
        return function(*args)
    except InputError as exc:
        assert str(exc) and "\n" not in str(exc), repr(exc)
        return None


@SOME
@given(st.one_of(VIEWS, JSON))
def test_explorer_view_messages(data):
    """any JSON value as an explorer view message (HTTP body or WebSocket) -> a View within the work budget, or one InputError line"""
    text = json.dumps(data)
    parsed = value_or_input_error(messages.parse_json, text)
    if parsed is None:
        return
    for key in ("type", "seed", "pane", "max_depth", "ladder_spp"):
        parsed.pop(key, None)
    view = value_or_input_error(session.parse_view, parsed)
    if view is not None:
        assert len(view.methods) == 2 and 1 <= view.spp <= session.MAX_GLOBAL_SPP
        for m in view.methods:
            assert session.frame_work(view, m, session.FRAME_SPP) <= session.MAX_FRAME_WORK or m.side != "global"


@SOME
@given(st.recursive(st.just(1), lambda inner: st.lists(inner, min_size=1, max_size=1)
                    | st.dictionaries(st.just("k"), inner, min_size=1), max_leaves=60),
       st.integers(0, 3000))
def test_nested_messages(data, brackets):
    """JSON nested to any depth (and '[' * N) -> parsed when at most MAX_NESTING deep, else one InputError line"""
    for text in (json.dumps({"scene": data}), "[" * brackets):
        parsed = value_or_input_error(messages.parse_json, text)
        assert parsed is None or messages.nesting(parsed) <= session.MAX_NESTING


@SOME
@given(SCALARS, st.sampled_from(["seed", "spp"]))
def test_explorer_seeds_follow_the_cli(value, what):
    """any JSON scalar as the explorer's seed or spp -> the CLI's own value for its text, or one InputError line"""
    from compare.engine.render import MAX_SEED, check_seed, check_spp
    check = check_seed if what == "seed" else check_spp
    got = value_or_input_error(lambda v: check(session.cli_text(v, what)), value)
    if got is not None:
        assert isinstance(got, int) and not isinstance(value, (bool, float)) and 0 <= got <= MAX_SEED


OPTION_VALUES = st.one_of(st.integers(-10 ** 6, 10 ** 6), st.floats(), st.text(max_size=10),
                          st.sampled_from(["1,0,0", "-1,0,0", "0.5", "inf", "nan", "1e999", "true", "-1"]))


@SOME
@given(st.sampled_from(sorted(methods.SPECS)), st.dictionaries(
    st.sampled_from(sorted({k for s in methods.SPECS.values() for k in s.options} | {"bogus"})), OPTION_VALUES,
    max_size=3), st.booleans())
def test_method_texts_with_options(name, options, as_text):
    """a method with any options (as text 'name:k=v,...' or as a dict) -> a Method inside every stated range whose label parses back to it, or one InputError line"""
    if as_text:
        spec = name + (":" + ",".join(f"{k}={v}" for k, v in options.items()) if options else "")
    else:
        spec = {"name": name, **options}
    method = value_or_input_error(methods.parse, spec)
    if method is None:
        return
    allowed = methods.SPECS[name].options
    for key, value in method.options:
        option = allowed[key]
        numbers = ([float(v) for v in value.split(",")] if option.kind == "rgb"
                   else [value] if option.kind in ("int", "float") else [])
        assert all(option.low <= v <= option.high and math.isfinite(v) for v in numbers), (key, value)
    assert methods.parse(method.label) == method


@SOME
@given(st.one_of(st.text(max_size=30), st.from_regex(r"[-0-9, .x]{0,20}", fullmatch=True)))
def test_inset_texts(text):
    """any text as --inset -> (x, y, w, h) whole pixels with w, h >= 1, None, or one InputError line"""
    inset = value_or_input_error(parse_inset, text)
    if inset is not None:
        assert len(inset) == 4 and all(isinstance(v, int) for v in inset) and inset[2] >= 1 and inset[3] >= 1


CALIBRATION = {"method": "path", "spp": 16, "seconds_per_spp": 0.01, "overhead_s": 0.1,
               "points": [[4, 0.14], [16, 0.26]], "capped": False}
ROW = {"method": "path", "side": "global", "spp": 16, "seconds": 0.5, "values": {"mse": 0.1},
       "uncertainty": {"mse": 0.01}, "undefined": {}, "within_reference_noise": None}


def tampered(entry: dict):
    """``entry`` with one field replaced by any JSON, removed, or the whole entry any JSON."""
    return st.one_of(JSON, st.builds(lambda k, v: {**entry, k: v}, st.sampled_from(sorted(entry)), JSON),
                     st.builds(lambda k: {x: y for x, y in entry.items() if x != k}, st.sampled_from(sorted(entry))))


@SOME
@given(st.one_of(JSON, st.builds(lambda c, r: {"format": memo_mod.FORMAT, "entries": {"c": c, "r": r}},
                                 tampered(CALIBRATION), tampered(ROW))))
def test_memo_files(tmp_path_factory, content):
    """any memo.json (entries as strings, spp 'many', 2^40 or -7, a missing field, any JSON) -> each entry decoded or ignored with a note, never an exception"""
    folder = tmp_path_factory.mktemp("memo")
    (folder / memo_mod.NAME).write_text(json.dumps(content), encoding="utf-8")
    memo = memo_mod.Memo(folder)
    calibration = memo.get("c", calibrate.Calibration.from_memo)
    row = memo.get("r", lambda d: measure._row(d, "path"))
    if calibration is not None:
        assert 1 <= calibration.spp and calibration.reused
    if row is not None:
        assert row.spp >= 1 and math.isfinite(row.seconds)
