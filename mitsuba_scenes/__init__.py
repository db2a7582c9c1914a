"""lightgap's scene library: teaching scenes by name, and users' own Mitsuba XML.

>>> import mitsuba_scenes
>>> "cornell-box" in mitsuba_scenes.names()
True
>>> mitsuba_scenes.describe("cornell-box")["title"]
'The Cornell box'
>>> scene_dict = mitsuba_scenes.build("cornell-box", resolution=64, material="mitsuba")   # for mi.load_dict
>>> scene_dict["sensor"]["film"]["width"]
64
"""

import local_shading  # noqa: F401  (backend and plugins before any scene is built)

from . import bidirectional, cornell, fog, lecture, lighting, objects, spectral, transport, validation  # noqa: F401  (register the scenes)
from .registry import SCENES, Parameter, build, get, parse_resolution, validate
from .phongify import phongify
from .loading import load_dict
from .user import load


def names() -> list[str]:
    """The registered scene names, sorted."""
    return sorted(SCENES)


def describe(name: str) -> dict:
    """Title, what to look at, lecture concepts and parameters (name, default, range, help)."""
    entry = get(name)
    return {
        "name": entry.name, "title": entry.title, "look": entry.look,
        "concepts": list(entry.concepts),
        "parameters": [{"name": p.name, "default": p.default, "kind": p.kind, "low": p.low,
                        "high": p.high, "choices": list(p.allowed()), "help": p.help}
                       for p in entry.parameters],
    }


__all__ = ["load", "load_dict", "phongify", "names", "describe", "build", "validate", "get",
           "parse_resolution", "Parameter", "SCENES"]
