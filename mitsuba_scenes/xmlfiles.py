"""The files of a user's Mitsuba 3 XML scene, found the way Mitsuba finds them.

A scene is more than its XML file: ``<include filename="..."/>`` pulls in other XML
files, meshes, textures and spectra are read through ``filename`` properties, and
``<path value="..."/>`` adds a folder (relative to the XML file that names it) to
the search path Mitsuba's file resolver tries. The render cache keys a scene by all
of those files, ``phongify`` converts the materials of the included files too, and
the loader checks their numbers; each of them reads the scene through this module,
so the three agree on what the scene is.

A reference is tried, in Mitsuba's order, against the folders of the ``<path>``
tags seen so far (the latest first), the main XML's own folder (which
:func:`mitsuba_scenes.user.load` puts first on the resolver), the including file's
folder and the current folder. ``$name`` is filled from the scene's ``<default>``\\ s
and the caller's parameters (the caller's win).
"""

from __future__ import annotations

import copy
import dataclasses
import os
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path

from local_shading.errors import InputError

__all__ = ["MAX_INCLUDE_DEPTH", "Unresolved", "XmlFile", "inlined", "parse", "read_scene", "scene_files"]

MAX_INCLUDE_DEPTH = 16       # deeper than any real scene; stops an include cycle
_PARAM = re.compile(r"\$(\w+)")


class Unresolved(InputError):
    """A reference of the scene that names no file (a ``$param`` without value, a missing file)."""


@dataclasses.dataclass
class XmlFile:
    """One XML file of a scene: its resolved path, its parsed tree, the folders its references are tried in."""
    path: Path
    root: ElementTree.Element
    folders: list[Path]
    values: dict                     # $name -> value: the file's defaults, then the caller's


def parse(path: Path) -> ElementTree.Element:
    """The root element of the XML file at ``path``; :class:`InputError` (one line) when it is malformed.

    Python's expat does not fetch external entities, so a hostile DOCTYPE reads nothing."""
    try:
        return ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise InputError(f"{path}: malformed XML ({exc})") from None
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror or exc}") from None


def substitute(value: str, values: dict, where: Path) -> str:
    """``value`` with every ``$name`` filled from ``values``."""
    def fill(m):
        if m.group(1) not in values:
            raise Unresolved(f"{where}: '{value}' names ${m.group(1)}, which has no value")
        return str(values[m.group(1)])
    return _PARAM.sub(fill, value)


def resolve(value: str, folders: list[Path], where: Path) -> Path:
    """The file ``value`` names, tried against ``folders`` in order (an absolute path as it is)."""
    path = Path(value).expanduser()
    candidates = [path] if path.is_absolute() else [folder / path for folder in folders]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise Unresolved(f"{where}: references '{value}', which is not a file")


def references(root) -> list[ElementTree.Element]:
    """The elements of ``root`` that name a file, in document order: a ``filename`` property
    (``<string name="filename" value=...>``) or attribute (``<include filename=...>``)."""
    return [e for e in root.iter()
            if (e.get("name") == "filename" and e.get("value") is not None) or e.get("filename") is not None]


def written_name(element) -> str:
    """The file name as the XML writes it (before ``$name`` and search paths)."""
    return element.get("value") if element.get("name") == "filename" else element.get("filename")


def _search_paths(root, file: Path, values: dict) -> list[Path]:
    """The folders this file's ``<path>`` tags add, the latest first (Mitsuba prepends each)."""
    added = []
    for element in root.iter("path"):
        value = element.get("value")
        if value:
            folder = Path(substitute(value, values, file)).expanduser()
            added.insert(0, folder if folder.is_absolute() else (file.parent / folder).resolve())
    return added


def read_scene(xml, params: dict | None = None) -> list[XmlFile]:
    """Every XML file of the scene at ``xml``, the main one first, includes followed breadth-first.

    Raises :class:`Unresolved` when an include cannot be found, :class:`InputError` when a file
    cannot be parsed or includes nest deeper than :data:`MAX_INCLUDE_DEPTH`."""
    main = Path(xml).resolve()
    params = {k: (" ".join(map(str, v)) if isinstance(v, (list, tuple)) else v) for k, v in (params or {}).items()}
    files: list[XmlFile] = []
    pending, seen, search = [(main, 0)], {main}, []
    while pending:
        current, depth = pending.pop(0)
        root = parse(current)
        values = {e.get("name"): e.get("value") for e in root.iter("default") if e.get("name")}
        values.update(params)
        search = _search_paths(root, current, values) + search
        folders = [*search, main.parent, current.parent, Path(os.getcwd())]
        files.append(XmlFile(current, root, folders, values))
        for element in root.iter("include"):
            path = resolve(substitute(element.get("filename") or "", values, current), folders, current)
            if path not in seen:
                if depth + 1 > MAX_INCLUDE_DEPTH:
                    raise InputError(f"{current}: includes nest deeper than {MAX_INCLUDE_DEPTH}")
                seen.add(path)
                pending.append((path, depth + 1))
    return files


def scene_files(xml, params: dict | None = None) -> list[tuple[str, Path]]:
    """``(as written, resolved path)`` of every file the scene at ``xml`` loads, itself first.

    Raises :class:`Unresolved` when a reference names no file.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / "common").mkdir()
    >>> _ = (folder / "common" / "a.obj").write_text("v 0 0 0")
    >>> _ = (folder / "scene.xml").write_text('<scene version="3.0.0"><path value="common"/>'
    ...     '<shape type="obj"><string name="filename" value="a.obj"/></shape></scene>')
    >>> [(written, path.name) for written, path in scene_files(folder / "scene.xml")]
    [('scene.xml', 'scene.xml'), ('a.obj', 'a.obj')]
    """
    files = read_scene(xml, params)
    found = [(Path(xml).name if files else str(xml), files[0].path)]
    for file in files:
        for element in references(file.root):
            written = written_name(element)
            found.append((written, resolve(substitute(written, file.values, file.path), file.folders, file.path)))
    return found


def _make_absolute(root, file: XmlFile) -> None:
    """Each ``<path>`` and each file reference of ``root`` as an absolute path, where it resolves,
    so that the text loads from any folder (``mi.load_string`` has no file to be relative to)."""
    for element in root.iter("path"):
        if element.get("value"):
            element.set("value", str((file.path.parent / substitute(element.get("value"), file.values,
                                                                     file.path)).resolve()))
    for element in references(root):
        try:
            path = resolve(substitute(written_name(element), file.values, file.path), file.folders, file.path)
        except Unresolved:
            continue                 # left as written: Mitsuba's loader names what is missing
        element.set("value" if element.get("name") == "filename" else "filename", str(path))


def _inlined(file: XmlFile, files: dict, depth: int) -> ElementTree.Element:
    if depth > MAX_INCLUDE_DEPTH:
        raise InputError(f"{file.path}: includes nest deeper than {MAX_INCLUDE_DEPTH}")
    root = copy.deepcopy(file.root)
    includes = [(parent, child) for parent in root.iter() for child in parent if child.tag == "include"]
    _make_absolute(root, file)
    for parent, include in includes:
        nested = _inlined(files[Path(include.get("filename"))], files, depth + 1)
        at = list(parent).index(include)
        parent.remove(include)
        for offset, child in enumerate(nested):
            parent.insert(at + offset, child)
    return root


def inlined(xml, params: dict | None = None) -> ElementTree.Element:
    """The scene at ``xml`` as one tree: every ``<include>`` replaced by the included file's
    elements, every file reference and ``<path>`` absolute (see :func:`read_scene` for the errors).

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "part.xml").write_text('<scene version="3.0.0"><bsdf type="diffuse" id="b"/></scene>')
    >>> _ = (folder / "s.xml").write_text('<scene version="3.0.0"><include filename="part.xml"/></scene>')
    >>> [(e.tag, e.get("id")) for e in inlined(folder / "s.xml")]
    [('bsdf', 'b')]
    """
    files = {file.path: file for file in read_scene(xml, params)}
    return _inlined(files[Path(xml).resolve()], files, 0)
