"""Named rendering methods, each a Mitsuba integrator configuration.

========  ==========================================================  =======
name      what it computes                                            side
========  ==========================================================  =======
local     ray casting with the lecture's lighting model (ours)        local
whitted   ``local`` plus recursion through mirrors and glass (ours)   local
direct    Mitsuba's ``direct``: emitter + BSDF sampling, one bounce   local
path      Mitsuba's ``path`` (unbounded, Russian roulette)            global
ptracer   Mitsuba's ``ptracer``: light tracing from the emitters      global
depth:K   Mitsuba's ``path`` with ``max_depth`` K (the bounce ladder) global
raster    OpenGL rasterization, Phong or Gouraud, no shadows (ours)   local
========  ==========================================================  =======

A method is written ``name`` or ``name:option=value,option=value`` on the
command line (``local:shading=gouraud,ambient=0.1``) and as ``{"name": ...,
**options}`` in Python. ``depth:K`` is short for ``depth:max_depth=K``.
"""

from __future__ import annotations

import dataclasses
import json
import math

from local_shading.errors import InputError
from mitsuba_scenes.registry import parse_bool

# method name -> (integrator type, side, {option: type}, default options)
_LOCAL_OPTIONS = {"shading": str, "shadows": bool, "ambient": float, "light_samples": int,
                  "specular_depth": int, "hide_emitters": bool, "aovs": str}
_SPECS = {
    "local": ("local", "local", _LOCAL_OPTIONS, {}),
    "whitted": ("local", "local", _LOCAL_OPTIONS, {"specular_depth": 8}),
    "direct": ("direct", "local", {"emitter_samples": int, "bsdf_samples": int, "hide_emitters": bool},
               {"emitter_samples": 1, "bsdf_samples": 1}),
    "path": ("path", "global", {"max_depth": int, "rr_depth": int, "hide_emitters": bool},
             {"max_depth": -1}),
    "ptracer": ("ptracer", "global", {"max_depth": int, "rr_depth": int, "hide_emitters": bool},
                {"max_depth": -1}),
    "depth": ("path", "global", {"max_depth": int, "rr_depth": int, "hide_emitters": bool}, {}),
    "raster": ("raster", "local", {"shading": str}, {}),
}
NAMES = tuple(_SPECS)


def _convert(method: str, key: str, value, kind):
    if kind is bool:
        return parse_bool(value, f"method '{method}': option '{key}'")
    if kind is int:
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = float("nan")
        if not number == int(number) if math.isfinite(number) else True:
            raise InputError(f"method '{method}': option '{key}' must be a whole number, got '{value}'")
        return int(number)
    try:
        converted = kind(value)
    except (TypeError, ValueError):
        raise InputError(f"method '{method}': option '{key}' must be {kind.__name__}, got '{value}'") from None
    if kind is float and not math.isfinite(converted):
        raise InputError(f"method '{method}': option '{key}' must be finite, got '{value}'")
    return converted


@dataclasses.dataclass(frozen=True)
class Method:
    """A named method with its options (already validated and typed)."""
    name: str
    options: tuple = ()

    @property
    def integrator_type(self) -> str:
        return _SPECS[self.name][0]

    @property
    def side(self) -> str:
        """``local`` or ``global`` illumination."""
        return _SPECS[self.name][1]

    def integrator(self) -> dict:
        """The Mitsuba integrator dict."""
        if self.name == "raster":           # our OpenGL integrator registers itself on first use
            from .raster import register
            register()
        return {"type": self.integrator_type, **_SPECS[self.name][3], **dict(self.options)}

    @property
    def label(self) -> str:
        """Canonical text form, parseable by :func:`parse` (a file-name-safe variant: :attr:`slug`)."""
        opts = dict(self.options)
        if self.name == "depth":
            rest = {k: v for k, v in opts.items() if k != "max_depth"}
            text = f"depth:{opts['max_depth']}"
            return text + ("," + ",".join(f"{k}={_text(v)}" for k, v in rest.items()) if rest else "")
        if not opts:
            return self.name
        return self.name + ":" + ",".join(f"{k}={_text(v)}" for k, v in opts.items())

    @property
    def slug(self) -> str:
        return "".join(c if c.isalnum() or c in "-_." else "_" for c in self.label.replace(":", "_"))

    def as_dict(self) -> dict:
        return {"name": self.name, **dict(self.options)}

    def key(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=True)


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def parse(spec) -> Method:
    """A :class:`Method` from ``"local:shading=flat"``, ``"depth:3"``, a dict or a Method."""
    if isinstance(spec, Method):
        return spec
    if isinstance(spec, dict):
        spec = dict(spec)
        name = spec.pop("name", None)
        raw = spec
    else:
        text = str(spec).strip()
        name, _, rest = text.partition(":")
        raw = {}
        for i, item in enumerate(p for p in rest.split(",") if p.strip()):
            key, eq, value = item.partition("=")
            if not eq:
                if name == "depth" and i == 0:
                    key, value = "max_depth", key
                else:
                    raise InputError(f"method '{text}': expected option=value, got '{item}'")
            raw[key.strip()] = value.strip()
    if name not in _SPECS:
        raise InputError(f"unknown method '{name}' (valid: {', '.join(n if n != 'depth' else 'depth:K' for n in NAMES)})")
    allowed = _SPECS[name][2]
    unknown = [k for k in raw if k not in allowed]
    if unknown:
        raise InputError(f"method '{name}': unknown option {', '.join(unknown)} (valid: {', '.join(allowed)})")
    options = {k: _convert(name, k, v, allowed[k]) for k, v in raw.items()}
    if name == "depth":
        if "max_depth" not in options:
            raise InputError("method 'depth' needs a depth: depth:K with K >= 1")
        if options["max_depth"] < 1:
            raise InputError(f"method 'depth:{options['max_depth']}': K must be >= 1")
    for key in ("light_samples", "emitter_samples", "bsdf_samples"):
        if key in options and options[key] < (1 if key == "light_samples" else 0):
            raise InputError(f"method '{name}': {key} must be positive, got {options[key]}")
    return Method(name, tuple(sorted(options.items())))


def parse_list(specs) -> list[Method]:
    """Methods from a list or from one comma-separated string ("local,path,depth:3")."""
    if isinstance(specs, str):
        items, current = [], ""
        for part in specs.split(","):
            if "=" in part and current:   # an option of the method before
                current += "," + part
            else:
                if current:
                    items.append(current)
                current = part
        if current:
            items.append(current)
        specs = items
    return [parse(s) for s in specs]
