"""Fuzzing the parsers of what a user types: arbitrary text ends in a value or in InputError, nothing else.

Each parser is fed text from Hypothesis (any Unicode, and text built from the parser's own
alphabet so that it gets past the first check); a ValueError, KeyError, OverflowError or
TypeError escaping would be a traceback for the user."""

import argparse

from hypothesis import given, settings, strategies as st

import mitsuba_scenes
from compare.cli import lightgap as cli
from compare.engine import methods
from local_shading.errors import InputError
from local_shading.params import NUMBER_KINDS, parse_bool, parse_number
from mitsuba_scenes.registry import parse_resolution

ANY_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=40)
METHOD_TEXT = st.from_regex(r"[a-z_:=,.0-9 ²-]{0,40}", fullmatch=True) | st.lists(
    st.sampled_from(list(methods.NAMES) + ["depth:3", "shading=flat", "aovs=diffuse", "specular", "depth",
                                           "shadows=false", "light_samples=1e9", "ambient=nan", "max_depth=-5",
                                           "=", ":", ",", ""]), max_size=6).map(",".join)
NUMBER_TEXT = st.from_regex(r"[-+0-9.,eExinfa_ ²]{0,20}", fullmatch=True)
VALUES = st.one_of(ANY_TEXT, NUMBER_TEXT, st.floats(), st.integers(), st.booleans(), st.none(),
                   st.lists(st.one_of(st.floats(), st.integers(), NUMBER_TEXT), max_size=4))
FUZZ = settings(max_examples=300, deadline=None)


def only_input_errors(function, *args):
    try:
        return function(*args)
    except InputError:
        return None


@FUZZ
@given(st.one_of(ANY_TEXT, METHOD_TEXT))
def test_method_lists(text):
    """arbitrary text as --methods -> a list of Methods whose labels parse back, or InputError only."""
    parsed = only_input_errors(methods.parse_list, text)
    if parsed is not None:
        assert methods.parse_list(",".join(m.label for m in parsed)) == parsed


@FUZZ
@given(st.one_of(ANY_TEXT, METHOD_TEXT))
def test_single_methods(text):
    """arbitrary text as --method -> a Method with a Mitsuba integrator dict, or InputError only."""
    method = only_input_errors(methods.parse, text)
    if method is not None:
        assert method.integrator()["type"] in {spec.integrator for spec in methods.SPECS.values()}


@FUZZ
@given(st.lists(st.one_of(ANY_TEXT, st.tuples(st.sampled_from(["albedo", "material", "resolution",
                                                                 "wall_albedo", "light", "x"]),
                                                NUMBER_TEXT).map("=".join)), max_size=4),
       st.one_of(st.none(), NUMBER_TEXT))
def test_scene_parameters_from_set(items, res):
    """arbitrary `--set NAME=VALUE` items (and --res) for a teaching scene -> validated parameters, or InputError only."""
    args = argparse.Namespace(set=items, res=res)
    params = only_input_errors(cli._scene_params, args)
    if params is not None:
        only_input_errors(mitsuba_scenes.validate, "cornell-box", params)


@FUZZ
@given(st.one_of(ANY_TEXT, NUMBER_TEXT, st.integers(), st.floats(), st.lists(st.one_of(st.integers(),
                                                                                    st.floats()), max_size=3)))
def test_resolutions(value):
    """arbitrary --res text, numbers or lists -> (width, height) with 1 <= side <= 8192, or InputError only."""
    size = only_input_errors(parse_resolution, value)
    if size is not None:
        assert all(isinstance(s, int) and 1 <= s <= 8192 for s in size)


@FUZZ
@given(VALUES, st.sampled_from(NUMBER_KINDS))
def test_numbers(value, kind):
    """arbitrary text and Python values as a float, int or RGB parameter -> finite numbers, or InputError only."""
    number = only_input_errors(parse_number, value, "x", kind)
    if number is not None:
        values = number if kind == "rgb" else [number]
        assert all(v == v and abs(v) != float("inf") for v in values)


@FUZZ
@given(VALUES)
def test_booleans(value):
    """arbitrary text and Python values as a boolean option -> True or False, or InputError only."""
    assert only_input_errors(parse_bool, value, "x") in (True, False, None)
