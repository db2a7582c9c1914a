"""Error and indirect-light maps: what differs, where, and by how much — as pictures.

- :func:`signed_error`: test − reference per pixel (luminance), red where the test is
  too bright, blue where it is too dark: local illumination is blue wherever it
  misses indirect light.
- :func:`absolute_error`, :func:`relative_error`: |t − r| and |t − r| / (r + ε) in a
  perceptually ordered false colour (viridis) with a colour bar.
- :func:`flip_map`: FLIP's per-pixel error (magma, like FLIP's own tool).
- :func:`indirect_light`: global − direct, the light that local illumination misses,
  clipped at 0 (Monte Carlo noise can make single pixels negative).

:func:`write_maps` writes the whole set for one pair, each map as EXR (values) and as
a PNG drawn by :mod:`compare.plots` with a colour bar labelled with its units.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from local_shading.errors import InputError

from . import metrics as metrics_mod
from .images import as_image, write_exr, write_png
from .plots import map_png, signed_png


def signed_error(reference, test) -> np.ndarray:
    """Y(test) − Y(reference), HxW; positive where the test is brighter."""
    r, t, _ = metrics_mod.check_pair(reference, test)
    return (metrics_mod.luminance(t) - metrics_mod.luminance(r)).astype(np.float32)


def absolute_error(reference, test) -> np.ndarray:
    """Mean over channels of |t − r|, HxW, radiance."""
    r, t, _ = metrics_mod.check_pair(reference, test)
    return np.abs(t.astype(np.float64) - r).mean(axis=2).astype(np.float32)


def relative_error(reference, test, epsilon: float = metrics_mod.RELMSE_EPSILON) -> np.ndarray:
    """Mean over channels of |t − r| / (r + ε), HxW, unitless."""
    r, t, _ = metrics_mod.check_pair(reference, test)
    return (np.abs(t.astype(np.float64) - r) / (r + epsilon)).mean(axis=2).astype(np.float32)


def flip_map(reference, test) -> np.ndarray:
    """FLIP's per-pixel error in [0, 1] (HDR), HxW."""
    return metrics_mod.flip_map(reference, test, "HDR")


def indirect_light(global_image, direct_image) -> np.ndarray:
    """Indirect light = global − direct, per channel, clipped at 0 (HxWx3 linear RGB)."""
    g, d, _ = metrics_mod.check_pair(global_image, direct_image)
    return np.ascontiguousarray(np.maximum(g - d, 0.0), dtype=np.float32)


def write_maps(out_dir, reference, test, stem: str, epsilon: float = metrics_mod.RELMSE_EPSILON,
               flip=None) -> list[Path]:
    """Signed, absolute, relative and FLIP maps of one pair, each as EXR (values) and PNG (picture).

    ``flip``: the FLIP map if the caller already has it (FLIP is the costly one)."""
    out = Path(out_dir)
    files = []
    signed = signed_error(reference, test)
    files += [write_exr(out / f"{stem}.signed.exr", np.repeat(signed[:, :, None], 3, axis=2), allow_negative=True),
              signed_png(out / f"{stem}.signed.png", signed, f"{stem}: signed error (blue: too dark)")]
    for name, values, label, cmap in (
            ("abs", absolute_error(reference, test), "|t − r| (radiance)", "viridis"),
            ("rel", relative_error(reference, test, epsilon), f"|t − r| / (r + {epsilon:g})", "viridis"),
            ("flip", flip if flip is not None else _safe_flip(reference, test), "FLIP error", "magma")):
        if values is None:
            continue
        vmax = 1.0 if name == "flip" else float(np.percentile(values, 99.5)) or 1e-6
        files += [write_exr(out / f"{stem}.{name}.exr", np.repeat(values[:, :, None], 3, axis=2)),
                  map_png(out / f"{stem}.{name}.png", values, f"{stem}: {label}", label, cmap, 0.0, vmax)]
    return files


def _safe_flip(reference, test):
    try:
        return flip_map(reference, test)
    except InputError:
        return None        # a black reference has no FLIP map; the metric table says why


def write_indirect(out_dir, global_image, direct_image, stem: str = "indirect") -> list[Path]:
    """The indirect-light image (global − direct) as EXR and as an sRGB PNG preview."""
    out = Path(out_dir)
    image = indirect_light(global_image, direct_image)
    return [write_exr(out / f"{stem}.exr", as_image(image)), write_png(out / f"{stem}.png", image)]
