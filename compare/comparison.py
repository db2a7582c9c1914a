"""One scene, several methods, one reference: renders, metric rows and files.

``run(scene, methods, ...)`` renders the reference (Mitsuba's ``path`` at
``ref_spp``, through the store so it is rendered once and reused), renders each
method, and computes the metrics of each against the reference. With
``out_dir`` it writes ``reference.exr``/``.png``, one EXR and PNG per method and
``metrics.json`` there.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path

from local_shading.errors import InputError

from . import metrics as metrics_mod
from . import methods as methods_mod
from .images import write_exr, write_png
from .render import Render, SceneSpec, check_seed, check_spp
from .store import Store

REFERENCE_METHOD = "path"
REFERENCE_SEED_OFFSET = 1_000_003   # the reference never shares random numbers with a test render


@dataclasses.dataclass
class Comparison:
    scene: SceneSpec
    reference: Render
    renders: dict          # method label -> Render
    rows: list             # one dict per method: method, side, spp, seconds, metrics...
    epsilon: float
    files: list

    def as_dict(self) -> dict:
        return {"scene": self.scene.as_dict(), "reference": {
                    "method": self.reference.provenance["method_label"], "spp": self.reference.spp,
                    "seed": self.reference.seed, "seconds": self.reference.seconds},
                "relmse_epsilon": self.epsilon, "rows": self.rows,
                "provenance": self.reference.provenance}


def check_output_dir(out_dir) -> Path:
    """Create ``out_dir`` if needed and prove it writable, before any render starts."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None
    return out


def run(scene, methods=("direct",), spp: int = 16, ref_spp: int = 256, seed: int = 0,
        resolution=None, metrics=metrics_mod.DEFAULT_METRICS, store: Store | None = None,
        out_dir=None, epsilon: float = metrics_mod.RELMSE_EPSILON, progress=None,
        **scene_params) -> Comparison:
    """Compare ``methods`` against the path-traced reference on ``scene``; see the module doc."""
    if resolution is not None:
        scene_params["resolution"] = resolution
    spec = SceneSpec.of(scene, **scene_params)
    methods = methods_mod.parse_list(methods)
    names = metrics_mod.parse_names(metrics)
    spp, ref_spp, seed = check_spp(spp), check_spp(ref_spp), check_seed(seed)
    if not epsilon > 0:
        raise InputError(f"relMSE epsilon must be positive, got {epsilon}")
    out = check_output_dir(out_dir) if out_dir is not None else None
    store = store or Store()
    say = progress or (lambda message: None)

    say(f"reference: {REFERENCE_METHOD} at {ref_spp} spp")
    reference = store.render(spec, REFERENCE_METHOD, ref_spp, seed + REFERENCE_SEED_OFFSET)
    renders, rows = {}, []
    for method in methods:
        say(f"{method.label} at {spp} spp")
        result = store.render(spec, method, spp, seed)
        renders[method.label] = result
        values = metrics_mod.compute(reference.image, result.image, names, epsilon=epsilon)
        rows.append({"method": method.label, "side": method.side, "spp": result.spp,
                     "seconds": result.seconds, **values})

    files = []
    if out is not None:
        files += [write_exr(out / "reference.exr", reference.image),
                  write_png(out / "reference.png", reference.image)]
        for method in methods:
            image = renders[method.label].image
            files += [write_exr(out / f"{method.slug}.exr", image), write_png(out / f"{method.slug}.png", image)]
    comparison = Comparison(spec, reference, renders, rows, epsilon, [str(f) for f in files])
    if out is not None:
        path = out / "metrics.json"
        tmp = path.with_name(".metrics.json.tmp")
        tmp.write_text(json.dumps(comparison.as_dict(), indent=1, default=_json_default))
        os.replace(tmp, path)
        comparison.files.append(str(path))
    return comparison


def _json_default(value):
    if isinstance(value, float):
        return str(value)
    return str(value)
