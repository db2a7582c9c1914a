"""What a sweep asks: scenes, swept parameters, methods, metrics, samples, repeats — parsed and validated.

A sweep comes from the command line (``--param wall_albedo=0.1:0.9:9``) or from a file
(TOML through the standard library's ``tomllib``, or JSON) with the same keys::

    scenes  = ["cornell-box"]                 # or scene = "cornell-box"
    methods = ["local", "local:ambient=0.05", "path"]
    metrics = ["relmse", "flip", "missing_energy"]
    spp = 16
    ref_spp = 256
    seed = 0
    repeats = 3                               # seeds seed, seed+1, ...: error bars
    [params]                                  # fixed scene parameters
    resolution = 64
    [grid]                                    # crossed: every combination
    wall_albedo = "0.1:0.9:9"                 # a:b:n linear, a:b:n:log geometric
    box_exponent = [10, 100, 1000]            # or a list
    [[zip]]                                   # zipped: the i-th values go together
    box_specular = [0.0, 0.1, 0.2]
    local.ambient = [0.0, 0.05, 0.1]          # a method option: METHOD.OPTION

A swept key is, in this order: a parameter of every scene (``mitsuba_scenes.describe``:
typed and ranged), a method option ``METHOD.OPTION`` (applied to each listed method of that
name), or a raw ``mi.traverse`` key (anything else with a dot, e.g. for a user's XML:
``box.exponent``; checked against the loaded scene by :mod:`compare.sweep.plan`).

:func:`validate` collects every error of a spec, each with its key, and raises them all in
one :class:`InputError` — before anything renders.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import re
from pathlib import Path

import mitsuba_scenes
from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine import methods as methods_mod
from ..engine.reference import check_ref_spp
from ..engine.render import check_seed, check_spp
from ..engine.scene_structure import Errors, key_kind

__all__ = ["Axis", "check_depth", "FIELDS", "flatten_table", "MAX_DEPTH", "MAX_FILE_BYTES", "MAX_REPEATS", "MAX_TASKS",
           "parse_values", "RANGE", "read_file", "Spec", "split_assignment", "validate"]

MAX_TASKS = 10_000          # scenes × points × repeats; above it a sweep is refused with its size
MAX_REPEATS = 1000
MAX_FILE_BYTES = 1 << 20    # a sweep file above 1 MiB is refused (``--spec /dev/zero`` reads no further)
MAX_DEPTH = 32              # nesting of tables and lists; a real spec needs ~7 (a 4x4 transform under a dotted key)
FIELDS = ("scene", "scenes", "params", "grid", "zip", "methods", "metrics", "spp", "ref_spp", "seed",
          "repeats", "epsilon")
RANGE = re.compile(r"^\s*([^:]+):([^:]+):([^:]+?)(?::(lin|log))?\s*$")


@dataclasses.dataclass(frozen=True)
class Axis:
    """Parameters that move together (one key: an ordinary crossed parameter; several: zipped)."""
    keys: tuple
    values: tuple          # one tuple of values per key, all of one length

    def __len__(self):
        return len(self.values[0])


@dataclasses.dataclass(frozen=True)
class Spec:
    scenes: tuple
    params: dict
    axes: tuple
    methods: tuple
    metrics: tuple
    spp: int = 16
    ref_spp: int = 256
    seed: int = 0
    repeats: int = 1
    epsilon: float = metrics_mod.RELMSE_EPSILON

    @property
    def keys(self) -> list:
        return [k for axis in self.axes for k in axis.keys]

    def points(self) -> list[dict]:
        """Every point of the grid (crossed axes, zipped keys together), in a fixed order."""
        per_axis = [[dict(zip(axis.keys, values)) for values in zip(*axis.values)] for axis in self.axes]
        return [{k: v for part in combo for k, v in part.items()} for combo in itertools.product(*per_axis)]

    def task_count(self) -> int:
        return len(self.scenes) * math.prod(len(a) for a in self.axes) * self.repeats

    def as_dict(self) -> dict:
        """The spec as plain data (what ``sweep.json`` stores and what a resume is checked against)."""
        return {"scenes": list(self.scenes), "params": self.params,
                "axes": [{k: list(v) for k, v in zip(a.keys, a.values)} for a in self.axes],
                "methods": list(self.methods), "metrics": list(self.metrics), "spp": self.spp,
                "ref_spp": self.ref_spp, "seed": self.seed, "repeats": self.repeats, "epsilon": self.epsilon}


def _number(text: str):
    text = text.strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        return text
    return value


def _tidy(x: float) -> float:
    """Round a generated value to 12 significant digits: 0.30000000000000004 -> 0.3."""
    return float(f"{x:.12g}")


def parse_values(raw, where: str = "values") -> list:
    """The list of values ``raw`` denotes: ``a:b:n`` (n linear steps from a to b, both included),
    ``a:b:n:log`` (geometric), a comma-separated list (``1,10,100``; ``;`` separates items
    that contain commas, e.g. colours ``1,1,1;0.5,0.5,0.5``), a list, or one value.

    >>> parse_values("0:1:3"), parse_values("1:100:3:log"), parse_values("phong,mitsuba")
    ([0.0, 0.5, 1.0], [1.0, 10.0, 100.0], ['phong', 'mitsuba'])
    """
    if isinstance(raw, (list, tuple)):
        values = list(raw)
    elif isinstance(raw, bool) or isinstance(raw, (int, float)):
        values = [raw]
    elif isinstance(raw, str):
        match = RANGE.match(raw)
        if match:
            return _range(match, raw, where)
        separator = ";" if ";" in raw else ","
        values = [_number(t) for t in raw.split(separator) if t.strip()]
        if separator == ";":
            values = [[_number(c) for c in v.split(",")] if isinstance(v, str) and "," in v else v for v in values]
    else:
        raise InputError(f"{where}: expected a list, a range a:b:n or values separated by commas, got {raw!r}")
    if not values:
        raise InputError(f"{where}: no values (an empty list sweeps nothing)")
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise InputError(f"{where}: {v} is not a finite number")
    return values


def _range(match, raw: str, where: str) -> list:
    a, b, n, scale = match.group(1), match.group(2), match.group(3), match.group(4) or "lin"
    try:
        a, b = float(a), float(b)
        count = float(n)
    except ValueError:
        raise InputError(f"{where}: bad range '{raw}': expected a:b:n or a:b:n:log with numbers a, b and a "
                         f"count n") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{where}: bad range '{raw}': the ends must be finite")
    if not math.isfinite(count) or count != int(count) or count < 1:
        raise InputError(f"{where}: bad range '{raw}': n must be a whole number >= 1, got {n}")
    count = int(count)
    if count > MAX_TASKS:
        raise InputError(f"{where}: bad range '{raw}': {n.strip()} values is more than {MAX_TASKS}")
    if count == 1:
        return [_tidy(a)]
    if scale == "log":
        if a <= 0 or b <= 0:
            raise InputError(f"{where}: bad range '{raw}': a log range needs a > 0 and b > 0")
        la, lb = math.log(a), math.log(b)
        return [_tidy(math.exp(la + (lb - la) * i / (count - 1))) for i in range(count)]
    if not math.isfinite(b - a):              # 1e308:-1e308: the span overflows, the weighted mean does not
        return [_tidy(a * (1 - i / (count - 1)) + b * (i / (count - 1))) for i in range(count)]
    # the span times a fraction ≤ 1, never (b − a)·i first: 0:1e308:3 would overflow to inf at i = 2
    return [_tidy(a + (b - a) * (i / (count - 1))) for i in range(count)]


def split_assignment(item: str, flag: str = "--param") -> tuple[str, str]:
    name, eq, value = str(item).partition("=")
    if not eq or not name.strip():
        raise InputError(f"{flag} expects NAME=VALUES, got '{item}'")
    return name.strip(), value.strip()


def read_file(path) -> dict:
    """The content of a sweep file: TOML (``.toml``) or JSON (anything else), at most
    :data:`MAX_FILE_BYTES` bytes and :data:`MAX_DEPTH` levels deep; a JSON key given twice
    (which ``json`` would silently resolve to the last) is refused, as TOML refuses it."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise InputError(f"{path}: a sweep file is at most {MAX_FILE_BYTES} bytes (1 MiB); this one is larger")
        text = data.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        data = _parse_toml(text, path) if path.suffix.lower() == ".toml" else _parse_json(text, path)
    except RecursionError:
        raise InputError(f"{path}: nested too deeply (at most {MAX_DEPTH} levels of tables and lists)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a table (TOML) or an object (JSON) at the top")
    check_depth(data, str(path))
    return data


def _parse_toml(text: str, path: Path):
    try:
        import tomllib
    except ImportError:                     # Python 3.10
        import tomli as tomllib
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {str(exc).splitlines()[0]}") from None


def _unique_keys(pairs: list) -> dict:
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise InputError(f"the key {key!r} is given twice in one object")
        seen[key] = value
    return seen


def _no_constant(name: str):
    raise InputError(f"{name} is not JSON (write a finite number)")


def _parse_json(text: str, path: Path):
    try:
        return json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def check_depth(data, where: str = "sweep") -> None:
    """Refuse tables and lists nested deeper than :data:`MAX_DEPTH` (walked without recursion, so a
    dict built in Python 3000 levels deep is refused too, not a RecursionError later)."""
    stack = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, (dict, list, tuple)):
            if depth > MAX_DEPTH:
                raise InputError(f"{where}: nested too deeply (at most {MAX_DEPTH} levels of tables and lists)")
            items = value.values() if isinstance(value, dict) else value
            stack.extend((v, depth + 1) for v in items)


def flatten_table(table, errors: Errors | None = None, prefix="") -> dict:
    """TOML reads ``local.ambient = [...]`` as a nested table: back to dotted keys. A key that two
    spellings name (``"local.ambient"`` and ``local = {ambient = ...}``) is swept twice: added to
    ``errors``, or raised at once without them."""
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):
            inner = flatten_table(value, errors, f"{prefix}{key}.")
        else:
            inner = {f"{prefix}{key}": value}
        for k, v in inner.items():
            if k in out:
                if errors is None:
                    raise InputError(f"{k}: is swept twice")
                errors.add(k, "is swept twice")
            out[k] = v
    return out


def _xml_file(text: str) -> str | None:
    """The resolved path of the XML file ``text`` names, or None (no such file, or no possible path:
    too long, a NUL byte)."""
    try:
        path = Path(text)
        return str(path.resolve()) if path.is_file() else None
    except (OSError, ValueError):
        return None


def validate(data: dict, where: str = "sweep") -> Spec:
    """A :class:`Spec` from a dict (a file's content merged with the command line); every error
    found is listed in one :class:`InputError`."""
    if not isinstance(data, dict):
        raise InputError(f"{where}: a sweep is a table of {', '.join(FIELDS)}, got {type(data).__name__}")
    check_depth(data, where)
    errors = Errors()
    for k in data:
        if k not in FIELDS:
            errors.add(k, f"unknown field (valid: {', '.join(FIELDS)})")
    scenes = _scenes(data, errors)
    params = _params(data, errors, scenes)
    methods = _methods(data, errors)
    metric_names = _metrics(data, errors)
    spp, ref_spp, seed, repeats, epsilon = _counts(data, errors)
    axes = _axes(_groups(data, errors), errors, params, scenes, methods)
    spec = None
    if not errors.items:
        spec = Spec(tuple(scenes), params, tuple(axes), tuple(m.label for m in methods),
                    tuple(metric_names), spp, ref_spp, seed, repeats, epsilon)
        _check_size(spec, errors)
    errors.raise_if_any(where)
    return spec


def _scenes(data: dict, errors: Errors) -> list:
    """The named scenes and the resolved paths of XML scenes (``scenes`` or ``scene``), each once."""
    scenes = data.get("scenes", data.get("scene"))
    if isinstance(scenes, str):
        scenes = [s for s in scenes.split(",") if s.strip()]
    if not scenes or not isinstance(scenes, list):
        errors.add("scenes", "name at least one scene (scene = NAME or scenes = [NAMES])")
        scenes = []
    valid_scenes = []
    for s in scenes:
        if not isinstance(s, str):
            errors.add("scenes", f"a scene is a name or an XML path, got {s!r}")
            continue
        s = s.strip()
        if s.endswith(".xml"):
            path = _xml_file(s)
            if path is None:
                errors.add("scenes", f"no such file {s[:200]!r}")
            else:
                valid_scenes.append(path)
        elif errors.guard("scenes", mitsuba_scenes.get, s) is not None:
            valid_scenes.append(s)
    if len(set(valid_scenes)) != len(valid_scenes):      # their rows would carry one label: one task
        errors.add("scenes", "a scene is listed twice")
    return valid_scenes


def _params(data: dict, errors: Errors, scenes: list) -> dict:
    """The fixed scene parameters, checked against every named scene, in one spelling per value."""
    params = data.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        errors.add("params", "must be a table of scene parameters")
        params = {}
    normal = dict(params)
    for s in scenes:
        if not s.endswith(".xml"):
            values = errors.guard("params", mitsuba_scenes.validate, s, params)
            for k in params if values else ():
                # one spelling per value ("48", 48 -> "48x48"; "0.1" -> 0.1): the same sweep from the
                # command line and from a file is the same sweep (and resumes into the same folder)
                v = values[k]
                normal[k] = f"{v[0]}x{v[1]}" if k == "resolution" and isinstance(v, tuple) else \
                    list(v) if isinstance(v, tuple) else v
    return normal


def _methods(data: dict, errors: Errors) -> list:
    """The parsed methods (a comma-separated text, or a list of texts and tables), each once."""
    raw_methods = data.get("methods", ["local"])
    if isinstance(raw_methods, str):
        parsed = errors.guard("methods", methods_mod.parse_list, raw_methods)
        raw_methods = [m.label for m in parsed] if parsed is not None else None
    methods = []
    if raw_methods is None:
        pass
    elif not isinstance(raw_methods, list) or not raw_methods:
        errors.add("methods", "name at least one method")
    else:
        for m in raw_methods:
            if not isinstance(m, (str, dict)) or isinstance(m, dict) and not (
                    isinstance(m.get("name"), str) and all(isinstance(k, str) for k in m)):
                errors.add("methods", f"a method is a name like local:ambient=0.1 or a table with a "
                           f"name, got {str(m)[:200]}")
                continue
            parsed = errors.guard("methods", methods_mod.parse, m)
            if parsed is not None:
                methods.append(parsed)
    if len({m.label for m in methods}) != len(methods):
        errors.add("methods", "a method is listed twice")
    return methods


def _metrics(data: dict, errors: Errors) -> list:
    """The metric names (a list of names or one comma-separated text)."""
    raw_metrics = data.get("metrics", list(metrics_mod.DEFAULT_METRICS))
    if not (isinstance(raw_metrics, str) or isinstance(raw_metrics, list)
            and all(isinstance(m, str) for m in raw_metrics)):
        errors.add("metrics", f"a list of metric names or one comma-separated text, got {raw_metrics!r}")
        return []
    return errors.guard("metrics", metrics_mod.parse_names, raw_metrics) or []


def _counts(data: dict, errors: Errors) -> tuple:
    """``(spp, ref_spp, seed, repeats, epsilon)``, each checked against its range."""
    spp = errors.guard("spp", check_spp, data.get("spp", 16))
    ref_spp = errors.guard("ref_spp", check_ref_spp, data.get("ref_spp", 256))
    seed = errors.guard("seed", check_seed, data.get("seed", 0))
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) and not str(repeats).isdecimal() \
            or not 1 <= int(repeats) <= MAX_REPEATS:
        errors.add("repeats", f"must be a whole number in 1..{MAX_REPEATS}, got {repeats!r}")
        repeats = 1
    epsilon = errors.guard("epsilon", metrics_mod.check_epsilon, data.get("epsilon", metrics_mod.RELMSE_EPSILON),
                           "relMSE's epsilon")
    if epsilon is None:
        epsilon = metrics_mod.RELMSE_EPSILON
    return spp, ref_spp, seed, int(repeats), float(epsilon)


def _groups(data: dict, errors: Errors) -> list:
    """``[(where, {key: raw values})]``, one per axis: each ``grid`` key alone, each ``zip`` table together."""
    groups = []
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        errors.add("grid", "must be a table of NAME = VALUES")
        grid = {}
    for key, raw in flatten_table(grid, errors).items():
        groups.append((f"grid.{key}", {key: raw}))
    zips = data.get("zip", [])
    if isinstance(zips, dict):
        zips = [zips]
    if not isinstance(zips, list) or not all(isinstance(z, dict) for z in zips):
        errors.add("zip", "must be a list of tables of NAME = VALUES (zipped together)")
        zips = []
    for i, z in enumerate(zips):
        flat = flatten_table(z, errors)
        if not flat:
            errors.add(f"zip[{i}]", "is empty")
        else:
            groups.append((f"zip[{i}]", flat))
    if not groups:
        errors.add("grid", "no parameter to sweep (an empty grid); add --param NAME=VALUES or a [grid] table")
    return groups


def _axes(groups: list, errors: Errors, params: dict, scenes: list, methods: list) -> list:
    """One :class:`Axis` per group whose values parse and check; a key is swept once, never also fixed."""
    seen, axes = set(), []
    for where_group, table in groups:
        columns = []
        for key, raw in table.items():
            where_key = where_group if len(table) == 1 else f"{where_group}.{key}"
            if key in seen:
                errors.add(key, "is swept twice")
                continue
            seen.add(key)
            try:
                values = parse_values(raw, where_key)
            except InputError as exc:
                errors.items.append(str(exc))
                continue
            if key in params:
                errors.add(key, "is both fixed (params) and swept")
            columns.append((key, _check_key_values(errors, key, values, scenes, methods)))
        if columns:
            lengths = {len(v) for _, v in columns}
            if len(lengths) > 1:
                errors.add(where_group, "zipped parameters need lists of one length, got "
                           + ", ".join(f"{k}: {len(v)}" for k, v in columns))
                continue
            axes.append(Axis(tuple(k for k, _ in columns), tuple(tuple(v) for _, v in columns)))
    return axes


def _check_size(spec: Spec, errors: Errors) -> None:
    """A sweep of more than :data:`MAX_TASKS` tasks is refused with its product."""
    if spec.task_count() > MAX_TASKS:
        errors.add("grid", f"{len(spec.scenes)} scene(s) x "
                   f"{' x '.join(str(len(a)) for a in spec.axes)} points x {spec.repeats} repeats = "
                   f"{spec.task_count()} tasks, more than the cap of {MAX_TASKS}")


FLOAT32_MAX = 3.4028234663852886e38


def _fits_float32(value) -> bool:
    """Every number in ``value`` (a number or nested lists of them) is finite as a 32-bit float;
    anything else (None, a table) is left to the scene's type check."""
    if isinstance(value, (list, tuple)):
        return all(_fits_float32(v) for v in value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            return abs(float(value)) <= FLOAT32_MAX
        except OverflowError:
            return False
    return True


def _check_key_values(errors: Errors, key: str, values: list, scenes: list, methods: list) -> list:
    """Each value of ``key`` checked against what the key is; returns the values as the sweep stores them."""
    kind = key_kind(key)
    if kind == "method":
        name, option = key.split(".", 1)
        if not any(m.name == name for m in methods):
            errors.add(key, f"sweeps an option of '{name}', which is not among the methods "
                       f"({', '.join(m.label for m in methods) or 'none'})")
            return values
        for v in values:
            if isinstance(v, (list, dict)):
                errors.add(key, f"method option values are single values, got {v!r}")
                continue
            errors.guard(key, methods_mod.parse, {"name": name, option: v})
        return values
    if kind == "raw":
        for v in values:
            if isinstance(v, str) or isinstance(v, bool):
                errors.add(key, f"raw mi.traverse values are numbers, [r, g, b] or 4x4 lists, got {v!r}")
            elif not _fits_float32(v):
                errors.add(key, f"raw mi.traverse numbers must be finite and at most {FLOAT32_MAX:.3g} in size "
                           f"(Mitsuba's Float is 32-bit), got {str(v)[:60]}")
        return values          # checked against the loaded scene's own types by compare.sweep.plan
    out = []
    named = [s for s in scenes if not s.endswith(".xml")]
    if not named:
        errors.add(key, "is not a parameter: a user's XML scene is swept by raw mi.traverse keys "
                   "(run `lightgap scenes` for named scenes' parameters)")
        return values
    for s in named:
        known = {p.name: p for p in mitsuba_scenes.get(s).parameters}
        if key not in known:
            errors.add(key, f"scene '{s}' has no parameter '{key}' (its parameters: {', '.join(known)}; "
                       "method options are METHOD.OPTION, raw mi.traverse keys contain a dot)")
            return values
    kinds = set()
    for v in values:
        checked = v
        for s in named:
            parameter = {p.name: p for p in mitsuba_scenes.get(s).parameters}[key]
            kinds.add(parameter.kind)
            result = errors.guard(key, parameter.validate, s, v)
            checked = v if result is None else result
        if "resolution" in kinds and isinstance(checked, tuple):
            checked = f"{checked[0]}x{checked[1]}"
        out.append(list(checked) if isinstance(checked, tuple) else checked)
    return out
