"""Properties of the sweep's parsers (issue 24, "Also"): each returns a valid value or raises InputError, nothing else.

Hypothesis builds the inputs from each parser's own alphabet (ranges whose ends and counts are
inf, nan, 1e400 or huge; specs in JSON and in TOML nested past the depth limit; `--set` and
`--param` items; method texts with extreme options; results.csv files mixing valid rows with
tampered cells), so that they get past the first check."""

import argparse
import csv
import io
import json
import math

from hypothesis import HealthCheck, given, settings, strategies as st

from compare import sweep
from compare.cli import sweep as sweep_cli
from compare.engine import methods
from compare.sweep.plan import tasks
from compare.sweep.results import Results, columns, expected_cells, summarise
from compare.sweep.spec import MAX_DEPTH, parse_values
from local_shading.errors import InputError

PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

NUMBER = st.one_of(st.integers(-10**30, 10**30).map(str), st.floats().map(repr),
                   st.sampled_from(["inf", "-inf", "nan", "1e400", "-1e400", "0", "-0", "1e-400", "1_0", "0x10",
                                    "", " ", "²", "1.5.5", "Infinity"]))
END = st.one_of(st.integers(-5, 5).map(str), st.sampled_from(["1e308", "-1e308", "1.7976931348623157e308"]), NUMBER)
COUNT = st.one_of(st.sampled_from(["inf", "-inf", "nan", "1e400", "3", "1", "0", "-2", "2.5", "1e5", "10001"]), NUMBER)
RANGE = st.tuples(END, END, COUNT, st.sampled_from(["", ":lin", ":log", ":geo", ":"])).map(
    lambda t: f"{t[0]}:{t[1]}:{t[2]}{t[3]}")
VALUE_TEXT = st.one_of(RANGE, st.lists(NUMBER, max_size=4).map(",".join), st.lists(NUMBER, max_size=4).map(";".join))


def only_input_errors(function, *args):
    try:
        return function(*args)
    except InputError:
        return None


@PROPERTY
@given(VALUE_TEXT)
def test_param_ranges(text):
    """--param values a:b:n[:log] with ends and counts inf, nan, 1e400, huge, or lists -> a non-empty list of finite values, or InputError"""
    values = only_input_errors(parse_values, text)
    if values is not None:
        assert values and all(math.isfinite(v) for v in values if isinstance(v, float))
        if ":" in text and text.count(":") >= 2 and all(isinstance(v, float) for v in values):
            assert len(values) <= sweep.spec.MAX_TASKS


SCALAR = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(), VALUE_TEXT,
                   st.text(st.characters(blacklist_categories=("Cs",)), max_size=10))
KEY = st.sampled_from(["scene", "scenes", "params", "grid", "zip", "methods", "metrics", "spp", "ref_spp", "seed",
                       "repeats", "epsilon", "intensity", "albedo", "resolution", "local", "ambient", "local.ambient",
                       "box.exponent", "name", "x"])
NESTED = st.recursive(SCALAR, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(KEY, inner, max_size=3),
                      max_leaves=10)


def deep(value, depth: int, as_table: bool):
    for _ in range(depth):
        value = {"a": value} if as_table else [value]
    return value


def spec_strategy(depths):
    """Sweep specs: a scene, a grid (values nested ``depths`` deep among them), any other field."""
    nested_deep = st.builds(deep, NESTED, depths, st.booleans())
    return st.fixed_dictionaries(
        {"scene": st.sampled_from(["lit-plane", "cornell-box", "nope", ""]),
         "grid": st.one_of(st.dictionaries(KEY, st.one_of(NESTED, nested_deep), max_size=2), nested_deep, NESTED)},
        optional={"params": st.one_of(st.dictionaries(KEY, NESTED, max_size=2), NESTED),
                  "methods": st.one_of(NESTED, st.just("local,path")),
                  "zip": NESTED, "spp": NESTED, "repeats": NESTED, "x": nested_deep})


SPEC = spec_strategy(st.integers(MAX_DEPTH - 4, MAX_DEPTH + 8))            # serialisable: json.dumps recurses
SPEC_DEEP = spec_strategy(st.one_of(st.integers(MAX_DEPTH - 4, MAX_DEPTH + 8), st.sampled_from([1500, 3000])))


def toml_value(value) -> str:
    """``value`` as a TOML value (inline tables for dicts; None, which TOML lacks, as a text)."""
    if value is None:
        return '"none"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, (int, str)):
        return json.dumps(value) if isinstance(value, str) else str(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def check_spec(result) -> None:
    if result is not None:
        assert result.task_count() >= 1 and all(isinstance(p, dict) for p in result.points())


@PROPERTY
@given(SPEC_DEEP)
def test_sweep_specs_as_dicts(data):
    """sweep.spec_from with any fields, nesting (to 3000 levels), NaN, 2**70 -> a Spec, or InputError"""
    check_spec(only_input_errors(sweep.spec_from, data))


@PROPERTY
@given(SPEC, st.sampled_from(["json", "toml"]))
def test_sweep_specs_as_files(tmp_path_factory, data, kind):
    """sweep files (JSON or TOML) with any fields and nesting, past the depth limit -> a Spec, or InputError"""
    path = tmp_path_factory.mktemp("spec") / f"s.{kind}"
    text = json.dumps(data) if kind == "json" else "\n".join(f"{json.dumps(k)} = {toml_value(v)}"
                                                             for k, v in data.items())
    path.write_text(text, encoding="utf-8")
    check_spec(only_input_errors(sweep.load, path))


ITEM_NAME = st.sampled_from(["intensity", "albedo", "resolution", "local.ambient", "box.exponent", "", " ", "=",
                             "x.y.z"])
ITEM = st.tuples(ITEM_NAME, st.one_of(VALUE_TEXT, NUMBER, st.text(max_size=8))).map("=".join) | st.text(max_size=12)


@PROPERTY
@given(st.lists(ITEM, max_size=3), st.lists(ITEM, max_size=3), st.one_of(st.none(), NUMBER),
       st.one_of(st.none(), st.sampled_from(["local", "local,path", "local:ambient=1e400", "nope", ","])),
       st.one_of(st.none(), SPEC))
def test_set_and_param_items(tmp_path_factory, set_items, param_items, res, method_text, file_spec):
    """sweep [--spec FILE] lit-plane with any --set and --param items (twice, empty names, 1e400) and --res -> a Spec, or InputError"""
    spec_file = None
    if file_spec is not None:
        spec_file = tmp_path_factory.mktemp("spec") / "s.json"
        spec_file.write_text(json.dumps(file_spec), encoding="utf-8")
    args = argparse.Namespace(spec=spec_file and str(spec_file), target="lit-plane", set=set_items, res=res,
                              param=param_items, methods=method_text, metrics=None, spp=None, ref_spp=None,
                              seed=None, repeats=None, epsilon=None)
    data = only_input_errors(sweep_cli._data_from_args, args)
    if data is not None:
        check_spec(only_input_errors(sweep.spec_from, data))
    names = [str(item).partition("=")[0].strip() for item in param_items]
    if len(set(names)) < len(names) and data is not None:
        raise AssertionError(f"a parameter swept twice was accepted: {param_items}")


OPTION = st.tuples(st.sampled_from(["ambient", "max_depth", "shadows", "light_samples", "spp", "rays", "patches",
                                    "aovs", "shading", "fog", "fog_colour", "x", ""]),
                   st.one_of(NUMBER, st.sampled_from(["true", "maybe", "1,2,3", "-1,0,0", "diffuse", ""]))
                   ).map("=".join)
METHOD = st.tuples(st.sampled_from(list(methods.NAMES) + ["depth:3", "voldepth:2", "nope", ""]),
                   st.lists(OPTION, max_size=3)).map(lambda t: ":".join([t[0], *t[1]]) if t[1] else t[0])


@PROPERTY
@given(st.lists(METHOD, min_size=0, max_size=3).map(",".join))
def test_method_texts(text):
    """method texts with extreme options (1e400, nan, huge depths, 'maybe') -> Methods whose labels parse back, or InputError"""
    parsed = only_input_errors(methods.parse_list, text)
    if parsed is not None:
        assert methods.parse_list(",".join(m.label for m in parsed)) == parsed


RESUME_SPEC = sweep.spec_from({"scene": "lit-plane", "params": {"resolution": 8}, "methods": ["local"],
                               "metrics": ["mse", "relmse"], "grid": {"intensity": [1, 2]}, "repeats": 2})
PAIRS = [("local", "mse"), ("local", "relmse")]
EXPECTED = expected_cells(RESUME_SPEC, tasks(RESUME_SPEC))
HEADER = columns(RESUME_SPEC.keys)


def valid_rows() -> list[dict]:
    rows = []
    for (scene, point, repeat), cells in EXPECTED.items():
        for method, metric in PAIRS:
            rows.append({**{c: "x" for c in HEADER}, "scene": scene, "point": point, "repeat": repeat, **cells,
                         "method": method, "metric": metric, "value": "0.5"})
    return rows


TAMPER = st.lists(st.tuples(st.integers(0, 7), st.sampled_from(HEADER),
                            st.one_of(NUMBER, st.text(max_size=6), st.sampled_from(["99", "apple", "\n", '"']))),
                  max_size=5)


@PROPERTY
@given(TAMPER, st.lists(st.integers(0, 7), max_size=6), st.text(max_size=40), st.booleans())
def test_results_csv_on_resume(tmp_path_factory, edits, extra, tail, keep_header):
    """results.csv with tampered cells, rows again, a torn or foreign tail, another header -> whole valid tasks kept, or InputError"""
    rows = valid_rows()
    for index, column, value in edits:
        rows[index][column] = value
    rows += [dict(rows[i]) for i in extra]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER if keep_header else HEADER[::-1])
    writer.writerows([[r[c] for c in HEADER] for r in rows])
    path = tmp_path_factory.mktemp("resume") / "results.csv"
    path.write_text(buffer.getvalue() + tail, encoding="utf-8")
    results = Results(path, RESUME_SPEC.keys, PAIRS, EXPECTED)
    done = only_input_errors(results.open)
    if done is None:
        return
    kept = results.read()
    assert done <= {(s, int(p), int(r)) for s, p, r in EXPECTED}
    assert len(kept) == len(done) * len(PAIRS)
    for r in kept:
        key = (r["scene"], r["point"], r["repeat"])
        assert all(r[c] == v for c, v in EXPECTED[key].items()) and (r["method"], r["metric"]) in PAIRS
    summarise(kept, RESUME_SPEC.keys)                    # every kept value is a number
    if keep_header and not edits and "\n" not in tail:      # nothing tampered: every task, once
        assert {(s, str(p), str(r)) for s, p, r in done} == set(EXPECTED)
