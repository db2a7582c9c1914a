"""Every numeric option states its range (issue 24 item 6): in each method's SPECS entry and in each command's --help."""

import math
import re

import pytest

from compare.cli.lightgap import build_parser
from compare.engine import methods
from local_shading.errors import InputError

NUMERIC_FLAGS = ("--spp", "--ref-spp", "--seed", "--seeds", "--spps", "--res", "--port", "--epsilon", "--repeats")
COMMANDS = ("compare", "render", "converge", "report", "explore")
RANGE = re.compile(r"\d+\.\.\d+|> 0")


def helps(command: str) -> dict:
    """{flag: its help text} of ``lightgap COMMAND``."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices[command]
    return {flag: action.help or "" for action in sub._actions for flag in action.option_strings}


@pytest.mark.parametrize("command", COMMANDS)
def test_every_numeric_option_states_its_range_in_help(command):
    """`lightgap COMMAND --help` for compare, render, converge, report, explore -> every --spp, --ref-spp, --seed, --seeds, --spps, --res, --port, --epsilon states its range (N..M)"""
    texts = helps(command)
    missing = [flag for flag in NUMERIC_FLAGS if flag in texts and not RANGE.search(texts[flag])]
    assert not missing, {flag: texts[flag] for flag in missing}


NUMERIC = [(name, key, option) for name, spec in methods.SPECS.items() for key, option in spec.options.items()
           if option.kind in ("int", "float", "rgb")]


@pytest.mark.parametrize("name, key, option", NUMERIC, ids=[f"{n}:{k}" for n, k, _ in NUMERIC])
def test_every_numeric_method_option_has_a_finite_range(name, key, option):
    """each numeric option of each method in SPECS (max_depth, rr_depth, rays, patches, iterations, light_samples, ...) -> a finite low and high, the value past each refused naming the option and the range"""
    assert option.low is not None and option.high is not None and math.isfinite(option.high), option
    step = 1 if option.kind == "int" else max(abs(option.high), 1.0) * 1e-3
    for outside in (option.low - step, option.high + step):
        value = int(outside) if option.kind == "int" else outside
        with pytest.raises(InputError, match=rf"'{key}' = .* is outside its range \["):
            methods.parse({"name": name, key: value})


def test_bdpt_depth_1000_is_refused_before_anything_is_built():
    """bdpt:max_depth=1000 (no answer in 120 s, 3.1 GB at 200) -> refused by methods.parse naming max_depth and [-1, 32]"""
    with pytest.raises(InputError, match=r"max_depth' = 1000 is outside its range \[-1, 32\]"):
        methods.parse("bdpt:max_depth=1000")


def test_a_negative_fog_colour_is_refused_naming_the_option():
    """whitted:fog=exp2,fog_colour=-1,0,0 -> one InputError naming fog_colour and its range, before any render"""
    with pytest.raises(InputError, match=r"'fog_colour' = -1,0,0 is outside its range \[0, "):
        methods.parse("whitted:fog=exp2,fog_colour=-1,0,0")
    assert dict(methods.parse("whitted:fog=exp2,fog_colour=1,0.5,0").options)["fog_colour"] == "1.0,0.5,0.0"


def test_a_negative_fog_colour_in_a_users_xml_is_refused_by_the_plugin():
    """a user's XML (or load_dict) with local fog_colour='-1,0,0' -> an error naming fog_colour, no image with negative pixels"""
    import mitsuba as mi
    with pytest.raises(Exception, match="fog_colour must be >= 0"):
        mi.load_dict({"type": "local", "fog": "exp2", "fog_colour": "-1,0,0"})
