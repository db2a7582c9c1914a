"""Path depths of the path-tracing plugins (bdpt, lightpaths): one parser, local_shading.params.parse_depths.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import mitsuba as mi
import pytest

import global_shading  # noqa: F401  (registers bdpt and lightpaths)
from local_shading.errors import InputError
from local_shading.params import parse_depths
from tests.robustness.test_bdpt import loading_refusal

# the smallest bounded max_depth each plugin takes (bdpt: a path of at least one segment)
LOWEST = {"bdpt": 1, "lightpaths": 0}


@pytest.mark.parametrize("plugin", sorted(LOWEST))
def test_unbounded_depth_is_accepted(plugin):
    """max_depth=-1 (as an int or the XML string "-1") in bdpt or lightpaths -> loaded, unbounded, rr_depth 5"""
    for value in (-1, "-1"):
        integrator = mi.load_dict({"type": plugin, "max_depth": value})
        assert (integrator.max_depth, integrator.rr_depth) == (-1, 5)


@pytest.mark.parametrize("plugin", sorted(LOWEST))
def test_a_depth_below_minus_one_is_refused_with_the_range(plugin):
    """max_depth=-2 in bdpt or lightpaths -> InputError naming the plugin, max_depth and the range -1 or >= lowest"""
    assert loading_refusal({"type": plugin, "max_depth": -2}) == \
        f"{plugin}: max_depth must be -1 (unbounded) or >= {LOWEST[plugin]}, got -2"


@pytest.mark.parametrize("plugin", sorted(LOWEST))
@pytest.mark.parametrize("name, rule", [("max_depth", "-1 (unbounded) or >= {lowest}"), ("rr_depth", ">= 1")])
def test_a_depth_that_is_not_a_number_is_refused_with_the_range(plugin, name, rule):
    """max_depth or rr_depth="banana" in bdpt or lightpaths -> InputError naming the option and its range"""
    assert loading_refusal({"type": plugin, name: "banana"}) == \
        f"{plugin}: {name} must be a whole number, {rule.format(lowest=LOWEST[plugin])}, got 'banana'"


def test_rr_depth_below_one_is_refused():
    """rr_depth=0 in parse_depths -> InputError stating rr_depth >= 1"""
    with pytest.raises(InputError, match=r"^lightpaths: rr_depth must be >= 1, got 0$"):
        parse_depths({"rr_depth": 0}, "lightpaths")


def test_the_plugins_read_depths_as_the_parser_does():
    """max_depth="3", rr_depth="2.0" (XML text) in bdpt and lightpaths -> the parser's (3, 2) in both"""
    assert parse_depths({"max_depth": "3", "rr_depth": "2.0"}, "x") == (3, 2)
    for plugin in LOWEST:
        integrator = mi.load_dict({"type": plugin, "max_depth": "3", "rr_depth": "2.0"})
        assert (integrator.max_depth, integrator.rr_depth) == (3, 2)
