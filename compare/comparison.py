"""One scene, several methods, one reference: renders, metric rows, maps and files.

``run(scene, methods, ...)`` renders the reference — Mitsuba's ``path`` at ``ref_spp``,
as the mean of two independent halves so that its own noise is known — through the
store (rendered once, reused), renders each method, and computes every metric of each
against the reference, with a ± (half the spread against the two halves; not for FLIP,
whose cost it would triple) and a flag
when the difference is within the reference's own noise. With ``out_dir`` it writes
there: ``reference.exr/.png``, per method ``SLUG.exr/.png`` and error maps
(``SLUG.signed/.abs/.rel/.flip.png`` + EXR), ``indirect.exr/.png`` (reference − the
first local method: the light local illumination misses) and ``metrics.json``.
When a ``local`` method is compared, the ambient radiance that best fakes the missing
light is fitted (:func:`compare.analysis.fit_ambient`) and reported with the error left.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from local_shading.errors import InputError

from . import analysis, atomic, maps
from . import metrics as metrics_mod
from . import methods as methods_mod
from .images import write_exr, write_png
from .render import Render, SceneSpec, check_film, check_seed, check_spp, load_scene
from .store import Store
from .util import check_output_dir, json_safe

REFERENCE_METHOD = "path"
REFERENCE_SEED_OFFSET = 1_000_003   # the reference never shares random numbers with a test render
# FLIP's ± would triple the cost of the most expensive metric; it is left out
NO_PLUS_MINUS = ("flip", "flip_ldr")


@dataclasses.dataclass
class Comparison:
    scene: SceneSpec
    reference: Render
    renders: dict          # method label -> Render
    rows: list             # one dict per method: method, side, spp, seconds, metrics, "±", ...
    epsilon: float
    reference_noise: dict
    ambient_fit: dict | None
    files: list

    def as_dict(self) -> dict:
        return {"scene": self.scene.as_dict(),
                "reference": {"method": REFERENCE_METHOD, "spp": self.reference.spp,
                              "seconds": self.reference.seconds, "noise": self.reference_noise},
                "relmse_epsilon": self.epsilon, "rows": self.rows, "ambient_fit": self.ambient_fit,
                "provenance": self.reference.provenance, "files": [os.path.basename(f) for f in self.files]}


def reference(store: Store, spec: SceneSpec, ref_spp: int, seed: int):
    """The reference as the mean of two independent half-spp path renders: (Render, half_a, half_b)."""
    half = max(1, ref_spp // 2)
    a = store.render(spec, REFERENCE_METHOD, half, seed + REFERENCE_SEED_OFFSET)
    b = store.render(spec, REFERENCE_METHOD, half, seed + 2 * REFERENCE_SEED_OFFSET)
    image = ((a.image.astype(np.float64) + b.image) / 2.0).astype(np.float32)
    provenance = {**a.provenance, "spp": 2 * half, "seeds": [a.seed, b.seed]}
    return Render(image, {}, a.seconds + b.seconds, 2 * half, a.seed, provenance), a.image, b.image


def run(scene, methods=("local", "path"), spp: int = 16, ref_spp: int = 256, seed: int = 0,
        resolution=None, metrics=metrics_mod.DEFAULT_METRICS, store: Store | None = None,
        out_dir=None, epsilon: float = metrics_mod.RELMSE_EPSILON, progress=None,
        write_error_maps: bool = True, fit_ambient: bool = True, **scene_params) -> Comparison:
    """Compare ``methods`` against the path-traced reference on ``scene``; see the module doc."""
    if resolution is not None:
        scene_params["resolution"] = resolution
    spec = SceneSpec.of(scene, **scene_params)
    methods = methods_mod.parse_list(methods)
    if not methods:
        raise InputError("no method to compare")
    names = metrics_mod.parse_names(metrics)
    spp, ref_spp, seed = check_spp(spp), check_spp(ref_spp), check_seed(seed)
    if not epsilon > 0:
        raise InputError(f"relMSE epsilon must be positive, got {epsilon}")
    out = check_output_dir(out_dir) if out_dir is not None else None
    store = store or Store()
    say = progress or (lambda message: None)

    # a bad scene or sample count fails before any progress is printed
    check_film(load_scene(spec), spec, max(spp, ref_spp // 2))
    say(f"reference: {REFERENCE_METHOD} at {ref_spp} spp (two halves)")
    ref, half_a, half_b = reference(store, spec, ref_spp, seed)
    noise = analysis.reference_noise(half_a, half_b)
    renders, rows, flip_maps = {}, [], {}
    for method in methods:
        say(f"{method.label} at {spp} spp")
        result = store.render(spec, method, spp, seed)
        renders[method.label] = result
        drawn = {}
        values = metrics_mod.compute(ref.image, result.image, names, epsilon=epsilon, flip_map_out=drawn)
        flip_maps[method.label] = drawn.get("flip")
        row = {"method": method.label, "side": method.side, "spp": result.spp,
               "seconds": result.seconds, **values,
               "±": analysis.plus_minus(result.image, half_a, half_b, [n for n in names if n not in NO_PLUS_MINUS],
                                        epsilon)}
        if "mse" in values:
            row["within_reference_noise"] = bool(values["mse"] <= 3.0 * noise["mse"])
        rows.append(row)

    local_methods = [m for m in methods if m.side == "local"]
    ambient = None
    if fit_ambient and any(m.name == "local" for m in methods):
        say("ambient fit: local with the ambient AOV")
        base = next(m for m in methods if m.name == "local")
        options = {k: v for k, v in base.options if k != "ambient"}
        aov_method = methods_mod.parse({"name": "local", **options, "aovs": "ambient"})
        with_aov = store.render(spec, aov_method, spp, seed)
        aov = np.stack([with_aov.aovs[f"ambient.{c}"] for c in "RGB"], axis=2)
        fit = analysis.fit_ambient(ref.image, with_aov.image, aov)
        ambient = {"method": aov_method.label, "ambient": fit["ambient"],
                   **metrics_mod.compute(ref.image, fit["image"], names, epsilon=epsilon)}
        renders["local+fitted ambient"] = Render(fit["image"], {}, with_aov.seconds, spp, seed,
                                                 with_aov.provenance)

    files = []
    if out is not None:
        say(f"writing images and maps to {out}/")
        files += [write_exr(out / "reference.exr", ref.image), write_png(out / "reference.png", ref.image)]
        for method in methods:
            image = renders[method.label].image
            files += [write_exr(out / f"{method.slug}.exr", image), write_png(out / f"{method.slug}.png", image)]
            if write_error_maps:
                files += maps.write_maps(out, ref.image, image, method.slug, epsilon, flip=flip_maps[method.label])
        if local_methods:
            files += maps.write_indirect(out, ref.image, renders[local_methods[0].label].image)
        if ambient is not None:
            files += [write_png(out / "local_fitted_ambient.png", renders["local+fitted ambient"].image)]
    comparison = Comparison(spec, ref, renders, rows, epsilon, noise, ambient, [str(f) for f in files])
    if out is not None:
        path = out / "metrics.json"
        with atomic.open_text(path) as f:
            json.dump(json_safe(comparison.as_dict()), f, indent=1)
        comparison.files.append(str(path))
    return comparison
