"""Reading parameter values typed by a user: booleans and numbers, one rule each.

Scene parameters (``--set``), method options (``local:shadows=false``) and
plugin properties (``ambient="0.1,0.2,0.3"``) all arrive as text or as Python
values. These two functions turn them into typed values or raise
:class:`~local_shading.errors.InputError` with one line naming ``where`` the
value came from. Range checks stay with the caller, which knows the range — but for
the path depths (``max_depth``, ``rr_depth``), which every path-tracing plugin reads as
Mitsuba's ``path`` does: :func:`parse_depths`.

Examples
--------
>>> parse_bool("off", "shadows")
False
>>> parse_number("3.0", "light_samples", "int")
3
>>> parse_number("0.2, 0.3 0.4", "ambient", "rgb")
[0.2, 0.3, 0.4]
>>> parse_number("inf", "ambient")
Traceback (most recent call last):
...
local_shading.errors.InputError: ambient must be finite, got 'inf'
"""

from __future__ import annotations

import math

from .errors import InputError

__all__ = ["check_depths", "FALSE_WORDS", "NUMBER_KINDS", "parse_bool", "parse_depths", "parse_number",
           "TRUE_WORDS"]

TRUE_WORDS = ("true", "1", "yes", "on")
FALSE_WORDS = ("false", "0", "no", "off")
NUMBER_KINDS = ("float", "int", "rgb")


def parse_bool(value, where: str) -> bool:
    """A boolean from ``True``/``False`` or a word: true/false, 1/0, yes/no, on/off (any case).

    Parameters
    ----------
    value : bool or str
        What the user gave. ``bool("false")`` is ``True`` in Python; this is not.
    where : str
        Where the value came from, for the error message (``"method 'local': option 'shadows'"``).

    Returns
    -------
    bool
    """
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text not in TRUE_WORDS + FALSE_WORDS:
        raise InputError(f"{where} must be true or false, got {_shown(value)}")
    return text in TRUE_WORDS


def parse_number(value, where: str, kind: str = "float"):
    """A finite number, a whole number or an RGB triple from text or Python values.

    Parameters
    ----------
    value : str, int, float or sequence
        ``"0.5"``, ``2``, ``"3.0"``; for ``rgb`` also ``"0.1,0.2,0.3"``, ``"0.1 0.2 0.3"``
        or a sequence of three numbers.
    where : str
        Where the value came from, for the error message.
    kind : {"float", "int", "rgb"}
        ``float``: one finite number. ``int``: one whole number (``"3.0"`` is 3,
        ``"2.5"`` is refused). ``rgb``: one finite number, repeated to three, or three.

    Returns
    -------
    float, int or list of three floats
    """
    if kind not in NUMBER_KINDS:
        raise ValueError(f"parse_number: kind must be one of {NUMBER_KINDS}, got {kind!r}")
    parts = _parts(value)
    if kind == "rgb":
        if len(parts) == 1:
            parts = parts * 3
        if len(parts) != 3:
            raise InputError(f"{where} must be one number or three (r,g,b), got {_shown(value)}")
        return [_finite(p, value, where) for p in parts]
    if len(parts) != 1:
        raise InputError(f"{where} must be a single number, got {_shown(value)}")
    if kind == "int":
        return _whole(parts[0], value, where)
    return _finite(parts[0], value, where)


def parse_depths(props, where: str, lowest: int = 0) -> tuple[int, int]:
    """``max_depth`` and ``rr_depth`` of a path-tracing plugin, read and checked as Mitsuba's ``path``
    reads them.

    Parameters
    ----------
    props : mi.Properties or dict
        The plugin's properties (anything with ``get``): ``max_depth`` (default −1: unbounded, the
        paths ended by Russian roulette) and ``rr_depth`` (default 5).
    where : str
        The plugin's name, for the error message (``"bdpt"``).
    lowest : int
        The smallest bounded ``max_depth`` the plugin takes (0: a path of no segment, black).

    Returns
    -------
    (max_depth, rr_depth) : tuple of int

    Examples
    --------
    >>> parse_depths({"max_depth": "-1"}, "lightpaths"), parse_depths({"max_depth": 3, "rr_depth": "2"}, "bdpt")
    ((-1, 5), (3, 2))
    >>> parse_depths({"max_depth": -2}, "lightpaths")
    Traceback (most recent call last):
    ...
    local_shading.errors.InputError: lightpaths: max_depth must be -1 (unbounded) or >= 0, got -2
    >>> parse_depths({"rr_depth": "banana"}, "bdpt", lowest=1)
    Traceback (most recent call last):
    ...
    local_shading.errors.InputError: bdpt: rr_depth must be a whole number, >= 1, got 'banana'
    """
    rules = _depth_rules(lowest)
    max_depth = _whole_or_refused(props.get("max_depth", -1), f"{where}: max_depth", rules["max_depth"])
    rr_depth = _whole_or_refused(props.get("rr_depth", 5), f"{where}: rr_depth", rules["rr_depth"])
    check_depths(max_depth, rr_depth, where, lowest)
    return max_depth, rr_depth


def check_depths(max_depth: int, rr_depth: int, where: str, lowest: int = 0) -> None:
    """Refuse (one line naming ``where`` and the range) a ``max_depth`` other than −1 or ≥ ``lowest``,
    or an ``rr_depth`` below 1."""
    rules = _depth_rules(lowest)
    if max_depth != -1 and max_depth < lowest:
        raise InputError(f"{where}: max_depth must be {rules['max_depth']}, got {max_depth}")
    if rr_depth < 1:
        raise InputError(f"{where}: rr_depth must be {rules['rr_depth']}, got {rr_depth}")


def _depth_rules(lowest: int) -> dict:
    return {"max_depth": f"-1 (unbounded) or >= {lowest}", "rr_depth": ">= 1"}


def _whole_or_refused(value, where: str, rule: str) -> int:
    """A whole number, or an :class:`InputError` that states the range ``rule`` as well."""
    try:
        return parse_number(value, where, "int")
    except InputError:
        raise InputError(f"{where} must be a whole number, {rule}, got {_shown(value)}") from None


def _parts(value) -> list:
    if isinstance(value, str):
        return value.replace(",", " ").split()
    if isinstance(value, (list, tuple)):
        return list(value)
    return [value]


def _finite(part, value, where) -> float:
    try:
        number = float(part)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{where} must be float, got {_shown(value)}") from None
    if not math.isfinite(number):
        raise InputError(f"{where} must be finite, got {_shown(value)}")
    return number


def _whole(part, value, where) -> int:
    if isinstance(part, bool):
        raise InputError(f"{where} must be a whole number, got {_shown(value)}")
    try:
        return int(str(part).strip())       # exact for long digit strings, where float rounds
    except ValueError:
        pass
    try:
        number = float(part)
    except (TypeError, ValueError, OverflowError):
        number = math.nan
    if not math.isfinite(number) or number != int(number):
        raise InputError(f"{where} must be a whole number, got {_shown(value)}")
    return int(number)


def _shown(value) -> str:
    """The value as the user typed it, quoted, cut to one short line."""
    text = value if isinstance(value, str) else repr(value)
    text = " ".join(text.split())
    return repr(text[:60] + ("..." if len(text) > 60 else ""))
