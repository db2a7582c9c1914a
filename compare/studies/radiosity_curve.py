"""Radiosity against the path tracer as the patches get smaller: the data of a report's curve.

``patch_curve("cornell-box")`` renders ``radiosity`` at several patch counts, flat and Gouraud,
and measures each against the same path-traced reference ``compare`` uses (cached in the store),
so that a page can plot error against patch count and say where the remaining gap lies
(discretisation: blocks when flat, smudges when Gouraud; Monte Carlo noise of F).
"""

from __future__ import annotations

from .. import metrics
from ..engine.reference import REFERENCE_METHOD, reference
from ..engine.render import SceneSpec
from ..engine.store import Store

__all__ = ["patch_curve"]


def patch_curve(scene="cornell-box", patches=(250, 500, 1000, 2000, 4000), displays=("flat", "gouraud"),
                rays: int = 4, spp: int = 16, ref_spp: int = 256, seed: int = 0,
                metric_names=("relmse", "flip", "missing_energy"), store: Store | None = None,
                **scene_params) -> dict:
    """Error of radiosity against path for each patch count and display.

    Parameters
    ----------
    scene : str or SceneSpec
        A teaching scene name (its parameters in ``scene_params``, e.g. ``resolution=64``).
    patches : sequence of int
        Patch counts asked for (the solve's own count is in each row's ``patches``).
    displays : sequence of {"flat", "gouraud"}
    rays, spp, ref_spp, seed : int
        Form-factor rays per patch; samples per pixel of radiosity and of the reference; seed.
    metric_names : sequence of str
        Names from :mod:`compare.metrics`.
    store : Store, optional
        Where renders are cached (default: the user's cache).

    Returns
    -------
    dict
        ``{"scene", "reference": {"method", "spp"}, "rows": [{"patches_asked", "patches", "display",
        "seconds", "iterations", "residual", <metric>: value, ...}]}``, rows in the order asked.

    Examples
    --------
    >>> curve = patch_curve("cornell-box", patches=(100, 1000), displays=("gouraud",), rays=64, spp=1,
    ...                     ref_spp=64, resolution=16)
    >>> first, second = curve["rows"]          # each mesh refined by radiosity's default adaptive passes
    >>> first["patches"] < second["patches"] and first["display"] == "gouraud"
    True

    (That the error falls as the patches grow needs a reference quieter than this 64-spp one:
    ``tests/test_radiosity.py::test_patch_curve_for_the_report`` checks it against 2048 spp.)
    """
    store = store if store is not None else Store()
    spec = SceneSpec.of(scene, **scene_params)
    ref = reference(store, spec, ref_spp, seed)
    rows = []
    for count in patches:
        for display in displays:
            result = store.render(spec, f"radiosity:patches={int(count)},rays={int(rays)},display={display}",
                                  spp, seed)
            info = result.provenance.get("integrator", {})
            rows.append({"patches_asked": int(count), "patches": info.get("patches"), "display": display,
                         "seconds": result.seconds, "iterations": info.get("iterations"),
                         "residual": info.get("residual"),
                         # FLIP at the reference's exposures, as the comparison pages measure it
                         **metrics.compute(ref.image, result.image, list(metric_names),
                                           **({"exposures": ref.exposures} if "flip" in metric_names
                                              else {}))})
    return {"scene": spec.label, "reference": {"method": REFERENCE_METHOD, "spp": ref.render.spp},
            "rows": rows}
