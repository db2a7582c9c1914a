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
a PNG drawn by :mod:`compare.image.plots` with a colour bar labelled with its units.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine.util import check_output_file
from ..image.io import as_image, write_exr, write_png
from ..image.plots import map_png, signed_png

__all__ = ["absolute_error", "check_diff_maps", "COLOUR_MAPS", "error_maps", "flip_map", "indirect_light",
           "LABELS", "MAP_KINDS", "map_paths", "relative_error", "signed_error", "TOP_PERCENTILE",
           "write_diff_maps", "write_indirect", "write_maps"]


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


def _safe_flip(reference, test):
    try:
        return flip_map(reference, test)
    except InputError:
        return None        # a black reference has no FLIP map; the metric table says why


MAP_KINDS = ("signed", "abs", "rel", "flip")
LABELS = {"signed": "Y(test) − Y(reference)", "abs": "|t − r| (radiance)", "flip": "FLIP error"}
COLOUR_MAPS = {"abs": "viridis", "rel": "viridis", "flip": "magma"}
TOP_PERCENTILE = 99.5      # the colour range of abs and rel: robust to a few emitter-edge pixels


def error_maps(reference, test, epsilon: float = metrics_mod.RELMSE_EPSILON, flip=None) -> dict:
    """{kind: HxW map} of one pair for each of :data:`MAP_KINDS`; FLIP is left out when
    the pair has none (a black reference). ``flip``: the FLIP map if the caller has it."""
    if flip is None:
        flip = _safe_flip(reference, test)
    out = {"signed": signed_error(reference, test), "abs": absolute_error(reference, test),
           "rel": relative_error(reference, test, epsilon), "flip": flip}
    return {kind: values for kind, values in out.items() if values is not None}


def map_paths(out_dir, stem: str, kinds=MAP_KINDS, signed_path=None) -> dict:
    """{kind: (EXR path, PNG path)}: ``STEM.KIND.exr/.png`` in ``out_dir``; the signed PNG
    at ``signed_path`` instead when given (``lightgap diff --map err.png``)."""
    out = Path(out_dir)
    paths = {kind: (out / f"{stem}.{kind}.exr", out / f"{stem}.{kind}.png") for kind in kinds}
    if signed_path is not None and "signed" in paths:
        paths["signed"] = (paths["signed"][0], Path(signed_path))
    return paths


def write_maps(out_dir, reference, test, stem: str, epsilon: float = metrics_mod.RELMSE_EPSILON,
               flip=None, signed_path=None) -> list[Path]:
    """Signed, absolute, relative and FLIP maps of one pair, each as EXR (values) and PNG (picture).

    ``flip``: the FLIP map if the caller already has it (FLIP is the costly one);
    ``signed_path``: where the signed PNG goes, if not beside the others."""
    values = error_maps(reference, test, epsilon, flip)
    files = []
    for kind, (exr, png) in map_paths(out_dir, stem, list(values), signed_path).items():
        channels = np.repeat(values[kind][:, :, None], 3, axis=2)
        if kind == "signed":
            files += [write_exr(exr, channels, allow_negative=True),
                      signed_png(png, values[kind], f"{stem}: signed error (blue: too dark)")]
            continue
        label = LABELS.get(kind, f"|t − r| / (r + {epsilon:g})")
        vmax = 1.0                        # FLIP's own range
        if kind != "flip":
            vmax = float(np.percentile(values[kind], TOP_PERCENTILE)) or 1e-6
        files += [write_exr(exr, channels),
                  map_png(png, values[kind], f"{stem}: {label}", label, COLOUR_MAPS[kind], 0.0, vmax)]
    return files


def check_diff_maps(target) -> Path:
    """Prove every file of ``lightgap diff --map TARGET.png`` writable, before any is written."""
    target = check_output_file(target, "--map", (".png",))
    for exr, png in map_paths(target.parent, target.stem, signed_path=target).values():
        check_output_file(exr, "an error map")
        check_output_file(png, "an error map")
    return target


def write_diff_maps(target, reference, test, epsilon: float = metrics_mod.RELMSE_EPSILON) -> list[Path]:
    """The maps of ``lightgap diff --map TARGET.png``: the signed map at ``target``, the others
    beside it (``TARGET.abs.png``, ...). Every file name is checked before any is written."""
    target = check_diff_maps(target)
    return write_maps(target.parent, reference, test, target.stem, epsilon, signed_path=target)


def write_indirect(out_dir, global_image, direct_image, stem: str = "indirect") -> list[Path]:
    """The indirect-light image (global − direct) as EXR and as an sRGB PNG preview."""
    out = Path(out_dir)
    image = indirect_light(global_image, direct_image)
    return [write_exr(out / f"{stem}.exr", as_image(image)), write_png(out / f"{stem}.png", image)]
