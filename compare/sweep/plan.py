"""From a sweep's points to tasks, grouped so that each worker rebuilds its scene as rarely as possible.

A task is one scene × grid point × repeat (:class:`compare.engine.scene_structure.Task`). Whether
moving from one point to the next needs a new ``mi.load_dict`` (a *structural* change: a rebuild, and
Mitsuba's scene loading grows the process) or only ``mi.traverse`` updates (a *traversable* change: in
place, no recompilation) is decided from the scene's own description by
:func:`compare.engine.scene_structure.classify` (the explorer classifies its scenes with it too).

Tasks are ordered by structure, so a worker meets each structure once; :func:`jobs` cuts them for
the executors. Raw ``mi.traverse`` keys (a user's XML) are always in place, checked against the
loaded scene's types before anything renders (:func:`check_raw_keys`).
"""

from __future__ import annotations

import mitsuba_scenes

from ..engine.scene_structure import Errors, Task, canonical, classify, layout, raw_error, traverse_types
from .spec import Axis, Spec, key_kind

__all__ = ["Task", "check_raw_keys", "classify", "jobs", "parameter_kinds", "tasks"]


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


def check_raw_keys(spec: Spec) -> None:
    """Before anything else runs: each raw mi.traverse key exists in each scene (as loaded with the
    first point's parameters) with a settable type, and each of its values fits that type."""
    if not any(key_kind(k) == "raw" for k in spec.keys):
        return
    errors = Errors()
    first = {}
    for task in tasks(spec):
        if task.scene_index not in first:
            first[task.scene_index] = task
    for task in first.values():
        if task.scene.endswith(".xml"):
            types = traverse_types(task, None, "xml|" + canonical([task.scene, task.scene_params]))
        else:
            scene_dict = mitsuba_scenes.build(task.scene, **task.scene_params)
            _, skeleton = layout(scene_dict)
            types = traverse_types(task, scene_dict, canonical([task.scene, skeleton]))
        for axis in spec.axes:
            for key, values in zip(axis.keys, axis.values):
                if key_kind(key) == "raw":
                    for value in values:
                        message = raw_error(key, value, types, task.scene)
                        if message and f"{key}: {message}" not in errors.items:
                            errors.add(key, message)
    errors.raise_if_any()


def parameter_kinds(scene: str, params: dict | None = None) -> dict:
    """Each parameter of a named scene: ``traversable`` (a sweep changes it in place) or
    ``structural`` (a sweep rebuilds the scene for each value), probed with two values inside its
    range (with ``params`` fixed); strings, booleans and the resolution are structural."""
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
