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
radiosity   patches, analytic form factors, adaptive mesh (ours)        global
bdpt        bidirectional path tracing with MIS (ours, unbounded)       global
volpath     Mitsuba's ``volpath``: path tracing through media (fog);   global
            ``voldepth:K`` is ``volpath`` with ``max_depth`` K
raster      OpenGL rasterization, Phong or Gouraud, no shadows (ours)   local
lightpaths  path tracing (NEE + MIS, as ``path``), one AOV per light    global
            path expression (ours); ``classes=`` ``;``-separated
            ``name=expression`` (default: the six classes of
            ``global_shading.lightpaths.classes``); ``show=NAME`` the
            image of one class, ``show=-NAME`` all but that one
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

__all__ = ["BDPT_DEFAULT_DEPTH", "check_scene", "markdown", "MAX_BDPT_DEPTH", "MAX_LIGHT_SAMPLES",
           "MAX_PATH_DEPTH", "MAX_RADIANCE", "MAX_SAMPLES", "MAX_SPECULAR_DEPTH", "Method", "NAMES", "Option",
           "option_range", "parse", "parse_list", "Spec", "SPECS", "UNBOUNDED_DEPTH"]

# light samples per area light: a symbolic loop, but each is a shadow ray per pixel sample (time grows with it)
MAX_LIGHT_SAMPLES = 256
# The local integrator unrolls its specular bounces into the kernel: beyond this it compiles for
# minutes without a visible gain
MAX_SPECULAR_DEPTH = 64
# Mitsuba's path tracers loop symbolically (memory does not grow with depth, time does): far past
# any visible bounce; -1 is unbounded (Russian roulette ends the paths)
MAX_PATH_DEPTH = 1024
# bdpt at a finite depth unrolls every (s, t) strategy into one kernel, its size growing as K²
# (global_shading.bdpt.budget checks memory before allocating); −1, its default, is a symbolic loop
MAX_BDPT_DEPTH = 32
BDPT_DEFAULT_DEPTH = -1
UNBOUNDED_DEPTH = 16          # an unbounded path's depth in a cost estimate (Russian roulette from rr_depth 5)
MAX_SAMPLES = 256             # direct's emitter and BSDF samples per pixel sample
MAX_RADIANCE = 1e4            # an ambient or fog colour, in the scene's radiance units


class Option(NamedTuple):
    """One option of a method: its kind, the closed range [low, high] a value (each component of
    an ``rgb``) must lie in, and what it does; every numeric option states both bounds.

    ``low``/``high`` are checked here; ``values`` states the range where low/high do not (the
    choices of a text option, or a rule the integrator or the method's ``check`` applies).
    """
    kind: str                   # "bool", "int", "float", "rgb" (r,g,b or one number), "str", or "names" (a list)
    low: float | None = None
    high: float | None = None
    doc: str = ""               # one line: what the option does
    default: str = ""           # the value the integrator uses when the option is not given
    values: str = ""            # the range where low/high do not state it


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
    doc: str = ""               # one line: what the method computes


_LOCAL = {
    "shading": Option("str", doc="where the lighting is evaluated on a triangle", default="phong",
                      values="phong, flat, gouraud"),
    "shadows": Option("bool", doc="trace shadow rays (false: every surface facing a light is lit)",
                      default="true"),
    "ambient": Option("float", 0.0, MAX_RADIANCE, doc="I_a, a uniform radiance standing in for all indirect light "
                      "(one number or r,g,b)", default="0"),
    "light_samples": Option("int", 1, MAX_LIGHT_SAMPLES, doc="shadow rays per area or environment light "
                            "per camera sample (soft shadows)", default="4"),
    "specular_depth": Option("int", 0, MAX_SPECULAR_DEPTH, doc="mirror or glass hits followed before "
                             "shading locally (0: ray casting)", default="0"),
    "hide_emitters": Option("bool", doc="leave directly visible emitters out of the image", default="false"),
    "area_lights": Option("bool", doc="emissive surfaces light the scene (false: the lecture's k_e, they only glow)",
                          default="true"),
    "aovs": Option("names", doc="extra image channels", default="none",
                   values="diffuse, specular, ambient, emission, normals, depth"),
    "fog": Option("str", doc="OpenGL's fog term in a scene with a medium", default="none",
                  values="none, exp, exp2, linear"),
    "fog_colour": Option("rgb", 0.0, MAX_RADIANCE, doc="C_fog, the fog's colour (one number or r,g,b)",
                         default="0"),
    "fog_end": Option("float", 1e-6, 1e6, doc="τ_end, the optical depth where linear fog is complete",
                      default="2"),
}
_PATH_DEPTHS = {
    "max_depth": Option("int", -1, MAX_PATH_DEPTH, doc="longest path in segments (-1: unbounded)",
                        default="-1"),
    "rr_depth": Option("int", 1, MAX_PATH_DEPTH, doc="the depth from which Russian roulette may end a path",
                       default="5"),
}
_PATH = {**_PATH_DEPTHS, "hide_emitters": Option("bool", doc="leave directly visible emitters out of the image",
                                                 default="false")}
# global_shading registers radiosity, bdpt and lightpaths when first imported; it imports scipy.sparse,
# so it is imported when one of them is first asked for, not when compare starts
_GLOBAL_PLUGINS = "global_shading.plugins:register_all"
_NO_LIGHT_TRACING = {"OrthographicCamera": "an orthographic camera receives light from one direction only, "
                                           "which a path started at a light never hits (use path)"}
_RADIOSITY = {
    "patch_size": Option("float", 1e-6, 1e6, doc="longest patch edge in scene units", default="unset: patches decides",
                         values="> 0"),
    "patches": Option("int", 1, 1 << 26, doc="about this many patches in the first mesh, when patch_size is unset",
                      default="600", values="1 .. 2^26"),
    "rays": Option("int", 1, 1 << 24, doc="visibility rays per patch pair (analytic: 1, 4, 16 or 64) or "
                   "form-factor rays per patch (form_factors=rays)", default="4", values="1 .. 2^24"),
    "form_factors": Option("str", doc="the unoccluded point-to-triangle form factor times stratified visibility, "
                           "or Monte Carlo rays", default="analytic", values="analytic, rays"),
    "solver": Option("str", doc="how B = E + ρ F B is solved (shooting: progressive, no stored F)",
                     default="jacobi", values="jacobi, gauss-seidel, shooting"),
    "tolerance": Option("float", 0.0, 1.0, doc="stop at this relative residual (0 runs to iterations)",
                        default="1e-4", values="[0, 1)"),
    "iterations": Option("int", 0, 10_000, doc="at most this many iterations (Jacobi: K iterations = at most K bounces)",
                         default="unset: until tolerance", values="≥ 0"),
    "display": Option("str", doc="one value per patch, or values at the vertices interpolated",
                      default="gouraud", values="gouraud, flat"),
    "vertices": Option("str", doc="a vertex's value: gathered at the vertex, or the mean of its patches",
                       default="gather", values="gather, average"),
    "adaptive": Option("int", 0, 6, doc="refinement passes: split where the vertex values spread", default="2",
                       values="0 .. 6"),
    "threshold": Option("float", 0.0, 1e3, doc="split a triangle whose vertex spread exceeds this share of their mean",
                        default="0.2", values="≥ 0"),
    "max_patches": Option("int", 1, 1 << 26, doc="the adaptive passes' patch budget", default="3000",
                          values="1 .. 2^26"),
    "specular": Option("bool", doc="add the Phong specular term of the delta lights at the visible point",
                       default="false"),
}
_BDPT = {
    "max_depth": Option("int", -1, MAX_BDPT_DEPTH, doc="longest path in segments (−1: unbounded, Russian roulette)",
                        default="-1", values="-1, 1 .. 32"),
    "rr_depth": Option("int", 1, MAX_PATH_DEPTH, doc="the depth from which Russian roulette may end a subpath",
                       default="5"),
    "strategies": Option("bool", doc="every (s, t) strategy's image as AOVs (finite max_depth only)",
                         default="false"),
}

SPECS: dict[str, Spec] = {
    "local": Spec("local", "local", _LOCAL, doc="ray casting with the lecture's lighting model (ours)"),
    "whitted": Spec("local", "local", _LOCAL, {"specular_depth": 8},
                    doc="``local`` plus recursion through mirrors and glass (ours; specular_depth 8)"),
    "direct": Spec("direct", "local", {
        "emitter_samples": Option("int", 0, MAX_SAMPLES, doc="emitter samples per camera sample", default="1"),
        "bsdf_samples": Option("int", 0, MAX_SAMPLES, doc="BSDF samples per camera sample", default="1"),
        "hide_emitters": Option("bool", doc="leave directly visible emitters out of the image", default="false")},
        {"emitter_samples": 1, "bsdf_samples": 1}, doc="Mitsuba's ``direct``: emitter + BSDF sampling, one bounce"),
    "path": Spec("path", "global", _PATH, {"max_depth": -1}, doc="Mitsuba's ``path`` (unbounded, Russian roulette)"),
    "ptracer": Spec("ptracer", "global", _PATH, {"max_depth": -1}, sensors_unsupported=_NO_LIGHT_TRACING,
                    doc="Mitsuba's ``ptracer``: light tracing from the emitters"),
    "depth": Spec("path", "global", _PATH, argument="max_depth",
                  doc="Mitsuba's ``path`` with ``max_depth`` K (``depth:K``, the bounce ladder)"),
    "radiosity": Spec("radiosity", "global", _RADIOSITY, plugin=_GLOBAL_PLUGINS,
                      check="global_shading.radiosity.options:check_options",
                      doc="patches, analytic form factors, adaptive mesh, Gouraud display (ours)"),
    "bdpt": Spec("bdpt", "global", _BDPT, plugin=_GLOBAL_PLUGINS,
                 doc="bidirectional path tracing with MIS (ours, unbounded as path)"),
    "volpath": Spec("volpath", "global", _PATH, {"max_depth": -1},
                    doc="Mitsuba's ``volpath``: path tracing through media (fog)"),
    "voldepth": Spec("volpath", "global", _PATH, argument="max_depth",
                     doc="Mitsuba's ``volpath`` with ``max_depth`` K (``voldepth:K``)"),
    "raster": Spec("raster", "local", {"shading": Option("str", doc="per-pixel or per-vertex lighting",
                                                         default="phong", values="phong, gouraud")},
                   sensors_unsupported={"OrthographicCamera": "the rasterizer draws perspective cameras only"},
                   plugin="local_shading.raster",   # registered on first use: it drives OpenGL in a child process
                   doc="OpenGL rasterization, Phong or Gouraud, no shadows (ours; the ``raster`` extra)"),
    # classes: ";" separates expressions (they hold "|"; the language has no ",")
    "lightpaths": Spec("lightpaths", "global", {
        **_PATH_DEPTHS, "classes": Option("str", doc="``;``-separated ``name=expression`` light-path classes, "
                                          "one AOV each", default="the six classes of "
                                          "global_shading.lightpaths.classes", values="path expressions"),
        "show": Option("str", doc="the image of one class (NAME) or of all classes but one (-NAME)",
                       default="all classes", values="a class name, or -name")},
        {"max_depth": -1}, plugin=_GLOBAL_PLUGINS, check="global_shading.lightpaths.integrator:check_options",
        doc="path tracing (NEE + MIS, as ``path``), one AOV per light path expression (ours)"),
}
NAMES = tuple(SPECS)
_LISTS = ("names", "rgb")     # kinds whose value may hold commas (aovs=diffuse,specular; fog_colour=1,0,0)


def option_range(option: Option) -> str:
    """The range of ``option`` as the options table writes it.

    >>> option_range(Option("int", 1, 256)), option_range(Option("float", 0.0)), option_range(Option("bool"))
    ('1 .. 256', '≥ 0', 'true, false')
    """
    if option.values:
        return option.values
    if option.kind == "bool":
        return "true, false"
    if option.low is not None and option.high is not None:
        return f"{option.low:g} .. {option.high:g}"
    if option.low is not None:
        return f"≥ {option.low:g}"
    return "" if option.high is None else f"≤ {option.high:g}"


def _md(text: str) -> str:
    return text.replace("``", "`")


def markdown() -> str:
    """Every method and each of its options as Markdown tables, from :data:`SPECS` (``lightgap methods``;
    docs/METHODS.md is this text)."""
    out = ["# Methods and their options", "",
           "Generated from the method registry (`compare/engine/methods.py`, `SPECS`) by `lightgap methods`;",
           "`tests/test_docs.py` checks that this file equals its output. A method is written `name` or",
           "`name:option=value,option=value` (`local:shading=gouraud,ambient=0.1`); `depth:K` is short for",
           "`depth:max_depth=K`.", "",
           "| method | side | Mitsuba integrator | what it computes |", "|---|---|---|---|"]
    out += [f"| `{name}` | {spec.side} | `{spec.integrator}` | {_md(spec.doc)} |" for name, spec in SPECS.items()]
    for name, spec in SPECS.items():
        out += ["", f"## `{name}`", "", _md(spec.doc) + "."]
        if spec.argument:
            out += ["", f"`{name}:K` sets `{spec.argument}` = K."]
        out += [""] * bool(spec.sensors_unsupported)
        out += [f"Refuses a `{sensor}` sensor: {why}." for sensor, why in spec.sensors_unsupported.items()]
        out += ["", "| option | kind | range | default | what it does |", "|---|---|---|---|---|"]
        for key, option in spec.options.items():
            default = spec.defaults.get(key, option.default)
            out.append(f"| `{key}` | {option.kind} | {option_range(option)} | {default} | {_md(option.doc)} |")
    return "\n".join(out) + "\n"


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
    for component in (number if option.kind == "rgb" else [number]):
        too_low = option.low is not None and component < option.low
        too_high = option.high is not None and component > option.high
        if too_low or too_high:
            low = "-inf" if option.low is None else f"{option.low:g}"
            high = "inf" if option.high is None else f"{option.high:g}"
            shown = ",".join(f"{c:g}" for c in number) if option.kind == "rgb" else number
            raise InputError(f"{where} = {shown} is outside its range [{low}, {high}]")
    return ",".join(f"{c!r}" for c in number) if option.kind == "rgb" else number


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

    @property
    def depth_estimate(self) -> int:
        """Rays per pixel sample, roughly: what a frame's cost grows with beside spp and pixels
        (the explorer's work limit). ``max_depth`` where it bounds a path (unbounded: Russian
        roulette, counted as :data:`UNBOUNDED_DEPTH`), its square for bdpt (every light vertex is
        connected to every camera vertex), shadow rays × bounces for local, the samples for direct."""
        opts = {**SPECS[self.name].defaults, **dict(self.options)}
        if self.integrator_type == "local":
            return (1 + int(opts.get("specular_depth", 0))) * (1 + int(opts.get("light_samples", 4)))
        if self.name == "direct":
            return 1 + int(opts["emitter_samples"]) + int(opts["bsdf_samples"])
        if "max_depth" not in SPECS[self.name].options:
            return 1                            # radiosity (its own estimates), raster
        depth = int(opts.get("max_depth", BDPT_DEFAULT_DEPTH if self.name == "bdpt" else -1))
        depth = UNBOUNDED_DEPTH if depth < 0 else depth
        return depth * depth if self.name == "bdpt" else depth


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
        elif last is not None and spec is not None and spec.options.get(last, Option("")).kind in _LISTS:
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
    return option is not None and option.kind in _LISTS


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
