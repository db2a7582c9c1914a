"""Bad sweep specs and arguments of `lightgap sweep` (issue 24, items 9 10 11 19): one line, exit 2, nothing rendered."""

import json

import pytest

from compare import sweep
from compare.cli import main
from compare.sweep.spec import parse_values
from local_shading.errors import InputError

MAX_FILE_BYTES = 1 << 20          # the stated limit of a sweep file (compare.sweep.spec.MAX_FILE_BYTES)


def refused(capsys, argv, *fragments):
    """Run ``lightgap ARGV`` in this process: exit 2 and one `lightgap: error:` line holding every fragment."""
    code = main([str(a) for a in argv])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("lightgap: error: "), (code, lines)
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


QUICK = ["--methods", "local", "--metrics", "mse", "--res", "8", "--spp", "1", "--ref-spp", "2", "-q"]


@pytest.mark.parametrize("values", ["1:2:inf", "1:2:nan", "1:2:1e400", "1:2:-inf"])
def test_a_range_with_an_infinite_or_nan_count_is_one_line(capsys, tmp_path, values):
    """sweep lit-plane --param intensity=1:2:inf (or nan, 1e400) -> exit 2, one line 'n must be a whole number'"""
    refused(capsys, ["sweep", "lit-plane", "--param", f"intensity={values}", *QUICK, "--out", tmp_path / "o",
                     "--cache", tmp_path / "c"], "intensity", "n must be a whole number")
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("values", ["1:2:inf", "1:2:nan"])
def test_a_range_with_an_infinite_count_is_an_input_error_through_the_api(values):
    """sweep.spec_from with grid intensity='1:2:inf' or '1:2:nan' -> InputError (not OverflowError/ValueError)"""
    with pytest.raises(InputError, match="n must be a whole number"):
        sweep.spec_from({"scene": "lit-plane", "grid": {"intensity": values}})
    with pytest.raises(InputError, match="n must be a whole number"):
        parse_values(values)


def test_a_range_whose_span_overflows_gives_finite_values():
    """--param x=1e308:-1e308:3 (b - a overflows to -inf) -> 1e308, 0, -1e308, not nan and -inf"""
    assert parse_values("1e308:-1e308:3") == [1e308, 0.0, -1e308]
    assert parse_values("-1.7976931348623157e308:1.7976931348623157e308:3")[1] == 0.0


def test_a_range_whose_last_step_would_overflow_is_finite():
    """--param x=0:1e308:3 ((b - a)·2 overflows before the division) -> 0, 5e307, 1e308, never inf"""
    assert parse_values("0:1e308:3") == [0.0, 5e307, 1e308]


def test_a_huge_count_is_named_as_given():
    """--param intensity=1:2:1e308 -> one line quoting '1e308 values', not a 309-digit number"""
    with pytest.raises(InputError, match=r"1e308 values is more than 10000$"):
        parse_values("1:2:1e308")


@pytest.mark.parametrize("params", ["resolution=16", ["resolution=16"], [["resolution", 16]], 16, None])
def test_params_that_are_not_a_table_are_one_line(capsys, tmp_path, params):
    """a sweep file whose params is a text, a list or a number (with --set too) -> exit 2, 'params: must be a table'"""
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"scene": "lit-plane", "params": params, "grid": {"intensity": [1, 2]}}))
    refused(capsys, ["sweep", "--spec", path, "--set", "albedo=0.5", "--out", tmp_path / "o"],
            "params: must be a table")
    refused(capsys, ["sweep", path, "--out", tmp_path / "o"], "params: must be a table")
    with pytest.raises(InputError, match="params: must be a table"):
        sweep.spec_from({"scene": "lit-plane", "params": params, "grid": {"intensity": [1, 2]}})


@pytest.mark.parametrize("grid", ["intensity=1,2", ["intensity=1,2"], 3])
def test_a_grid_that_is_not_a_table_is_one_line(capsys, tmp_path, grid):
    """a sweep file whose grid is a text or a list, with --param too -> exit 2, 'grid: must be a table'"""
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"scene": "lit-plane", "grid": grid}))
    refused(capsys, ["sweep", "--spec", path, "--param", "albedo=0.2,0.4", "--out", tmp_path / "o"],
            "grid: must be a table")


@pytest.mark.parametrize("data", [None, [], "cornell-box", 3])
def test_a_spec_that_is_not_a_table_is_an_input_error(data):
    """sweep.spec_from(None / [] / 'text' / 3) -> InputError, not AttributeError/TypeError"""
    with pytest.raises(InputError, match="a sweep is a table"):
        sweep.spec_from(data)


def test_spec_from_dev_zero_is_refused_at_the_size_limit(capsys, tmp_path):
    """sweep --spec /dev/zero (endless) -> exit 2, one line naming the 1 MiB limit, after reading at most 1 MiB"""
    refused(capsys, ["sweep", "--spec", "/dev/zero", "--out", tmp_path / "o"], "/dev/zero", "at most 1048576 bytes")


def test_a_spec_file_over_the_size_limit_is_refused(capsys, tmp_path):
    """a 1 MiB + 1 byte sweep file (valid JSON, padded with spaces) -> exit 2, one line; one of exactly 1 MiB is read"""
    body = json.dumps({"scene": "lit-plane", "grid": {"intensity": [1]}})
    path = tmp_path / "big.json"
    path.write_text(body + " " * (MAX_FILE_BYTES + 1 - len(body)))
    refused(capsys, ["sweep", "--spec", path, "--out", tmp_path / "o"], "at most 1048576 bytes")
    path.write_text(body + " " * (MAX_FILE_BYTES - len(body)))
    assert sweep.load(path).points() == [{"intensity": 1.0}]


DEEP = {
    "json-list": "[" * 50000,
    "json-object": '{"scene": "lit-plane", "grid": ' + '{"a": ' * 3000 + "1" + "}" * 3000 + "}",
    "toml-array": "scene = 'lit-plane'\nx = " + "[" * 3000 + "]" * 3000 + "\n",
    "toml-inline": "scene = 'lit-plane'\nx = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n",
    "toml-dotted": "scene = 'lit-plane'\n[grid." + ".".join(["a"] * 3000) + "]\nb = [1]\n",
}


@pytest.mark.parametrize("name", list(DEEP))
def test_deeply_nested_spec_files_are_one_line(capsys, tmp_path, name):
    """a sweep file nested 3000 levels (JSON '['*50000, TOML arrays, inline or dotted tables) -> exit 2, 'nested too deeply'"""
    path = tmp_path / f"deep.{name.split('-')[0]}"
    path.write_text(DEEP[name])
    refused(capsys, ["sweep", "--spec", path, "--out", tmp_path / "o"], "nested too deeply")


def test_a_deeply_nested_dict_through_the_api_is_an_input_error():
    """sweep.spec_from with a grid value nested 3000 lists deep (built in Python) -> InputError, not RecursionError"""
    value = [1.0]
    for _ in range(3000):
        value = [value]
    with pytest.raises(InputError, match="nested too deeply"):
        sweep.spec_from({"scene": "lit-plane", "grid": {"intensity": value}})


def test_a_parameter_swept_twice_on_the_command_line_is_refused(capsys, tmp_path):
    """sweep --param intensity=1,2 --param intensity=3,4 -> exit 2, 'intensity: is swept twice' (not only 3,4)"""
    refused(capsys, ["sweep", "lit-plane", "--param", "intensity=1,2", "--param", "intensity=3,4", *QUICK,
                     "--out", tmp_path / "o", "--cache", tmp_path / "c"], "--param intensity: is swept twice")
    assert not (tmp_path / "c").exists()


def test_a_parameter_set_twice_on_the_command_line_is_refused(capsys, tmp_path):
    """sweep --set albedo=0.2 --set albedo=0.4 -> exit 2, 'albedo: is given twice'"""
    refused(capsys, ["sweep", "lit-plane", "--param", "intensity=1,2", "--set", "albedo=0.2", "--set", "albedo=0.4",
                     "--out", tmp_path / "o"], "--set albedo: is given twice")


def test_the_command_line_still_overrides_a_file(tmp_path, monkeypatch):
    """a file sweeping local.ambient as a nested table, --param local.ambient=0.3 -> the command line's values, once"""
    from compare.cli import sweep as sweep_cli
    path = tmp_path / "s.toml"
    path.write_text("scene = 'lit-plane'\nmethods = ['local']\n[grid.local]\nambient = [0.1, 0.2]\n")
    parser_args = type("A", (), {"spec": str(path), "target": None, "set": [], "res": None,
                                 "param": ["local.ambient=0.3"], "methods": None, "metrics": None, "spp": None,
                                 "ref_spp": None, "seed": None, "repeats": None, "epsilon": None})
    spec = sweep.spec_from(sweep_cli._data_from_args(parser_args))
    assert spec.points() == [{"local.ambient": 0.3}]


def test_duplicate_json_keys_are_refused(capsys, tmp_path):
    """a JSON sweep file with "intensity" twice in grid (json keeps the last) -> exit 2, 'given twice'"""
    path = tmp_path / "s.json"
    path.write_text('{"scene": "lit-plane", "grid": {"intensity": [1, 2], "intensity": [3, 4]}}')
    refused(capsys, ["sweep", path, "--out", tmp_path / "o"], "'intensity' is given twice")
    path.write_text('{"scene": "lit-plane", "scene": "cornell-box", "grid": {"intensity": [1]}}')
    refused(capsys, ["sweep", path, "--out", tmp_path / "o"], "'scene' is given twice")


def test_two_spellings_of_one_key_are_swept_twice(capsys, tmp_path):
    """a JSON grid with "local.ambient" and {"local": {"ambient"}} (one key, two spellings) -> exit 2, 'swept twice'"""
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"scene": "lit-plane", "grid": {"local.ambient": [0.1], "local": {"ambient": [0.2]}}}))
    refused(capsys, ["sweep", path, "--out", tmp_path / "o"], "local.ambient: is swept twice")


def test_json_nan_and_infinity_are_not_json(capsys, tmp_path):
    """a JSON sweep file with NaN or Infinity (Python's json accepts them) -> exit 2, 'is not JSON'"""
    path = tmp_path / "s.json"
    path.write_text('{"scene": "lit-plane", "grid": {"intensity": [1, Infinity]}}')
    refused(capsys, ["sweep", path, "--out", tmp_path / "o"], "Infinity is not JSON")


@pytest.mark.parametrize("scenes", [["lit-plane", "lit-plane"], ["lit-plane", " lit-plane"], "lit-plane,lit-plane"])
def test_a_scene_listed_twice_is_refused(scenes):
    """a sweep of scenes lit-plane,lit-plane (both tasks' rows would carry one label) -> InputError 'listed twice'"""
    with pytest.raises(InputError, match="a scene is listed twice"):
        sweep.spec_from({"scenes": scenes, "grid": {"intensity": [1]}})


def test_one_xml_file_under_two_spellings_is_listed_twice(tmp_path, monkeypatch):
    """scenes a.xml and ./a.xml (one file) -> InputError 'listed twice'"""
    (tmp_path / "a.xml").write_text("<scene version='3.0.0'/>")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="a scene is listed twice"):
        sweep.spec_from({"scenes": ["a.xml", "./a.xml"], "grid": {"x.y": [1]}})


@pytest.mark.parametrize("scene", ["x" * 5000 + ".xml", "a\x00.xml"])
def test_an_impossible_xml_path_is_no_such_file(scene):
    """a scene path of 5000 characters or with a NUL byte -> InputError 'no such file', not OSError/ValueError"""
    with pytest.raises(InputError, match="no such file"):
        sweep.spec_from({"scene": scene, "grid": {"x.y": [1]}})


@pytest.mark.parametrize("methods, message", [
    ([{"name": ["local"]}], "a table with a name"),
    ([{"name": "local", 1: 2}], "a table with a name"),
])
def test_a_method_table_without_a_text_name_is_refused(methods, message):
    """a method table whose name is a list, or with a key that is not a text -> InputError, not TypeError"""
    with pytest.raises(InputError, match=message):
        sweep.spec_from({"scene": "lit-plane", "methods": methods, "grid": {"intensity": [1]}})


def test_params_with_a_key_that_is_not_a_text_are_refused():
    """params {1: 2} (built in Python) -> InputError 'params: must be a table', not TypeError"""
    with pytest.raises(InputError, match="params: must be a table"):
        sweep.spec_from({"scene": "lit-plane", "params": {1: 2}, "grid": {"intensity": [1]}})


@pytest.mark.parametrize("value", [2 ** 2000, 1e39, [1e39, 1, 1], [2 ** 200, 1, 1]])
def test_a_raw_number_beyond_float32_is_refused_before_loading(capsys, tmp_path, value):
    """a raw mi.traverse value 2**2000 or 1e39 (drjit: TypeError; float32: inf) -> exit 2, one line naming the 32-bit bound"""
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"scene": "cornell-box", "params": {"resolution": 8}, "methods": ["local"],
                                "metrics": ["mse"], "spp": 1, "ref_spp": 2, "grid": {"box.exponent": [value]}}))
    refused(capsys, ["sweep", path, "--out", tmp_path / "o", "--cache", tmp_path / "c"],
            "box.exponent: raw mi.traverse numbers must be finite and at most 3.4e+38")
    assert not (tmp_path / "c").exists()
