"""Named rendering methods, each a Mitsuba integrator configuration.

==========  ==========================================================  =======
name        what it computes                                            side
==========  ==========================================================  =======
local       ray casting with the lecture's lighting model (ours)        local
whitted     ``local`` plus recursion through mirrors and glass (ours)   local
direct      Mitsuba's ``direct``: emitter + BSDF sampling, one bounce   local
path        Mitsuba's ``path`` (unbounded, Russian roulette)            global
ptracer     Mitsuba's ``ptracer``: light tracing from the emitters      global
depth:K     Mitsuba's ``path`` with ``max_depth`` K (the bounce ladder) global
radiosity   patches, ray-cast form factors, a solver (ours)             global
bdpt        bidirectional path tracing with MIS (ours, max_depth 8)     global
volpath     Mitsuba's ``volpath``: path tracing through media (fog);   global
            ``voldepth:K`` is ``volpath`` with ``max_depth`` K
raster      OpenGL rasterization, Phong or Gouraud, no shadows (ours)   local
lightpaths  path tracing (NEE + MIS, as ``path``), one AOV per light    global
            path expression (ours); ``classes=`` ``;``-separated
            ``name=expression`` (default: the six classes of
            ``global_shading.lightpaths.classes``)
==========  ==========================================================  =======

A method is written ``name`` or ``name:option=value,option=value`` on the
command line (``local:shading=gouraud,ambient=0.1``) and as ``{"name": ...,
**options}`` in Python. ``depth:K`` is short for ``depth:max_depth=K``.
In a list of methods (``--methods``), a token that names a method starts a new
method and every other token belongs to the method before it: an option
(``local,local:shadows=false``) or one more name of a list option
(``local:aovs=diffuse,specular,path``).

Adding a method is one entry in :data:`SPECS`.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from typing import NamedTuple

from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_number

__all__ = ["check_scene", "MAX_LIGHT_SAMPLES", "MAX_SPECULAR_DEPTH", "Method", "NAMES", "Option", "parse",
           "parse_list", "Spec", "SPECS"]

# light samples per area light: a symbolic loop, but each is a shadow ray per pixel sample (time grows with it)
MAX_LIGHT_SAMPLES = 256
# The local integrator unrolls its specular bounces into the kernel: beyond this it compiles for
# minutes without a visible gain
MAX_SPECULAR_DEPTH = 64


class Option(NamedTuple):
    """One option of a method: its kind and the range a value must lie in."""
    kind: str                   # "bool", "int", "float", "str", or "names" (a comma-separated list)
    low: float | None = None
    high: float | None = None


class Spec(NamedTuple):
    """What a method name stands for."""
    integrator: str             # Mitsuba integrator type
    side: str                   # "local" or "global" illumination
    options: dict               # option name -> Option
    defaults: dict = {}         # options always passed to the integrator
    argument: str | None = None  # the option "name:K" sets (depth:K -> max_depth)
    sensors_unsupported: dict = {}  # sensor class -> why this method cannot render through it
    plugin: str | None = None   # "module[:function]" whose register() (or function) adds the integrator on first use
    check: str | None = None    # "module:function" that refuses option values out of range (InputError)


_LOCAL = {"shading": Option("str"), "shadows": Option("bool"), "ambient": Option("float", 0.0),
          "light_samples": Option("int", 1, MAX_LIGHT_SAMPLES),
          "specular_depth": Option("int", 0, MAX_SPECULAR_DEPTH),
          "hide_emitters": Option("bool"), "aovs": Option("names"),
          "fog": Option("str"), "fog_colour": Option("names"), "fog_end": Option("float", 0.0)}
_PATH_DEPTHS = {"max_depth": Option("int", -1), "rr_depth": Option("int", 1)}
_PATH = {**_PATH_DEPTHS, "hide_emitters": Option("bool")}
# global_shading registers radiosity, bdpt and lightpaths when first imported; it imports scipy.sparse,
# so it is imported when one of them is first asked for, not when compare starts
_GLOBAL_PLUGINS = "global_shading.plugins:register_all"
_NO_LIGHT_TRACING = {"OrthographicCamera": "an orthographic camera receives light from one direction only, "
                                           "which a path started at a light never hits (use path)"}

SPECS: dict[str, Spec] = {
    "local": Spec("local", "local", _LOCAL),
    "whitted": Spec("local", "local", _LOCAL, {"specular_depth": 8}),
    "direct": Spec("direct", "local", {"emitter_samples": Option("int", 0), "bsdf_samples": Option("int", 0),
                                       "hide_emitters": Option("bool")},
                   {"emitter_samples": 1, "bsdf_samples": 1}),
    "path": Spec("path", "global", _PATH, {"max_depth": -1}),
    "ptracer": Spec("ptracer", "global", _PATH, {"max_depth": -1}, sensors_unsupported=_NO_LIGHT_TRACING),
    "depth": Spec("path", "global", _PATH, argument="max_depth"),
    "radiosity": Spec("radiosity", "global", {
        "patch_size": Option("float"), "patches": Option("int"), "rays": Option("int"), "solver": Option("str"),
        "tolerance": Option("float"), "display": Option("str"), "specular": Option("bool"),
        "iterations": Option("int")}, plugin=_GLOBAL_PLUGINS,
        check="global_shading.radiosity.integrator:check_options"),
    "bdpt": Spec("bdpt", "global", {"max_depth": Option("int", 1), "rr_depth": Option("int", 1),
                                    "strategies": Option("bool")}, plugin=_GLOBAL_PLUGINS),
    "volpath": Spec("volpath", "global", _PATH, {"max_depth": -1}),
    "voldepth": Spec("volpath", "global", _PATH, argument="max_depth"),
    "raster": Spec("raster", "local", {"shading": Option("str")},
                   sensors_unsupported={"OrthographicCamera": "the rasterizer draws perspective cameras only"},
                   plugin="local_shading.raster"),   # registered on first use: it drives OpenGL in a child process
    # classes: ";" separates expressions (they hold "|"; the language has no ",")
    "lightpaths": Spec("lightpaths", "global", {**_PATH_DEPTHS, "classes": Option("str")}, {"max_depth": -1},
                       plugin=_GLOBAL_PLUGINS, check="global_shading.lightpaths.integrator:check_options"),
}
NAMES = tuple(SPECS)


def _convert(method: str, key: str, value, option: Option):
    where = f"method '{method}': option '{key}'"
    if option.kind == "bool":
        return parse_bool(value, where)
    if option.kind == "str":
        return str(value)
    if option.kind == "names":
        names = value if isinstance(value, (list, tuple)) else str(value).split(",")
        return ",".join(n.strip() for n in map(str, names) if n.strip())
    number = parse_number(value, where, option.kind)
    too_low = option.low is not None and number < option.low
    too_high = option.high is not None and number > option.high
    if too_low or too_high:
        low = "-inf" if option.low is None else f"{option.low:g}"
        high = "inf" if option.high is None else f"{option.high:g}"
        raise InputError(f"{where} = {number} is outside its range [{low}, {high}]")
    return number


@dataclasses.dataclass(frozen=True)
class Method:
    """A named method with its options (already validated and typed)."""
    name: str
    options: tuple = ()

    @property
    def integrator_type(self) -> str:
        return SPECS[self.name].integrator

    @property
    def side(self) -> str:
        """``local`` or ``global`` illumination."""
        return SPECS[self.name].side

    def integrator(self) -> dict:
        """The Mitsuba integrator dict."""
        plugin = SPECS[self.name].plugin
        if plugin is not None:
            module, _, function = plugin.partition(":")
            getattr(importlib.import_module(module), function or "register")()
        return {"type": self.integrator_type, **SPECS[self.name].defaults, **dict(self.options)}

    @property
    def label(self) -> str:
        """Canonical text form, parseable by :func:`parse` (a file-name-safe variant: :attr:`slug`)."""
        opts = dict(self.options)
        argument = SPECS[self.name].argument
        head = self.name
        if argument is not None:
            head = f"{self.name}:{opts.pop(argument)}"
        if not opts:
            return head
        separator = "," if argument is not None else ":"
        return head + separator + ",".join(f"{k}={_text(v)}" for k, v in opts.items())

    @property
    def slug(self) -> str:
        return "".join(c if c.isalnum() or c in "-_." else "_" for c in self.label.replace(":", "_"))

    def as_dict(self) -> dict:
        return {"name": self.name, **dict(self.options)}

    def check_sensor(self, sensor_class: str, scene_label: str) -> None:
        """Refuse, before rendering, a camera this method cannot render through
        (``sensor_class`` as Mitsuba names it: ``sensor.class_name()``)."""
        why = SPECS[self.name].sensors_unsupported.get(sensor_class)
        if why is not None:
            raise InputError(f"{self.label} cannot render scene '{scene_label}': {why}")

    def key(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=True)


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def _split_options(name: str, text: str, rest: str) -> dict:
    """{option: raw value} from the text after "name:"; a bare item continues a list option
    (``aovs=diffuse,specular``) or, first, is the method's argument (``depth:3``)."""
    spec = SPECS.get(name)
    raw, last = {}, None
    for i, item in enumerate(p.strip() for p in rest.split(",")):
        if not item:
            continue
        key, eq, value = item.partition("=")
        if eq:
            last = key.strip()
            raw[last] = value.strip()
        elif i == 0 and spec is not None and spec.argument:
            raw[spec.argument] = item
        elif last is not None and spec is not None and spec.options.get(last, Option("")).kind == "names":
            raw[last] += "," + item
        else:
            raise InputError(f"method '{text}': expected option=value, got '{item}'")
    return raw


def parse(spec) -> Method:
    """A :class:`Method` from ``"local:shading=flat"``, ``"depth:3"``, a dict or a Method."""
    if isinstance(spec, Method):
        return spec
    if isinstance(spec, dict):
        raw = dict(spec)
        name = raw.pop("name", None)
    else:
        text = str(spec).strip()
        name, _, rest = text.partition(":")
        raw = _split_options(name, text, rest)
    if name not in SPECS:
        valid = ", ".join(f"{n}:K" if SPECS[n].argument else n for n in NAMES)
        raise InputError(f"unknown method '{name}' (valid: {valid})")
    allowed = SPECS[name].options
    unknown = [k for k in raw if k not in allowed]
    if unknown:
        raise InputError(f"method '{name}': unknown option {', '.join(map(str, unknown))} "
                         f"(valid: {', '.join(allowed)})")
    options = {k: _convert(name, k, v, allowed[k]) for k, v in raw.items()}
    spec = SPECS[name]
    if spec.argument:
        if spec.argument not in options:
            raise InputError(f"method '{name}' needs a depth: {name}:K with K >= 1")
        if options[spec.argument] < 1:
            raise InputError(f"method '{name}:{options[spec.argument]}': K must be >= 1")
    if spec.check:
        module, _, function = spec.check.partition(":")
        getattr(importlib.import_module(module), function)(**options)
    return Method(name, tuple(sorted(options.items())))


def _continues_a_list(current: str) -> bool:
    """Whether the last option written in ``current`` ("local:aovs=diffuse") takes a list of names."""
    name, _, rest = current.partition(":")
    keys = [item.partition("=")[0].strip() for item in rest.split(",") if "=" in item]
    if name not in SPECS or not keys:
        return False
    option = SPECS[name].options.get(keys[-1])
    return option is not None and option.kind == "names"


def _starts_method(token: str, current: str) -> bool:
    """Whether a token of a method list starts a new method rather than continuing ``current``."""
    if not current or ":" in token:
        return True
    if "=" in token:
        return False                                # an option of the method before
    if token in SPECS and not SPECS[token].argument:
        return True
    # a bare word that is no method by itself ("depth" needs :K): a name of a list option
    # such as aovs=diffuse,depth, else a new method that parse() names as unknown
    return not _continues_a_list(current)


def parse_list(specs) -> list[Method]:
    """Methods from a list or from one comma-separated string ("local,local:shadows=false,depth:3")."""
    if isinstance(specs, str):
        items, current = [], ""
        for token in (t.strip() for t in specs.split(",")):
            if not token:
                continue
            if _starts_method(token, current):
                if current:
                    items.append(current)
                current = token
            else:
                current += ("," if ":" in current else ":") + token
        if current:
            items.append(current)
        specs = items
    methods = [parse(s) for s in specs]
    if not methods:
        raise InputError("no method named (e.g. local,path)")
    return methods


def check_scene(method: Method, mi_scene, scene_label: str) -> None:
    """Refuse, before any render, what ``method`` cannot render of a loaded Mitsuba scene.

    - a camera it cannot render through (ptracer and an orthographic camera);
    - for a global method, the lecture's classic Phong (``normalized=false``): its albedo
      is π k_d, above 1 for k_d > 1/π, so every bounce adds light and a path tracer diverges.

    The check runs before every render, and on any cached render not rendered for the very request
    (:meth:`compare.engine.store.Store.render`), so the refusal never vanishes behind the cache."""
    sensors = mi_scene.sensors()
    if sensors:
        method.check_sensor(sensors[0].class_name(), scene_label)
    if method.side != "global":
        return
    classic = [shape.id() for shape in mi_scene.shapes()
               if getattr(shape.bsdf(), "normalized", True) is False]
    if classic:
        shown = ", ".join(classic[:3]) + (", ..." if len(classic) > 3 else "")
        raise InputError(f"{method.label} cannot render scene '{scene_label}': classic Phong on {shown} "
                         f"has albedo π·k_d (above 1 for k_d > 1/π), so a global method diverges; "
                         f"use the normalized Phong (material=phong, the default) or a local method")
