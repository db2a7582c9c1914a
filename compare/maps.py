"""Error and indirect-light maps: what differs, where, and by how much — as pictures.

- :func:`signed_error`: test − reference per pixel (luminance), red where the test is
  too bright, blue where it is too dark: local illumination is blue wherever it
  misses indirect light.
- :func:`absolute_error`, :func:`relative_error`: |t − r| and |t − r| / (r + ε) in a
  perceptually ordered false colour (viridis) with a colour bar.
- :func:`flip_map`: FLIP's per-pixel error (magma, like FLIP's own tool).
- :func:`indirect_light`: global − direct, the light that local illumination misses,
  clipped at 0 (Monte Carlo noise can make single pixels negative).

Each ``*_png`` writer renders the map with matplotlib and a colour bar labelled with
its units; :func:`write_maps` writes the whole set for one pair.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import atomic
from . import metrics as metrics_mod
from .images import as_image, write_exr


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


def _save_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure as PNG, atomically, and release it."""
    import matplotlib.pyplot as plt
    try:
        with atomic.target(path) as tmp:
            fig.savefig(tmp, dpi=100, bbox_inches="tight", format="png")
    finally:
        plt.close(fig)
    return Path(path)


def map_png(path, values: np.ndarray, title: str, label: str, cmap: str = "viridis",
            vmin=None, vmax=None) -> Path:
    """A false-colour PNG of an HxW map with a colour bar labelled ``label``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    h, w = values.shape
    fig, ax = plt.subplots(figsize=(max(3.0, 4.0 * w / max(h, w)) + 1.0, max(3.0, 4.0 * h / max(h, w))))
    im = ax.imshow(values, cmap=cmap, vmin=vmin, vmax=vmax, interpolation="nearest")
    ax.set_title(title, fontsize=10)
    ax.axis("off")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04).set_label(label)
    return _save_figure(fig, Path(path))


def signed_png(path, values: np.ndarray, title: str) -> Path:
    """Signed map: blue = too dark, red = too bright, symmetric about 0."""
    limit = float(np.percentile(np.abs(values), 98.0)) or 1e-6   # robust to a few emitter-edge pixels
    return map_png(path, values, title, "Y(test) − Y(reference)", "RdBu_r", -limit, limit)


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
    from local_shading.errors import InputError
    try:
        return flip_map(reference, test)
    except InputError:
        return None        # a black reference has no FLIP map; the metric table says why


def write_indirect(out_dir, global_image, direct_image, stem: str = "indirect") -> list[Path]:
    """The indirect-light image (global − direct) as EXR and as an sRGB PNG preview."""
    from .images import write_png
    out = Path(out_dir)
    image = indirect_light(global_image, direct_image)
    return [write_exr(out / f"{stem}.exr", as_image(image)), write_png(out / f"{stem}.png", image)]
