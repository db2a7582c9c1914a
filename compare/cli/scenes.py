"""``lightgap scenes``: the teaching scenes listed or one described, from the repository's catalogue.

The catalogue (``mitsuba_scenes/data/scenes.json``, :mod:`mitsuba_scenes.catalogue`; a test keeps it
equal to the registry) is read without importing :mod:`mitsuba_scenes`, whose scene modules import
Mitsuba: listing the scenes takes a tenth of a second instead of a second. A name the catalogue does
not hold (a typo) goes to the registry itself, which refuses it with its own one line.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import textwrap
from pathlib import Path

__all__ = ["add_scenes_parser", "catalogue", "PARSERS", "RUN", "run_scenes"]


def add_scenes_parser(sub, command) -> None:
    """Add ``scenes`` to the subparsers ``sub``; ``command`` is the CLI's subcommand helper."""
    p = command(sub, "scenes", "list the scenes, or describe one", ["lightgap scenes", "lightgap scenes cornell-box"])
    p.add_argument("name", nargs="?", help="scene to describe")
    p.add_argument("--json", action="store_true", help="print JSON")


def catalogue() -> dict:
    """``{name: {"description": ..., "parameter_lines": [...]}}`` from the catalogue file; from the live
    registry where the file is missing or unreadable (a broken checkout: slower, never wrong)."""
    spec = importlib.util.find_spec("mitsuba_scenes")        # finds the package without importing it
    try:
        path = Path(next(iter(spec.submodule_search_locations))) / "data" / "scenes.json"
        entries = json.loads(path.read_text(encoding="utf-8"))["scenes"]
    except (AttributeError, TypeError, StopIteration, OSError, ValueError, KeyError):
        # the scene registry: Mitsuba and every scene module, only when the file cannot be read
        entries = importlib.import_module("mitsuba_scenes.catalogue").entries()
    return {e["description"]["name"]: e for e in entries}


def run_scenes(args, console) -> int:
    scenes = catalogue()
    if args.name is None:
        entries = [e["description"] for e in scenes.values()]
        if args.json:
            print(json.dumps(entries, indent=1))
        else:
            width = max(len(e["name"]) for e in entries)
            for e in entries:
                print(f"{e['name']:<{width}}  {e['title']}")
        return 0
    if args.name not in scenes:        # the registry's own refusal (InputError: unknown scene, and the names)
        importlib.import_module("mitsuba_scenes").get(args.name)
    d, lines = scenes[args.name]["description"], scenes[args.name]["parameter_lines"]
    if args.json:
        print(json.dumps(d, indent=1))
        return 0
    print(f"{d['name']}: {d['title']}\n")
    print(textwrap.fill(d["look"], 88) + "\n")
    print("concepts: " + ", ".join(d["concepts"]) + "\n\nparameters:")
    for line in lines:
        print("  " + line)
    return 0


PARSERS = {"scenes": add_scenes_parser}
RUN = {"scenes": run_scenes}
