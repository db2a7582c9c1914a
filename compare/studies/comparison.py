"""One scene, several methods, one reference: renders, metric rows, maps and files.

:func:`run` is four steps, each a function of its own:

1. :func:`plan`: validate scene, methods, sample counts, metrics and ε, and refuse what
   cannot be rendered (:func:`compare.engine.methods.check_scene`), before any progress line;
2. :func:`reference`: **the reference** — Mitsuba's ``path`` at ``ref_spp`` as the mean of
   two independent halves, so that its own noise is known (sweeps use the same
   definition, :func:`render_reference`);
3. :func:`measure`: each method rendered and measured against it, one :class:`Row` per
   method with each metric's ± (half the spread against the two halves; not for FLIP,
   whose cost it would triple), a flag when the difference is within the reference's own
   noise, and the metrics undefined for the pair with the reason (FLIP of a black
   reference); when a ``local`` method is compared, :func:`fit_local_ambient` fits the
   ambient radiance that best fakes the missing light (:func:`compare.studies.analysis.fit_ambient`);
4. :func:`write_files`: with ``out_dir``, ``reference.exr/.png``, per method
   ``SLUG.exr/.png`` and error maps (``SLUG.signed/.abs/.rel/.flip.png`` + EXR),
   ``indirect.exr/.png`` (reference − the first local method: the light local
   illumination misses) and ``metrics.json``.
"""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

import mitsuba_scenes
from local_shading import atomic
from local_shading.errors import InputError
from local_shading.params import parse_bool

from .. import metrics as metrics_mod
from ..engine import methods as methods_mod
from ..engine.reference import REFERENCE_METHOD, Reference, check_ref_spp, reference, reference_method
from ..engine.render import Render, SceneSpec, check_film, check_seed, check_spp, load_scene
from ..engine.store import Store
from ..engine.util import check_output_dir, json_safe
from ..image.io import write_exr, write_png
from ..metrics import maps
from . import analysis, light_paths

__all__ = ["BLACK_REFERENCE", "COMPARE_METRICS", "Comparison", "fit_local_ambient", "measure", "measure_metrics",
           "measure_pair", "NO_PLUS_MINUS", "NOISE_FACTOR", "Plan", "plan", "Row", "run", "scene_notes",
           "write_files"]

# lightgap compare's metrics: the defaults and the light missing from what surfaces reflect (the lamp's
# own pixels left out; needs the emitter mask, which run() renders)
COMPARE_METRICS = metrics_mod.DEFAULT_METRICS + ("missing_reflected",)
# FLIP's ± would triple the cost of the most expensive metric; it is left out
NO_PLUS_MINUS = ("flip", "flip_ldr")
# a method's MSE within this many times the reference's own MSE is "within the reference's noise"
NOISE_FACTOR = 3.0
BLACK_REFERENCE = ("the reference is black (every pixel 0): nothing lit is in view; check the scene's "
                   "lights, camera and sizes (a zero or NaN radius, intensity or scale)")


# -- rows ---------------------------------------------------------------------------------

@dataclasses.dataclass
class Row:
    """One method measured against the reference."""
    method: str                       # the method's label
    side: str                         # "local" or "global"
    spp: int
    seconds: float
    values: dict                      # metric -> value (NaN where undefined)
    uncertainty: dict                 # metric -> ± (half the spread against the two halves)
    undefined: dict                   # metric -> why it has no value for this pair
    within_reference_noise: bool | None = None   # None without MSE among the metrics

    def as_dict(self) -> dict:
        """Flat and readable: the metrics beside method, side, spp and seconds."""
        out = {"method": self.method, "side": self.side, "spp": self.spp, "seconds": self.seconds,
               **self.values, "uncertainty": self.uncertainty}
        if self.within_reference_noise is not None:
            out["within_reference_noise"] = self.within_reference_noise
        if self.undefined:
            out["undefined"] = self.undefined
        return out


@dataclasses.dataclass
class Comparison:
    scene: SceneSpec
    reference: Render
    renders: dict          # method label -> Render
    rows: list             # one Row per method
    epsilon: float
    reference_noise: dict
    ambient_fit: dict | None
    files: list
    notes: list = dataclasses.field(default_factory=list)   # what was done to the scene (phongify)
    light_paths: dict | None = None    # with classes: the reference's class shares, each method's split

    def as_dict(self) -> dict:
        return {"scene": self.scene.as_dict(),
                "reference": {"method": self.reference.provenance.get("method_label", REFERENCE_METHOD),
                              "spp": self.reference.spp,
                              "seconds": self.reference.seconds, "noise": self.reference_noise},
                "relmse_epsilon": self.epsilon, "rows": [r.as_dict() for r in self.rows],
                "ambient_fit": self.ambient_fit, "notes": self.notes,
                **({"light_paths": self.light_paths} if self.light_paths is not None else {}),
                "provenance": self.reference.provenance, "files": [os.path.basename(f) for f in self.files]}


# -- the steps ----------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Plan:
    """A validated comparison: what to render and measure."""
    spec: SceneSpec
    methods: tuple
    metrics: tuple
    spp: int
    ref_spp: int
    seed: int
    epsilon: float
    ref_method: object = None          # the reference's method (None: path, volpath in a medium)
    classes: tuple | None = None       # light path classes to split the missing light by (None: no split)


def plan(scene, methods, spp, ref_spp, seed, metrics, epsilon, scene_params: dict, ref_method=None,
         classes=None) -> Plan:
    """Validate everything and refuse what cannot be rendered, before any render starts."""
    spec = SceneSpec.of(scene, **scene_params)
    methods = tuple(methods_mod.parse_list(methods))
    names = tuple(metrics_mod.parse_names(metrics))
    spp, ref_spp, seed = check_spp(spp), check_ref_spp(ref_spp), check_seed(seed)
    epsilon = metrics_mod.check_epsilon(epsilon, "relMSE epsilon")
    mi_scene = load_scene(spec)
    check_film(mi_scene, spec, max(spp, ref_spp // 2))
    ref_method = None if ref_method is None else methods_mod.parse(ref_method)
    classes = None if classes is None or classes is False else light_paths.parse(classes)
    checked = (ref_method or methods_mod.parse(REFERENCE_METHOD),) + methods
    for method in checked + ((light_paths.class_method(classes),) if classes else ()):
        methods_mod.check_scene(method, mi_scene, spec.label)
    return Plan(spec, methods, names, spp, ref_spp, seed, epsilon, ref_method, classes)


def scene_notes(spec: SceneSpec) -> list[str]:
    """What lightgap changed in the scene before rendering it: a user's XML made phong."""
    params = dict(spec.params)
    if not spec.xml or not parse_bool(params.get("phongify", False), "phongify"):
        return []
    converted = mitsuba_scenes.phongify(spec.xml)
    return [f"phongify: {line}" for line in converted.converted] + \
           [f"phongify: kept {line}" for line in converted.kept]


def measure_metrics(reference: np.ndarray, test: np.ndarray, names, epsilon: float, exposures=None,
                    emitters=None):
    """The named metrics of one image pair: (values, undefined, FLIP map or None).

    A metric the pair has no value for (FLIP or missing energy of a black reference) is
    :class:`metrics.Undefined` (a NaN with its reason, also given in ``undefined``); the other
    metrics are still reported. Bad images (sizes that differ, NaN pixels) are refused as a
    whole, before any metric. ``exposures`` fixes FLIP's exposures (those of the reference);
    ``emitters`` (HxW bool, :func:`analysis.emitter_mask`) is missing_reflected's first-hit mask."""
    options = {"epsilon": epsilon}
    if emitters is not None:
        options["emitters"] = emitters
    if exposures is not None:
        options["exposures"] = exposures
    values, drawn = metrics_mod.compute(reference, test, names, return_maps=True, **options)
    undefined = {name: value.reason for name, value in values.items() if isinstance(value, metrics_mod.Undefined)}
    flip_map = drawn.get("flip")
    return values, undefined, None if isinstance(flip_map, metrics_mod.Undefined) else flip_map


def measure_pair(reference: Reference, test: np.ndarray, names, epsilon: float, emitters=None):
    """Every metric of ``test`` against the reference: (values, ±, undefined, FLIP map or None)."""
    values, undefined, flip_map = measure_metrics(reference.image, test, names, epsilon, reference.exposures,
                                                  emitters)
    with_spread = [n for n in names if n not in NO_PLUS_MINUS and n not in undefined]
    extra = {} if emitters is None else {"emitters": emitters}
    spread = analysis.plus_minus(test, reference.half_a, reference.half_b, with_spread, epsilon, **extra)
    return values, spread, undefined, flip_map


def measure(p: Plan, store: Store, ref: Reference, noise: dict, say, emitters=None) -> tuple[dict, list, dict]:
    """Render each method and measure it: ({label: Render}, [Row], {label: FLIP map or None})."""
    renders, rows, flip_maps = {}, [], {}
    with metrics_mod.sharing():      # the reference's and its halves' sRGB and L*a*b*: once for all methods
        for method in p.methods:
            say(f"{method.label} at {p.spp} spp")
            result = store.render(p.spec, method, p.spp, p.seed)
            renders[method.label] = result
            values, spread, undefined, flip_maps[method.label] = measure_pair(ref, result.image, p.metrics,
                                                                              p.epsilon, emitters)
            within = None
            if "mse" in values and "mse" not in undefined:
                within = bool(values["mse"] <= NOISE_FACTOR * noise["mse"])
            rows.append(Row(method.label, method.side, result.spp, result.seconds, values, spread, undefined,
                            within))
    return renders, rows, flip_maps


def fit_local_ambient(p: Plan, store: Store, ref: Reference, emitters=None) -> tuple[dict, Render] | None:
    """The best ambient I_a for the first ``local`` method, from its ambient AOV:
    ({"method", "ambient", metric: value...}, the local render with that ambient), or None."""
    base = next((m for m in p.methods if m.name == "local"), None)
    if base is None:
        return None
    options = {k: v for k, v in base.options if k not in ("ambient", "aovs")}
    aov_method = methods_mod.parse({"name": "local", **options, "aovs": "ambient"})
    with_aov = store.render(p.spec, aov_method, p.spp, p.seed)
    aov = np.stack([with_aov.aovs[f"ambient.{c}"] for c in "RGB"], axis=2)
    fit = analysis.fit_ambient(ref.image, with_aov.image, aov)      # InputError: nothing to fit
    values, _, undefined, _ = measure_pair(ref, fit["image"], p.metrics, p.epsilon, emitters)
    summary = {"method": aov_method.label, "ambient": fit["ambient"], **values}
    if undefined:
        summary["undefined"] = undefined
    return summary, Render(fit["image"], {}, with_aov.seconds, p.spp, p.seed, with_aov.provenance)


def write_files(out, p: Plan, ref: Reference, renders: dict, flip_maps: dict, fitted: Render | None,
                write_error_maps: bool) -> list:
    """Images, error maps and the indirect-light image of a comparison, written into ``out``; inside
    :func:`metrics_mod.memo.remembering`, a file group whose inputs and bytes are those of last time is
    not drawn again (:func:`metrics_mod.memo.drawn`)."""
    drawn = metrics_mod.memo.drawn

    def image_files(stem, image):
        return drawn(out, f"image {stem}", (image,),
                     lambda: [write_exr(out / f"{stem}.exr", image), write_png(out / f"{stem}.png", image)])

    files = image_files("reference", ref.image)
    for method in p.methods:
        image = renders[method.label].image
        files += image_files(method.slug, image)
        if write_error_maps:
            flip = flip_maps[method.label]
            files += drawn(out, f"maps {method.slug}", (ref.image, image, p.epsilon, flip),
                           lambda: maps.write_maps(out, ref.image, image, method.slug, p.epsilon, flip=flip))
    local_methods = [m for m in p.methods if m.side == "local"]
    if local_methods:
        local = renders[local_methods[0].label].image
        files += drawn(out, "indirect", (ref.image, local), lambda: maps.write_indirect(out, ref.image, local))
    if fitted is not None:
        files += drawn(out, "local_fitted_ambient", (fitted.image,),
                       lambda: [write_png(out / "local_fitted_ambient.png", fitted.image)])
    return [str(f) for f in files]


def run(scene, methods=("local", "path"), spp: int = 16, ref_spp: int = 256, seed: int = 0,
        resolution=None, metrics=COMPARE_METRICS, store: Store | None = None,
        out_dir=None, epsilon: float = metrics_mod.RELMSE_EPSILON, progress=None,
        write_error_maps: bool = True, fit_ambient: bool = True, ref_method=None, classes=None,
        given_reference: Reference | None = None, **scene_params) -> Comparison:
    """Compare ``methods`` against the reference on ``scene``; see the module doc. ``ref_method``
    renders the reference with another method (e.g. bdpt where path misses a caustic); ``classes``
    (True or ``"default"`` for the six default classes, or expressions as ``lightpaths:classes=``
    takes them) splits each method's missing light by light path class
    (:mod:`compare.studies.light_paths`). ``given_reference``: a reference already rendered for this
    scene (e.g. converged by :func:`compare.engine.reference.converge_reference`), used as it is."""
    if resolution is not None:
        scene_params["resolution"] = resolution
    p = plan(scene, methods, spp, ref_spp, seed, metrics, epsilon, scene_params, ref_method, classes)
    out = check_output_dir(out_dir) if out_dir is not None else None
    store = store or Store()
    say = progress or (lambda message: None)
    notes = scene_notes(p.spec)
    with metrics_mod.memo.remembering(store.metrics_root):      # a metric measured before is read back
        return _compare(p, store, out, say, notes, write_error_maps, fit_ambient, given_reference)


def _compare(p: Plan, store: Store, out, say, notes: list, write_error_maps: bool, fit_ambient: bool,
             given_reference=None) -> Comparison:
    """:func:`run`'s renders, metrics and files, once the plan is made (against ``given_reference`` if there is one)."""
    ref_label = p.ref_method.label if p.ref_method else reference_method(p.spec)
    say(f"reference: {ref_label} at {given_reference.render.spp if given_reference else p.ref_spp} spp (two halves)")
    ref = given_reference or reference(store, p.spec, p.ref_spp, p.seed, p.ref_method)
    noise = analysis.reference_noise(ref.half_a, ref.half_b)
    emitters = None
    if "missing_reflected" in p.metrics:
        say("which pixels see an emitter first: depth:1")
        emitters = analysis.emitter_mask(store, p.spec, p.seed)
    renders, rows, flip_maps = measure(p, store, ref, noise, say, emitters)
    if not ref.image.any():
        notes.append(BLACK_REFERENCE)
    ambient, fitted = None, None
    if fit_ambient and any(m.name == "local" for m in p.methods):
        say("ambient fit: local with the ambient AOV")
        try:
            ambient, fitted = fit_local_ambient(p, store, ref, emitters)
            renders["local+fitted ambient"] = fitted
        except InputError as exc:
            notes.append(f"no ambient fit: {exc}")

    files = []
    if out is not None:
        say(f"writing images and maps to {out}/")
        files = write_files(out, p, ref, renders, flip_maps, fitted, write_error_maps)
    split = None
    if p.classes:
        say(f"light path classes: lightpaths at {p.ref_spp} spp (two halves)")
        split = light_paths.study(store, p, ref, renders)
    comparison = Comparison(p.spec, ref.render, renders, rows, p.epsilon, noise, ambient, files, notes, split)
    if out is not None:
        path = out / "metrics.json"
        with atomic.open_text(path) as f:
            json.dump(json_safe(comparison.as_dict()), f, indent=1)
        comparison.files.append(str(path))
    return comparison
