"""Method lists, method options and the parameter parsers: what a user types after --methods and --set."""

import pytest

from compare.engine import methods
from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_number
from mitsuba_scenes.registry import parse_resolution


def labels(text):
    return [m.label for m in methods.parse_list(text)]


def test_a_method_named_twice_with_options():
    """`--methods local,local:shadows=false` -> two methods, the second without shadow rays."""
    first, second = methods.parse_list("local,local:shadows=false")
    assert first.integrator() == {"type": "local"}
    assert second.integrator() == {"type": "local", "shadows": False}


def test_two_shading_modes_in_one_list():
    """`--methods local:shading=flat,local:shading=gouraud` -> two local methods, one per shading mode."""
    assert labels("local:shading=flat,local:shading=gouraud") == ["local:shading=flat", "local:shading=gouraud"]


def test_a_list_option_inside_a_method_list():
    """`local:aovs=diffuse,specular,path` -> local with both AOVs, then path (a bare AOV name continues aovs)."""
    local, path = methods.parse_list("local:aovs=diffuse,specular,path")
    assert dict(local.options) == {"aovs": "diffuse,specular"} and path.name == "path"


def test_depth_as_an_aov_name_is_not_a_method():
    """`local:aovs=diffuse,depth` -> one method with the depth AOV (depth alone is no method: it needs :K)."""
    assert labels("local:aovs=diffuse,depth") == ["local:aovs=diffuse,depth"]
    assert labels("local:aovs=normals,depth:3") == ["local:aovs=normals", "depth:3"]


def test_an_option_after_a_bare_method_joins_it():
    """`local,shadows=false,path` -> the option belongs to the method before it."""
    assert labels("local,shadows=false,path") == ["local:shadows=false", "path"]


def test_an_unknown_name_in_a_list_is_named():
    """`--methods local,magic` -> "unknown method 'magic'" (not an option error of local)."""
    with pytest.raises(InputError, match="unknown method 'magic'"):
        methods.parse_list("local,magic")


@pytest.mark.parametrize("text", ["", " ", ",,", [], " , "])
def test_an_empty_method_list_is_refused(text):
    """`--methods ''` or ',,' -> "no method named", not an empty comparison."""
    with pytest.raises(InputError, match="no method named"):
        methods.parse_list(text)


def test_method_lists_round_trip_through_their_labels():
    """the labels of a parsed list joined by commas -> the same methods again."""
    parsed = methods.parse_list("local:aovs=diffuse,specular,shadows=false,depth:3,hide_emitters=true,"
                                "whitted:ambient=0.2,ptracer")
    assert methods.parse_list(",".join(m.label for m in parsed)) == parsed


@pytest.mark.parametrize("text, message", [
    ("local:light_samples=1000000000", r"light_samples' = 1000000000 is outside its range \[1, 256\]"),
    ("whitted:specular_depth=100000", r"outside its range \[0, 64\]"),
    ("local:ambient=-1", r"outside its range \[0, \d+\]"),
    ("path:max_depth=-2", r"outside its range \[-1, \d+\]"),
    ("path:rr_depth=0", r"outside its range \[1, \d+\]"),
    ("direct:emitter_samples=-1", r"outside its range \[0, \d+\]"),
])
def test_option_values_outside_their_range(text, message):
    """light_samples=1e9, specular_depth=1e5, a negative ambient or depth -> refused, naming the range."""
    with pytest.raises(InputError, match=message):
        methods.parse(text)


@pytest.mark.parametrize("text", ["local:ambient=inf", "local:ambient=nan", "local:ambient=1e400",
                                  "path:max_depth=²", "path:max_depth=3.5", "local:shadows=maybe"])
def test_non_numbers_and_non_booleans_in_options(text):
    """ambient=inf/nan/1e400, max_depth=²/3.5, shadows=maybe -> one InputError line, never a ValueError of int()."""
    with pytest.raises(InputError) as info:
        methods.parse(text)
    assert "\n" not in str(info.value) and type(info.value) is InputError


def test_adding_a_method_is_one_entry(monkeypatch):
    """a new Spec in methods.SPECS -> parsed, labelled and turned into its integrator with no other change."""
    spec = methods.Spec("volpath", "global", {"max_depth": methods.Option("int", -1)}, {"max_depth": -1})
    monkeypatch.setitem(methods.SPECS, "volpath", spec)
    method = methods.parse("volpath:max_depth=5")
    assert method.integrator() == {"type": "volpath", "max_depth": 5} and method.side == "global"
    assert methods.parse(method.label) == method and labels("local,volpath") == ["local", "volpath"]


def test_ptracer_through_an_orthographic_camera():
    """ptracer and an orthographic camera -> refused before rendering, saying why and what to use."""
    with pytest.raises(InputError, match="orthographic camera.*use path"):
        methods.parse("ptracer").check_sensor("OrthographicCamera", "lit-plane")
    methods.parse("path").check_sensor("OrthographicCamera", "lit-plane")      # path can


@pytest.mark.parametrize("value, expected", [("true", True), ("FALSE", False), (" off ", False), ("1", True),
                                             ("no", False), (True, True), (False, False)])
def test_booleans_are_parsed_as_booleans(value, expected):
    """'false', 'FALSE', ' off ', '0', 'no' -> False (not bool('false') == True); 'true', '1' -> True."""
    assert parse_bool(value, "x") is expected


@pytest.mark.parametrize("value, kind, expected", [("3.0", "int", 3), ("12345678901234567891", "int",
                                                   12345678901234567891), ("0.5", "rgb", [0.5] * 3),
                                                  ("0.1, 0.2 0.3", "rgb", [0.1, 0.2, 0.3]), ((1, 2, 3), "rgb",
                                                   [1.0, 2.0, 3.0]), (" 2.5 ", "float", 2.5)])
def test_numbers_in_every_written_form(value, kind, expected):
    """'3.0' as int, a 20-digit int, '0.5' or '0.1, 0.2 0.3' as RGB -> the number(s), exact."""
    assert parse_number(value, "x", kind) == expected


@pytest.mark.parametrize("value, kind, message", [("inf", "float", "finite"), ("nan", "rgb", "finite"),
                                                  ("2.5", "int", "whole number"), ("1,2", "rgb", "three"),
                                                  ("1 2", "float", "single number"), ("", "float", "single"),
                                                  (None, "float", "must be float"), ("²", "int", "whole")])
def test_bad_numbers_are_one_input_error(value, kind, message):
    """inf, nan, 2.5 as int, two RGB values, '', None, '²' -> InputError naming what is wrong."""
    with pytest.raises(InputError, match=message):
        parse_number(value, "x", kind)


@pytest.mark.parametrize("text", ["abc", "0", "0x5", "8193", "64x", "x", "1e3", "nan", "inf", "64x48x2", "-4"])
def test_bad_resolutions(text):
    """--res abc/0/0x5/8193/64x/1e3/nan/inf/64x48x2/-4 -> InputError, 'expected N or WxH' or the size range."""
    with pytest.raises(InputError):
        parse_resolution(text)
