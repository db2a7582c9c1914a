"""The files a user's Mitsuba XML scene loads, for keying its renders by content.

A render of ``scene.xml`` depends on more than the XML's bytes: meshes (OBJ, PLY,
serialized), textures, spectra and ``<include>``d XML files are read too, and an
edited mesh must not bring back the old picture. :func:`content_key` hashes the XML
and every file it references; a reference that cannot be resolved to one file (a
``$param`` without value, a file that does not exist) makes the scene unkeyable
(:class:`Unkeyable`), and the store then renders without caching.

References are found as Mitsuba finds them (``mitsuba_scenes.user.load``): any
``filename`` property (``<string name="filename" value="..."/>``) or attribute
(``<include filename="..."/>``, ``<spectrum filename="..."/>``), ``$name`` filled
from the scene's ``<default>``\\ s and the caller's parameters, relative paths
tried against the XML's own folder (which the loader puts first on Mitsuba's
file resolver), then the including file's folder, then the current folder.
"""

from __future__ import annotations

import hashlib
import os
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path

__all__ = ["content_key", "MAX_INCLUDE_DEPTH", "READ_BLOCK", "scene_files", "Unkeyable"]

_PARAM = re.compile(r"\$(\w+)")
MAX_INCLUDE_DEPTH = 16       # deeper than any real scene; stops an include cycle
READ_BLOCK = 1 << 20         # hash big meshes in 1 MiB blocks, not all in memory


class Unkeyable(Exception):
    """The scene references a file that cannot be identified; its renders are not cached."""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(READ_BLOCK), b""):
            digest.update(block)
    return digest.hexdigest()


def _substitute(value: str, params: dict, where: Path) -> str:
    def fill(m):
        if m.group(1) not in params:
            raise Unkeyable(f"{where}: '{value}' names ${m.group(1)}, which has no value")
        return str(params[m.group(1)])
    return _PARAM.sub(fill, value)


def _resolve(value: str, folders: list[Path], where: Path) -> Path:
    path = Path(value).expanduser()
    candidates = [path] if path.is_absolute() else [folder / path for folder in folders]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise Unkeyable(f"{where}: references '{value}', which is not a file")


def _references(root) -> list[str]:
    """The file names an XML tree references, in document order."""
    names = []
    for element in root.iter():
        if element.get("name") == "filename" and element.get("value") is not None:
            names.append(element.get("value"))
        elif element.get("filename") is not None:
            names.append(element.get("filename"))
    return names


def scene_files(xml, params: dict | None = None) -> list[tuple[str, Path]]:
    """``(as written, resolved path)`` of every file ``xml`` loads, itself first, includes followed.

    Raises :class:`Unkeyable` when a reference cannot be resolved or the XML cannot be parsed."""
    main = Path(xml).resolve()
    params = {k: (" ".join(map(str, v)) if isinstance(v, (list, tuple)) else v) for k, v in (params or {}).items()}
    found: list[tuple[str, Path]] = [(str(xml), main)]
    pending = [(main, 0)]
    seen = {main}
    while pending:
        current, depth = pending.pop(0)
        try:
            root = ElementTree.parse(current).getroot()
        except (ElementTree.ParseError, OSError) as exc:
            raise Unkeyable(f"{current}: {exc}") from None
        values = {e.get("name"): e.get("value") for e in root.iter("default") if e.get("name")}
        values.update(params)     # the caller's values win over the file's defaults
        folders = [main.parent, current.parent, Path(os.getcwd())]
        for written in _references(root):
            path = _resolve(_substitute(written, values, current), folders, current)
            found.append((written, path))
            if path.suffix.lower() == ".xml" and path not in seen:
                if depth + 1 > MAX_INCLUDE_DEPTH:
                    raise Unkeyable(f"{current}: includes nest deeper than {MAX_INCLUDE_DEPTH}")
                seen.add(path)
                pending.append((path, depth + 1))
    return found


def content_key(xml, params: dict | None = None) -> str:
    """A SHA-256 over the contents of every file ``xml`` loads (see :func:`scene_files`)."""
    digest = hashlib.sha256()
    for written, path in scene_files(xml, params):
        digest.update(f"{written}\0{_sha256(path)}\0".encode())
    return digest.hexdigest()
