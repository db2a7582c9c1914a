"""A research report's plan: every input checked, every scene loaded or its failure recorded.

Bad values (an unknown named scene, method, metric, a malformed inset, a non-positive time,
a ``--set`` no scene takes) are an :class:`InputError` before anything renders. A scene that
exists by name or file but cannot be loaded (a malformed XML, a missing mesh, no camera) is
not: it becomes a :class:`Scene` with ``error`` set, reported on the page, and the other
scenes are still built.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import mitsuba_scenes
from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_number

from .. import metrics as metrics_mod
from ..engine import methods as methods_mod
from ..engine.reference import check_ref_spp, reference_method
from ..engine.render import SceneSpec, check_film, check_seed, check_spp, load_scene

__all__ = ["check_equal_time", "check_repeats", "DEFAULT_METHODS", "load", "make", "MAX_EQUAL_TIME_S",
           "MAX_REPEATS", "parse_inset", "Plan", "Scene"]

DEFAULT_METHODS = "local,path"
MAX_EQUAL_TIME_S = 3600.0     # an hour per method and scene: beyond it, a typo (ms for s?)
MAX_REPEATS = 64
_PARAM = re.compile(r"\$(\w+)")


@dataclasses.dataclass
class Scene:
    """One entry of ``--scenes``: its spec once loaded, or why it could not be."""
    entry: str                      # as the user wrote it
    label: str                      # folder name and table key (unique within the report)
    spec: SceneSpec | None = None
    size: tuple | None = None       # (width, height)
    reference: methods_mod.Method | None = None
    refused: dict = dataclasses.field(default_factory=dict)   # method label -> why it cannot render here
    ignored: list = dataclasses.field(default_factory=list)   # --set names this scene has no parameter for
    error: str | None = None


@dataclasses.dataclass(frozen=True)
class Plan:
    scenes: tuple
    methods: tuple                  # Method, in the order asked
    reference: str | None           # the --reference text, None: path (volpath in a medium)
    metrics: tuple
    spp: int
    ref_spp: int
    seed: int
    repeats: int
    equal_time: float | None
    inset: tuple | None             # (x, y, w, h) in pixels, or None: automatic
    epsilon: float
    params: dict                    # --set and --res, as given
    classes: tuple | None = None    # --classes: light path classes (studies.light_paths), None: no split


def parse_inset(text) -> tuple[int, int, int, int] | None:
    """``x,y,w,h`` in whole pixels (x, y: the top-left corner), or None."""
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 4 or not all(p.isascii() and p.isdigit() for p in parts):
        raise InputError(f"--inset expects x,y,w,h in whole pixels (e.g. 8,8,16,16), got {str(text)!r}")
    x, y, w, h = map(int, parts)
    if w == 0 or h == 0:
        raise InputError(f"--inset {text}: width and height must be at least 1 pixel")
    return x, y, w, h


def check_equal_time(text) -> float | None:
    """Seconds per method and scene for ``--equal-time``: positive, finite, at most an hour."""
    if text is None:
        return None
    seconds = parse_number(text, "--equal-time")
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_EQUAL_TIME_S):
        raise InputError(f"--equal-time must be a number of seconds in (0, {MAX_EQUAL_TIME_S:g}], got '{text}'")
    return float(seconds)


def check_repeats(text) -> int:
    text = str(text).strip()
    if not (text.isascii() and text.isdigit()) or not 1 <= int(text) <= MAX_REPEATS:
        raise InputError(f"--repeats must be a whole number in 1..{MAX_REPEATS}, got '{text}'")
    return int(text)


def _safe_label(stem: str) -> str:
    """``stem`` as one safe path component: letters, digits, ``-``, ``_`` and inner dots; never
    ``.``, ``..`` or empty (``--scenes dots/...xml`` must not write into the report's root)."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "-", stem).strip(".-") or "scene"
    return safe


def _labels(entries) -> list[str]:
    """Folder names: a scene's name or an XML file's stem, safe as one path component and unique
    (a/s.xml, b/s.xml, s-2.xml -> s, s-3, s-2: a suffix never takes a label another entry has).

    Examples
    --------
    >>> _labels(["d1/a.xml", "d2/a.xml", "a-2.xml", "dots/...xml", "cornell-box"])
    ['a', 'a-3', 'a-2', 'scene', 'cornell-box']
    """
    stems = [_safe_label(Path(entry).stem if entry.endswith(".xml") else entry) for entry in entries]
    out, taken = [], set()
    for i, stem in enumerate(stems):
        label, n = stem, 1
        # a later entry's own stem is reserved: the suffix must not take it
        while label in taken or (label != stem and label in stems[i + 1:]):
            n += 1
            label = f"{stem}-{n}"
        taken.add(label)
        out.append(label)
    return out


def _xml_parameters(path: str) -> set | None:
    """The ``$name``\\ s a user's XML uses, and ``phongify``; None if the file cannot be read
    (then every value is passed and the load says what is wrong)."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    return set(_PARAM.findall(text)) | {"phongify"}


def _scene_params(entry: str, params: dict) -> tuple[dict, list]:
    """The ``--set``/``--res`` values a scene takes, and the names it has no parameter for: a
    named scene its own parameters, a user's XML its ``$name``\\ s and ``phongify`` (Mitsuba
    refuses a value the file does not use; its film keeps its own size)."""
    own = _xml_parameters(entry) if entry.endswith(".xml") else \
        {p.name for p in mitsuba_scenes.get(entry).parameters}
    if own is None:
        return dict(params), []
    return {k: v for k, v in params.items() if k in own}, sorted(k for k in params if k not in own)


def load(scene: Scene, methods, reference, spp: int, ref_spp: int, inset) -> None:
    """Load ``scene`` (spec already set); on failure set ``scene.error`` with the one-line reason.
    A method the scene cannot be rendered with is recorded in ``scene.refused``. An inset that
    does not fit the image is bad input for every scene alike: raised."""
    try:
        mi_scene = load_scene(scene.spec)
        scene.size = check_film(mi_scene, scene.spec, max(spp, ref_spp // 2))
        ref = methods_mod.parse(reference or reference_method(mi_scene))
        methods_mod.check_scene(ref, mi_scene, scene.label)
        scene.reference = ref
    except InputError as exc:
        scene.error = str(exc)
        return
    for method in methods:
        try:
            methods_mod.check_scene(method, mi_scene, scene.label)
        except InputError as exc:
            scene.refused[method.label] = str(exc)
    if inset is not None:
        x, y, w, h = inset
        width, height = scene.size
        if x + w > width or y + h > height:
            raise InputError(f"--inset {x},{y},{w},{h} does not fit scene '{scene.label}' "
                             f"({width}x{height} pixels)")


def make(scenes, methods=DEFAULT_METHODS, reference=None, metrics=metrics_mod.DEFAULT_METRICS,
         spp=16, ref_spp=256, seed=0, repeats=1, equal_time=None, inset=None,
         epsilon=metrics_mod.RELMSE_EPSILON, params: dict | None = None) -> Plan:
    """Check every input and load every scene (see the module doc)."""
    params = dict(params or {})
    entries = [s.strip() for s in (scenes.split(",") if isinstance(scenes, str) else scenes) if str(s).strip()]
    if not entries:
        raise InputError(f"--scenes names no scene, got '{scenes}'")
    method_list = tuple(methods_mod.parse_list(methods))
    if not method_list:
        raise InputError(f"--methods names no method, got '{methods}'")
    labels = [m.label for m in method_list]
    twice = sorted({label for label in labels if labels.count(label) > 1})
    if twice:
        raise InputError(f"--methods names {', '.join(twice)} twice; each method is one row of the table")
    if reference is not None:
        methods_mod.parse(reference)
    names = tuple(metrics_mod.parse_names(metrics))
    spp, ref_spp, seed = check_spp(spp), check_ref_spp(ref_spp), check_seed(seed)
    repeats, equal_time, inset = check_repeats(repeats), check_equal_time(equal_time), parse_inset(inset)
    epsilon = metrics_mod.check_epsilon(epsilon, "relMSE epsilon")
    if "phongify" in params:        # a bad value is bad input for every scene alike, not one scene's failure
        params["phongify"] = parse_bool(params["phongify"], "--set phongify")
    out, taken = [], set()
    for entry, label in zip(entries, _labels(entries)):
        if not entry.endswith(".xml") and entry not in mitsuba_scenes.names():
            raise InputError(f"unknown scene '{entry}' (a name from 'lightgap scenes' or a Mitsuba .xml file)")
        own, ignored = _scene_params(entry, params)
        taken |= set(own)
        out.append(Scene(entry, label, SceneSpec.of(entry, **own), ignored=ignored))
    unused = sorted(set(params) - taken - {"resolution"})
    if unused:
        raise InputError(f"--set {', '.join(unused)}: no scene of the report has such a parameter")
    for scene in out:
        load(scene, method_list, reference, spp, ref_spp, inset)
    return Plan(tuple(out), method_list, reference, names, spp, ref_spp, seed, repeats, equal_time, inset,
                float(epsilon), params)
