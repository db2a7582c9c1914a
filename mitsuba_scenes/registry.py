"""The scene registry: named teaching scenes, their parameters and their validation.

A scene is a builder function ``build(**params) -> Mitsuba scene dict`` plus a
description a teacher can read aloud and typed parameters with defaults and
ranges. :func:`scene` registers one; :func:`build` validates the parameters
against it (an unknown name or an out-of-range value is an :class:`InputError`
that lists the valid ones) and calls it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_number

__all__ = ["build", "get", "MAX_SIDE", "Parameter", "parse_resolution", "Scene", "scene", "SCENES",
           "validate"]

MAX_SIDE = 8192


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One scene parameter: ``kind`` is float, int, bool, str (with ``choices``),
    rgb (a float or three floats) or resolution (N, "WxH" or (W, H))."""
    name: str
    default: Any
    help: str
    kind: str = "float"
    low: float | None = None
    high: float | None = None
    choices: tuple = ()         # or a function returning them, called on first use

    def allowed(self) -> tuple:
        """The values a ``str`` parameter may take. ``choices`` may be a function, so that a list that
        is costly to make (one that needs a heavy library) is made only when asked."""
        return tuple(self.choices()) if callable(self.choices) else self.choices

    def describe(self) -> str:
        if self.allowed():
            domain = " | ".join(map(str, self.allowed()))
        elif self.low is not None or self.high is not None:
            domain = f"[{_bound(self.low, '')}, {_bound(self.high, '')}]"
        else:
            domain = self.kind
        return f"{self.name} = {self.default!r}  ({domain}) {self.help}"

    def validate(self, scene: str, value):
        where = f"scene '{scene}': parameter '{self.name}'"
        if self.kind == "resolution":
            return parse_resolution(value, where)
        if self.kind == "str":
            value = str(value)
            if self.allowed() and value not in self.allowed():
                raise InputError(f"{where} must be one of {', '.join(self.allowed())}; got '{value}'")
            return value
        if self.kind == "bool":
            return parse_bool(value, where)
        number = parse_number(value, where, self.kind)
        values = number if self.kind == "rgb" else [number]
        for v in values:
            self._check_range(where, v)
        return number

    def _check_range(self, where, v):
        if (self.low is not None and v < self.low) or (self.high is not None and v > self.high):
            raise InputError(f"{where} = {v:g} is outside its range "
                             f"[{_bound(self.low, '-inf')}, {_bound(self.high, 'inf')}]")


def _bound(value, missing: str) -> str:
    """A range bound as text, ``missing`` when there is none."""
    if value is None:
        return missing
    return str(value)


def parse_resolution(value, where: str = "resolution") -> tuple[int, int]:
    """(width, height) from 64, "64", "96x64" or (96, 64); each side in [1, 8192]."""
    if isinstance(value, str):
        parts = value.lower().split("x")
    elif isinstance(value, (list, tuple)):
        parts = list(value)
    else:
        parts = [value]
    try:
        sides = [int(p) for p in parts]
        if any(float(p) != s for p, s in zip(parts, sides)):
            raise ValueError
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{where}: expected N or WxH, got {value!r}") from None
    if len(sides) == 1:
        sides = sides * 2
    if len(sides) != 2:
        raise InputError(f"{where}: expected N or WxH, got {value!r}")
    if not all(1 <= s <= MAX_SIDE for s in sides):
        raise InputError(f"{where}: {sides[0]}x{sides[1]} is outside 1..{MAX_SIDE} pixels a side")
    return sides[0], sides[1]


@dataclasses.dataclass(frozen=True)
class Scene:
    name: str
    title: str
    look: str                  # what to look at, for a teacher to read aloud
    concepts: tuple[str, ...]  # lecture concepts it shows
    parameters: tuple[Parameter, ...]
    builder: Callable[..., dict]

    def defaults(self) -> dict:
        return {p.name: p.default for p in self.parameters}


SCENES: dict[str, Scene] = {}


def scene(name, title, look, concepts, parameters):
    """Decorator registering a builder as a named scene."""
    def register(builder):
        SCENES[name] = Scene(name, title, look, tuple(concepts), tuple(parameters), builder)
        return builder
    return register


def get(name: str) -> Scene:
    if name not in SCENES:
        raise InputError(f"unknown scene '{name}' (available: {', '.join(sorted(SCENES))})")
    return SCENES[name]


def validate(name: str, params: dict) -> dict:
    """The complete, validated parameters of scene ``name``: defaults overridden by ``params``."""
    entry = get(name)
    known = {p.name: p for p in entry.parameters}
    unknown = [k for k in params if k not in known]
    if unknown:
        raise InputError(f"scene '{name}': unknown parameter {', '.join(unknown)} "
                         f"(valid: {', '.join(known)})")
    values = {}
    for p in entry.parameters:
        values[p.name] = p.validate(name, params[p.name]) if p.name in params \
            else p.validate(name, p.default)
    return values


def build(name: str, **params) -> dict:
    """Mitsuba scene dict of scene ``name`` with ``params`` (validated)."""
    return get(name).builder(**validate(name, params))
