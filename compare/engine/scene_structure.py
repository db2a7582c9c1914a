"""Which changes of a scene are *structural* (a new ``mi.load_dict``) and which *traversable* (in
place, through ``mi.traverse``): the tasks a sweep or the explorer renders, classified from the scene's
own description, not from a hand-kept list.

1. each point's Mitsuba scene dict is built (pure Python, cheap) and split into its
   *numeric leaves* (``white.diffuse_reflectance.value``: a path that is also how
   ``mi.traverse`` names the value) and everything else (plugin types, strings, transforms);
2. one scene per distinct layout is loaded to learn which leaves ``mi.traverse`` exposes as
   ``Float``, ``Color3f``, ``Point3f`` or ``Vector3f`` — those are traversable; any other leaf
   that changes makes a new structure.

Scenes are loaded without Mitsuba's optimizing merge (:func:`mitsuba_scenes.load_dict`), so two
plugin dicts that happen to be identical (the boxes' material equal to the walls' at
``wall_albedo=1, box_specular=0``) are still two objects, each with its own ``mi.traverse`` keys:
an in-place change of one never reaches the other, and which nodes are identical is not part of
the structure. Only an explicit ``{"type": "ref"}`` shares an object, and its traverse key is the
one node it names. Raw ``mi.traverse`` keys (a user's XML) are always in place, checked here
against the loaded scene's types.

:mod:`compare.engine.live_scene` renders the classified tasks on one loaded scene;
:mod:`compare.sweep.plan` makes a sweep's tasks and cuts them into jobs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

import mitsuba as mi
import numpy as np

import mitsuba_scenes
from local_shading.errors import InputError

from . import methods as methods_mod
from .render import failure_reason

__all__ = ["Errors", "IN_PLACE_TYPES", "RAW_TYPES", "Task", "classify", "key_kind"]

IN_PLACE_TYPES = ("Float", "Color3f", "Point3f", "Vector3f")
RAW_TYPES = IN_PLACE_TYPES + ("AffineTransform4f", "Transform4f", "ProjectiveTransform4f")
_TRAVERSE_CACHE: dict = {}      # layout -> (traverse types, the loaded scene), the last few
MAX_INSPECTED = 8


class Errors:
    """Collects errors, each prefixed with where it was found; raises them all at once."""

    def __init__(self):
        self.items: list[str] = []

    def add(self, where: str, message: str) -> None:
        self.items.append(f"{where}: {message}")

    def guard(self, where: str, fn, *args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except InputError as exc:
            self.add(where, str(exc))
            return None

    def raise_if_any(self, what: str = "sweep") -> None:
        if self.items:
            count = len(self.items)
            raise InputError(f"{what}: {count} error{'s' if count > 1 else ''}: " + "; ".join(self.items))


def key_kind(key: str) -> str:
    """``scene`` (a scene parameter: no dot), ``method`` (METHOD.OPTION) or ``raw`` (an mi.traverse key)."""
    if "." not in key:
        return "scene"
    return "method" if key.split(".")[0] in methods_mod.NAMES else "raw"


@dataclasses.dataclass
class Task:
    """One scene × point × repeat: what a worker needs to render and measure it."""
    scene_index: int
    point: int
    repeat: int
    scene: str                       # a scene name or a user's XML path
    scene_params: dict               # fixed and swept scene parameters (a SceneSpec's)
    raw: dict                        # raw mi.traverse keys -> values
    method_options: dict             # method name -> {option: value}
    columns: dict                    # swept key -> value, as the table shows it
    seed: int
    structure: str = ""              # tasks with one structure share a loaded scene
    in_place: dict = dataclasses.field(default_factory=dict)   # traverse key -> value

    @property
    def id(self) -> tuple:
        return (self.scene_index, self.point, self.repeat)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_numeric_leaf(v) -> bool:
    return _is_number(v) or isinstance(v, (list, tuple)) and 0 < len(v) <= 4 and all(map(_is_number, v))


def _plain(v):
    """A JSON-able stand-in for a leaf (transforms by their matrix)."""
    if _is_numeric_leaf(v) or isinstance(v, (str, bool)) or v is None:
        return list(v) if isinstance(v, tuple) else v
    if "Transform" in type(v).__name__:
        return {"transform": np.array(v.matrix, dtype=float).round(12).tolist()}
    return repr(v)


def _walk(node: dict, prefix: str, leaves: dict, skeleton: dict) -> None:
    for key, value in node.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            sub: dict = {}
            skeleton[key] = sub
            _walk(value, path + ".", leaves, sub)
        elif _is_numeric_leaf(value) and key != "type":
            leaves[path] = _plain(value)
            skeleton[key] = "#"
        else:
            skeleton[key] = _plain(value)


def canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, default=lambda o: _plain(o))


def layout(scene_dict: dict):
    """(numeric leaves, the dict's skeleton without them)."""
    leaves, skeleton = {}, {}
    _walk(scene_dict, "", leaves, skeleton)
    return leaves, skeleton


def traverse_types(task: Task, scene_dict: dict | None, key: str, methods=()) -> dict:
    """``{traverse key: type name}`` of the scene as Mitsuba loads it (one load per layout); each of
    ``methods`` that cannot render that scene (:func:`compare.engine.methods.check_scene`) is refused here."""
    if key not in _TRAVERSE_CACHE:
        try:
            scene = mitsuba_scenes.load(task.scene, **task.scene_params) if scene_dict is None \
                else mitsuba_scenes.load_dict(scene_dict)
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"scene '{task.scene}': {failure_reason(exc)}") from None
        params = mi.traverse(scene)
        _TRAVERSE_CACHE[key] = ({k: type(params[k]).__name__ for k in params.keys()}, scene)
        while len(_TRAVERSE_CACHE) > MAX_INSPECTED:
            del _TRAVERSE_CACHE[next(iter(_TRAVERSE_CACHE))]
    types, scene = _TRAVERSE_CACHE[key]
    for label in methods:
        methods_mod.check_scene(methods_mod.parse(label), scene, task.scene)
    return types


def classify(all_tasks: list[Task], methods=()) -> dict:
    """Fill in each task's ``structure`` and ``in_place`` values; returns what each swept scene
    parameter turned out to be (``traversable`` or ``structural``). A method that cannot render
    one of the structures (ptracer through an orthographic camera, a global method on classic
    Phong) is refused here, before any render."""
    layouts = {}
    for task in all_tasks:
        if task.scene.endswith(".xml"):
            types = traverse_types(task, None, "xml|" + canonical([task.scene, task.scene_params]), methods)
            task.structure = _digest([task.scene, task.scene_params])
            task.in_place = {}
            layouts.setdefault(task.structure, types)
            continue
        scene_dict = mitsuba_scenes.build(task.scene, **task.scene_params)
        leaves, skeleton = layout(scene_dict)
        shape = canonical([task.scene, skeleton])
        types = traverse_types(task, scene_dict, shape, methods)
        in_place, fixed = {}, {}
        for path, value in leaves.items():
            if types.get(path) in IN_PLACE_TYPES:
                in_place[path] = value
            else:
                fixed[path] = value
        task.structure = _digest([shape, fixed])
        task.in_place = in_place
        layouts.setdefault(task.structure, types)
    _check_raw(all_tasks, layouts)
    all_tasks.sort(key=lambda t: (t.structure, t.id))
    return _kinds(all_tasks)


def _digest(obj) -> str:
    return hashlib.sha256(canonical(obj).encode()).hexdigest()[:16]


def _check_raw(all_tasks: list[Task], layouts: dict) -> None:
    """Raw mi.traverse keys: present in the loaded scene, of a type a sweep can set, values that fit it."""
    errors, seen = Errors(), set()
    for task in all_tasks:
        types = layouts[task.structure]
        for key, value in task.raw.items():
            if (key, task.scene, canonical(value)) in seen:
                continue
            seen.add((key, task.scene, canonical(value)))
            message = raw_error(key, value, types, task.scene)
            if message:
                errors.add(key, message)
    errors.raise_if_any()


def raw_error(key: str, value, types: dict, scene: str) -> str | None:
    kind = types.get(key)
    if kind is None:
        close = sorted(k for k in types if k.split(".")[0] == key.split(".")[0])[:6]
        return f"the scene '{scene}' has no mi.traverse key '{key}'" + (
            f" (similar: {', '.join(close)})" if close else "")
    if key.endswith("film.size") or key.endswith("film.crop_size"):
        return ("the film's size is not swept in place (it changes every buffer): "
                "sweep the scene parameter 'resolution' instead")
    if kind not in RAW_TYPES:
        return f"is a {kind}; a sweep sets only {', '.join(RAW_TYPES)} values in place"
    return _raw_value_error(kind, value)


def _raw_value_error(kind: str, value) -> str | None:
    if "Transform" in kind:
        ok = isinstance(value, list) and len(value) == 4 and all(
            isinstance(r, list) and len(r) == 4 and all(map(_is_number, r)) for r in value)
        return None if ok else f"is a 4x4 transform: give [[a, b, c, d], x4], got {value!r}"
    if kind == "Float":
        return None if _is_number(value) else f"is a scalar Float: give one number, got {value!r}"
    ok = _is_number(value) or isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))
    return None if ok else f"is a {kind}: give one number or three, got {value!r}"


def _kinds(all_tasks: list[Task]) -> dict:
    """For each swept key, ``traversable`` if changing it alone never changed the structure."""
    out = {}
    keys = list(all_tasks[0].columns) if all_tasks else []
    for key in keys:
        kind = key_kind(key)
        if kind == "method":
            out[key] = "method option (one integrator per value)"
            continue
        if kind == "raw":
            out[key] = "traversable (raw mi.traverse key)"
            continue
        by_rest: dict = {}
        for t in all_tasks:
            rest = canonical([t.scene, {k: v for k, v in t.columns.items() if k != key}])
            by_rest.setdefault(rest, set()).add(t.structure)
        out[key] = "structural (rebuilds the scene)" if any(len(s) > 1 for s in by_rest.values()) \
            else "traversable (in place)"
    return out
