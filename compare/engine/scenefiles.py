"""The files a user's Mitsuba XML scene loads, for keying its renders by content.

A render of ``scene.xml`` depends on more than the XML's bytes: meshes (OBJ, PLY,
serialized), textures, spectra and ``<include>``d XML files are read too, and an
edited mesh must not bring back the old picture. :func:`content_key` hashes the XML
and every file it references; a reference that cannot be resolved to one file (a
``$param`` without value, a file that does not exist) makes the scene unkeyable
(:class:`Unkeyable`), and the store then renders without caching.

References are found as Mitsuba finds them, search paths (``<path value=...>``) and
``<include>`` files followed: :mod:`mitsuba_scenes.xmlfiles`, which the loader and
``phongify`` read the scene through as well.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from local_shading.errors import InputError
from mitsuba_scenes import xmlfiles

__all__ = ["content_key", "READ_BLOCK", "scene_files", "Unkeyable"]

READ_BLOCK = 1 << 20         # hash big meshes in 1 MiB blocks, not all in memory


class Unkeyable(Exception):
    """The scene references a file that cannot be identified; its renders are not cached."""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(READ_BLOCK), b""):
            digest.update(block)
    return digest.hexdigest()


def scene_files(xml, params: dict | None = None) -> list[tuple[str, Path]]:
    """``(as written, resolved path)`` of every file ``xml`` loads, itself first, includes followed.

    Raises :class:`Unkeyable` when a reference cannot be resolved or the XML cannot be parsed."""
    try:
        return xmlfiles.scene_files(xml, params)
    except InputError as exc:
        raise Unkeyable(str(exc)) from None


def content_key(xml, params: dict | None = None) -> str:
    """A SHA-256 over the contents of every file ``xml`` loads (see :func:`scene_files`)."""
    digest = hashlib.sha256()
    for written, path in scene_files(xml, params):
        digest.update(f"{written}\0{_sha256(path)}\0".encode())
    return digest.hexdigest()
