"""Users' own Mitsuba 3 scenes: loading XML files with clear errors.

``load(path, **params)`` loads any Mitsuba 3 XML file; relative paths inside it
(meshes, textures) resolve against the file's folder; ``params`` fill its
``$name`` defaults. Mitsuba's errors come back as one :class:`InputError` line
naming the file and, where Mitsuba says it, the line.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import mitsuba as mi

from local_shading.errors import InputError
from local_shading.params import parse_bool

from . import xmlfiles
from .loading import LOADER_OPTIONS

__all__ = ["check_numbers", "load", "NOT_NUMBERS", "NUMERIC_TAGS", "PYTHON_TRACEBACK"]


PYTHON_TRACEBACK = "Traceback (most recent call last):"


def _one_line(path: Path, exc: BaseException) -> str:
    """Mitsuba's error as one line naming the file and line; for a Python plugin that refused
    its parameters, the plugin's own message (the traceback's last line), not the traceback."""
    head, _, traceback = str(exc).partition(PYTHON_TRACEBACK)
    # Mitsuba: 'At "file" (line 4, col 3): message' or 'Error while loading ...): message'
    m = re.search(r"line (\d+)", head)
    where = f"{path}:{m.group(1)}" if m else str(path)
    if traceback.strip():
        last = [line.strip() for line in traceback.strip().splitlines() if line.strip()][-1]
        message = re.sub(r"^[\w.]+(Error|Exception): ", "", last)
    else:
        message = re.sub(r"^.*?\): ", "", " ".join(head.split()))
        message = re.sub(r"^\[[^\]]*\]\s*", "", message)
    return f"{where}: {message[:300]}"


def _check_finite(path: Path, key: str, text: str) -> None:
    """Refuse a ``$param`` override that is a NaN or infinite number: Mitsuba would load it and
    render something (a sphere of radius NaN simply vanishes) instead of saying what is wrong."""
    for word in text.split():
        try:
            number = float(word)
        except ValueError:
            continue                      # a string parameter (a file name, a plugin type): not a number
        if not math.isfinite(number):
            raise InputError(f"{path}: parameter '{key}' = {text} is NaN or infinite; give a finite number")


# the tags whose attributes hold numbers (a <string> may spell "nan" and mean it)
NUMERIC_TAGS = ("float", "integer", "rgb", "spectrum", "point", "vector", "matrix", "translate",
                "scale", "rotate", "lookat", "default")
NOT_NUMBERS = ("name", "id", "type", "filename", "version")


def _is_finite_text(text: str) -> bool:
    """False when a word of ``text`` is a NaN or infinite number (``1e999`` included)."""
    for word in re.split(r"[\s,:]+", text):
        try:
            number = float(word)
        except ValueError:
            continue                      # a $name, a named IOR, empty: not a number here
        if not math.isfinite(number):
            return False
    return True


def check_numbers(path, params: dict | None = None) -> None:
    """Refuse a NaN or infinite number written in the scene at ``path`` or a file it includes.

    Mitsuba loads ``<float name="radius" value="nan"/>`` and renders the sphere as nothing;
    a user should hear what is wrong instead (the same rule as for ``$param`` overrides)."""
    try:
        files = xmlfiles.read_scene(path, params)
    except xmlfiles.Unresolved:
        return                            # a missing include: Mitsuba's loader names it
    for file in files:
        for element in file.root.iter():
            if element.tag not in NUMERIC_TAGS:
                continue
            for attribute, text in element.attrib.items():
                if attribute not in NOT_NUMBERS and not _is_finite_text(text):
                    label = element.get("name") or element.tag
                    raise InputError(f"{file.path}: <{element.tag}> '{label}' {attribute}=\"{text}\" "
                                     "is NaN or infinite; give a finite number")


def load(path, phongify: bool = False, **params) -> "mi.Scene":
    """Load the Mitsuba 3 XML scene at ``path`` with ``$param`` overrides; returns an ``mi.Scene``.

    With ``phongify``, its materials are first replaced by the closest ``phong``
    (:mod:`mitsuba_scenes.phongify`)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such scene file")
    phongify = parse_bool(phongify, f"{path}: phongify")
    overrides = {k: (" ".join(map(str, v)) if isinstance(v, (list, tuple)) else str(v))
                 for k, v in params.items()}
    for key, text in overrides.items():
        _check_finite(path, key, text)
    check_numbers(path, overrides)
    resolver = mi.file_resolver()
    folder = str(path.resolve().parent)
    resolver.prepend(folder)
    try:
        if phongify:
            from .phongify import phongify_xml
            return mi.load_string(phongify_xml(path, overrides).scene, **LOADER_OPTIONS, **overrides)
        return mi.load_file(str(path), **LOADER_OPTIONS, **overrides)
    except Exception as exc:
        raise InputError(_one_line(path, exc)) from None
    finally:
        # leave the resolver as it was, so one user's folder does not leak into the next load
        paths = [str(p) for p in resolver]
        resolver.clear()
        removed = False
        for p in paths:
            if p == folder and not removed:
                removed = True
                continue
            resolver.append(p)
