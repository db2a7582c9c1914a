"""From a sweep's points to tasks, grouped so that each worker rebuilds its scene as rarely as possible.

A task is one scene × grid point × repeat. Whether moving from one point to the next needs a
new ``mi.load_dict`` (a *structural* change: a rebuild, and Mitsuba's scene loading grows the
process) or only ``mi.traverse`` updates (a *traversable* change: in place, no recompilation)
is decided from the scene's own description, not from a hand-kept list:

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
one node it names.

Tasks are ordered by structure, so a worker meets each structure once. Raw ``mi.traverse``
keys (a user's XML) are always in place, checked here against the loaded scene's types.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

from local_shading.errors import InputError

from .sweep_spec import Errors, Spec, key_kind

IN_PLACE_TYPES = ("Float", "Color3f", "Point3f", "Vector3f")
RAW_TYPES = IN_PLACE_TYPES + ("AffineTransform4f", "Transform4f", "ProjectiveTransform4f")
_TRAVERSE_CACHE: dict = {}      # layout -> (traverse types, the loaded scene), the last few
MAX_INSPECTED = 8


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


def tasks(spec: Spec) -> list[Task]:
    """Every task of ``spec`` in table order (scene, point, repeat); cheap, loads nothing."""
    out = []
    for s, scene in enumerate(spec.scenes):
        for p, point in enumerate(spec.points()):
            scene_params, raw, options = dict(spec.params), {}, {}
            for key, value in point.items():
                kind = key_kind(key)
                if kind == "scene":
                    scene_params[key] = value
                elif kind == "method":
                    name, option = key.split(".", 1)
                    options.setdefault(name, {})[option] = value
                else:
                    raw[key] = value
            for r in range(spec.repeats):
                out.append(Task(s, p, r, scene, scene_params, raw, options, dict(point), spec.seed + r))
    return out


# -- the scene dict, flattened -------------------------------------------------------------

def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_numeric_leaf(v) -> bool:
    return _is_number(v) or isinstance(v, (list, tuple)) and 0 < len(v) <= 4 and all(map(_is_number, v))


def _plain(v):
    """A JSON-able stand-in for a leaf (transforms by their matrix)."""
    if _is_numeric_leaf(v) or isinstance(v, (str, bool)) or v is None:
        return list(v) if isinstance(v, tuple) else v
    if "Transform" in type(v).__name__:
        import numpy as np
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


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, default=lambda o: _plain(o))


def _layout(scene_dict: dict):
    """(numeric leaves, the dict's skeleton without them)."""
    leaves, skeleton = {}, {}
    _walk(scene_dict, "", leaves, skeleton)
    return leaves, skeleton


def _traverse_types(task: Task, scene_dict: dict | None, key: str, methods=()) -> dict:
    """``{traverse key: type name}`` of the scene as Mitsuba loads it (one load per layout); each of
    ``methods`` that cannot render that scene (:func:`compare.methods.check_scene`) is refused here."""
    if key not in _TRAVERSE_CACHE:
        import mitsuba as mi
        import mitsuba_scenes
        from .render import failure_reason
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
    from . import methods as methods_mod
    for label in methods:
        methods_mod.check_scene(methods_mod.parse(label), scene, task.scene)
    return types


def classify(all_tasks: list[Task], methods=()) -> dict:
    """Fill in each task's ``structure`` and ``in_place`` values; returns what each swept scene
    parameter turned out to be (``traversable`` or ``structural``). A method that cannot render
    one of the structures (ptracer through an orthographic camera, a global method on classic
    Phong) is refused here, before any render."""
    import mitsuba_scenes
    layouts = {}
    for task in all_tasks:
        if task.scene.endswith(".xml"):
            types = _traverse_types(task, None, "xml|" + _canonical([task.scene, task.scene_params]), methods)
            task.structure = _digest([task.scene, task.scene_params])
            task.in_place = {}
            layouts.setdefault(task.structure, types)
            continue
        scene_dict = mitsuba_scenes.build(task.scene, **task.scene_params)
        leaves, skeleton = _layout(scene_dict)
        shape = _canonical([task.scene, skeleton])
        types = _traverse_types(task, scene_dict, shape, methods)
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


def check_raw_keys(spec: Spec) -> None:
    """Before anything else runs: each raw mi.traverse key exists in each scene (as loaded with the
    first point's parameters) with a settable type, and each of its values fits that type."""
    if not any(key_kind(k) == "raw" for k in spec.keys):
        return
    import mitsuba_scenes
    errors = Errors()
    first = {}
    for task in tasks(spec):
        if task.scene_index not in first:
            first[task.scene_index] = task
    for task in first.values():
        if task.scene.endswith(".xml"):
            types = _traverse_types(task, None, "xml|" + _canonical([task.scene, task.scene_params]))
        else:
            scene_dict = mitsuba_scenes.build(task.scene, **task.scene_params)
            _, skeleton = _layout(scene_dict)
            types = _traverse_types(task, scene_dict, _canonical([task.scene, skeleton]))
        for axis in spec.axes:
            for key, values in zip(axis.keys, axis.values):
                if key_kind(key) == "raw":
                    for value in values:
                        message = _raw_error(key, value, types, task.scene)
                        if message and f"{key}: {message}" not in errors.items:
                            errors.add(key, message)
    errors.raise_if_any()


def _digest(obj) -> str:
    return hashlib.sha256(_canonical(obj).encode()).hexdigest()[:16]


def _check_raw(all_tasks: list[Task], layouts: dict) -> None:
    """Raw mi.traverse keys: present in the loaded scene, of a type a sweep can set, values that fit it."""
    errors, seen = Errors(), set()
    for task in all_tasks:
        types = layouts[task.structure]
        for key, value in task.raw.items():
            if (key, task.scene, _canonical(value)) in seen:
                continue
            seen.add((key, task.scene, _canonical(value)))
            message = _raw_error(key, value, types, task.scene)
            if message:
                errors.add(key, message)
    errors.raise_if_any()


def _raw_error(key: str, value, types: dict, scene: str) -> str | None:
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
            rest = _canonical([t.scene, {k: v for k, v in t.columns.items() if k != key}])
            by_rest.setdefault(rest, set()).add(t.structure)
        out[key] = "structural (rebuilds the scene)" if any(len(s) > 1 for s in by_rest.values()) \
            else "traversable (in place)"
    return out


def parameter_kinds(scene: str, params: dict | None = None) -> dict:
    """Each parameter of a named scene: ``traversable`` (a sweep changes it in place) or
    ``structural`` (a sweep rebuilds the scene for each value), probed with two values inside its
    range (with ``params`` fixed); strings, booleans and the resolution are structural."""
    import mitsuba_scenes
    from .sweep_spec import Axis
    out = {}
    base = dict(params or {})
    for p in mitsuba_scenes.get(scene).parameters:
        if p.kind not in ("float", "int", "rgb") or p.name in base:
            out[p.name] = "structural" if p.name not in base else "fixed"
            continue
        default = p.default if p.kind != "rgb" else sum(p.default) / 3
        if p.low is not None and p.high is not None:      # inside the range, where the scene is typical
            a, b = p.low + (p.high - p.low) / 3, p.low + 2 * (p.high - p.low) / 3
        else:
            a, b = default, default + max(1.0, abs(default)) / 2
        if p.kind == "int":
            a, b = round(a), round(a) + 1
        spec = Spec((scene,), base, (Axis((p.name,), ((a, b),)),), ("local",), ("mse",))
        probe = tasks(spec)
        classify(probe)
        out[p.name] = "traversable" if probe[0].structure == probe[1].structure else "structural"
    return out


def jobs(all_tasks: list[Task], workers: int, max_size: int = 8) -> list[list[Task]]:
    """Tasks cut into jobs: one structure per job, a structure spread over at most ``workers``
    jobs (each worker loads it once), no job above ``max_size`` tasks (what a kill can lose)."""
    groups: dict = {}
    for t in all_tasks:
        groups.setdefault(t.structure, []).append(t)
    out = []
    for group in groups.values():
        size = max(1, min(max_size, -(-len(group) // max(1, workers))))
        out += [group[i:i + size] for i in range(0, len(group), size)]
    return out
