r"""The fog colour that best fakes a participating medium, and what it cannot fake.

``local`` attenuates by Beer–Lambert and, with ``fog=exp``, adds OpenGL's fog term
(1 − f) C_fog with f = e^{−τ} the camera ray's transmittance: one constant colour for all the
light the medium scatters towards the camera. :func:`fit_fog_colour` finds the C_fog that makes
``local`` closest to ``volpath`` (least squares, closed form, per channel, like
:func:`compare.studies.analysis.fit_ambient` for I_a):

    A = L(C_fog = 1) − L(C_fog = 0) = 1 − f      (two local renders, the same seed)
    C_fog = ⟨A, R − L_0⟩ / ⟨A, A⟩,  clipped at 0

and reports what remains: the in-scattered light local misses (R − L_0, clipped at 0) before and
after the fit. What a constant cannot fake: the lit cone of a spotlight and its shadow in the haze,
the glow around a lamp — light that depends on where the light is, not only on the distance.

Examples
--------
>>> import numpy as np
>>> from compare.studies import fog_fit
>>> clear = np.full((4, 4, 3), 0.2, dtype=np.float32)           # local, fog colour 0
>>> haze = np.full((4, 4, 3), 0.5, dtype=np.float32)            # 1 - f: half the light is haze
>>> fog_fit.fit_fog_colour(clear + 0.5 * 0.1, clear, clear + haze)["fog_colour"]
[0.1..., 0.1..., 0.1...]

``fog_fit.run("fog", resolution=48, spp=4, ref_spp=256)`` renders local twice and volpath.
"""

from __future__ import annotations

import numpy as np

from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine.render import SceneSpec, render

__all__ = ["fit_fog_colour", "in_scattered", "REFERENCE", "run"]

REFERENCE = "volpath"


def fit_fog_colour(reference, local_clear, local_unit) -> dict:
    """Least-squares fog colour, per channel.

    Parameters
    ----------
    reference : HxWx3, the volpath render R.
    local_clear : HxWx3, ``local:fog=exp`` with fog_colour 0 (L_0).
    local_unit : HxWx3, ``local:fog=exp,fog_colour=1`` with the same seed (L_0 + A).

    Returns
    -------
    dict ``{"fog_colour": [r, g, b], "image": L_0 + C_fog A, "weight": A}``.
    """
    r, l0, _ = metrics_mod.check_pair(reference, local_clear)
    _, l1, _ = metrics_mod.check_pair(reference, local_unit)
    a = l1.astype(np.float64) - l0
    denominator = np.sum(a * a, axis=(0, 1))
    if np.any(denominator <= 0):
        raise InputError("fog fit: the fog term is zero everywhere (is there a medium in the scene?)")
    colour = np.maximum(np.sum(a * (r.astype(np.float64) - l0), axis=(0, 1)) / denominator, 0.0)
    return {"fog_colour": colour.tolist(), "image": (l0 + colour * a).astype(np.float32), "weight": a}


def in_scattered(reference, local_image) -> np.ndarray:
    """The light the local model misses: R − L, clipped at 0 (HxWx3)."""
    r, t, _ = metrics_mod.check_pair(reference, local_image)
    return np.maximum(r.astype(np.float64) - t, 0.0).astype(np.float32)


def run(scene="fog", resolution=48, spp: int = 4, ref_spp: int = 256, seed: int = 0, store=None,
        **scene_params) -> dict:
    """Render ``scene`` with local (attenuation only), local + fog term and volpath; fit C_fog.

    Returns
    -------
    dict with ``fog_colour``, images ``reference``, ``local``, ``local_fog`` (fitted), maps
    ``missing`` (in-scattered light local lacks) and ``missing_after_fit``, and numbers
    ``missing_energy``/``missing_energy_after_fit`` (fraction of the reference's luminance) and
    ``relmse``/``relmse_after_fit``.
    """
    spec = SceneSpec.of(scene, resolution=resolution, **scene_params)
    draw = store.render if store is not None else render
    reference = draw(spec, REFERENCE, ref_spp, seed + 1).image
    clear = draw(spec, "local:fog=exp", spp, seed).image
    unit = draw(spec, "local:fog=exp,fog_colour=1", spp, seed).image
    fit = fit_fog_colour(reference, clear, unit)
    missing, left = in_scattered(reference, clear), in_scattered(reference, fit["image"])
    total = float(metrics_mod.luminance(reference).sum())
    return {
        "scene": spec.label, "fog_colour": fit["fog_colour"],
        "reference": reference, "local": clear, "local_fog": fit["image"],
        "missing": missing, "missing_after_fit": left,
        "missing_energy": float(metrics_mod.luminance(missing).sum()) / total,
        "missing_energy_after_fit": float(metrics_mod.luminance(left).sum()) / total,
        "relmse": metrics_mod.compute(reference, clear, ["relmse"])["relmse"],
        "relmse_after_fit": metrics_mod.compute(reference, fit["image"], ["relmse"])["relmse"],
    }
