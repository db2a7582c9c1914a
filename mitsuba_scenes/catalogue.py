"""The teaching scenes' descriptions as a file in the repository, for ``lightgap scenes`` and ``--help``.

Listing and describing the scenes needs no renderer, but the scene modules build Mitsuba objects and
importing them imports Mitsuba (about half a second). So what :func:`mitsuba_scenes.describe` and
:meth:`mitsuba_scenes.Parameter.describe` say of every registered scene is kept in
``data/scenes.json``, and ``lightgap scenes`` reads that file without importing this package
(:mod:`compare.cli.scenes`). A test checks the file against the live registry, entry for entry;
after changing a scene, regenerate it::

    PYTHONPATH=$PWD .venv/bin/python -m mitsuba_scenes.catalogue
"""

from __future__ import annotations

import json
from pathlib import Path

from . import describe, get, names

__all__ = ["CATALOGUE", "entries", "text", "write"]

CATALOGUE = Path(__file__).resolve().parent / "data" / "scenes.json"


def entries() -> list[dict]:
    """For each registered scene, in name order: ``{"description": describe(name), "parameter_lines":
    [each parameter's describe()]}``."""
    return [{"description": describe(name), "parameter_lines": [p.describe() for p in get(name).parameters]}
            for name in names()]


def text() -> str:
    """The catalogue file's contents for the registry as it is now."""
    return json.dumps({"scenes": entries()}, indent=1, ensure_ascii=False) + "\n"


def write(path: Path = CATALOGUE) -> Path:
    """Write :func:`text` to ``path`` (default: the repository's catalogue)."""
    path.write_text(text(), encoding="utf-8")
    return path


if __name__ == "__main__":
    print(f"wrote {write()}")
