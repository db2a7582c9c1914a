r"""The camera response: exposure, a tone curve and the sRGB encoding — what is *shown*.

A render is radiance (linear, unbounded, stored as EXR and never changed here).
A picture of it needs a camera response, three steps applied in this order:

1. **exposure** in stops (EV): :math:`x = 2^{EV} L`;
2. a **tone curve** :math:`T` mapping [0, ∞) into [0, 1], per channel:

   ``clip``      :math:`T(x) = \min(x, 1)`: everything above 1 is white (the default);
   ``reinhard``  :math:`T(x) = x / (1 + x)` (Reinhard et al. 2002, the simple global operator);
   ``aces``      Narkowicz's fit of the ACES reference rendering transform,
                 :math:`T(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clipped;
   ``filmic``    Hable's "Uncharted 2" curve :math:`F(x) = ((x(Ax+CB)+DE)/(x(Ax+B)+DF)) − E/F`,
                 normalized by its white point W = 11.2: :math:`T(x) = F(2x) / F(W)`;

3. the **sRGB encoding** (IEC 61966-2-1), colour-science's ``cctf_encoding`` step for step (:func:`.pixels.srgb_encode`).

Every PNG lightgap writes goes through :func:`encode` with the process's
:func:`current` display (set from ``--exposure``/``--tonemap`` by :func:`configure`);
the metrics that need display values (SSIM, FLIP-LDR, ΔE2000) keep the fixed
``clip`` at 0 EV so that numbers do not depend on how a user chose to look.

For the report: :func:`photographs` (the same radiance, three photographs),
:func:`compare.metrics.flip_after_display` (the perceived gap after each tone curve vs HDR-FLIP) and
:func:`auto_exposure` (an exposure that shows a bright scene instead of clipping it).

References
----------
E. Reinhard, M. Stark, P. Shirley, J. Ferwerda, "Photographic tone reproduction for
digital images", SIGGRAPH 2002. K. Narkowicz, "ACES filmic tone mapping curve", 2016.
J. Hable, "Filmic tonemapping operators", GDC 2010.

Examples
--------
>>> import numpy as np
>>> from compare.image import display
>>> bright = np.full((2, 2, 3), 4.0, dtype=np.float32)       # radiance 4: white when clipped
>>> display.auto_exposure(bright)                            # log2(0.9 / 4) = -2.15, down to 1/3 stop
-2.333...
>>> float(display.encode(bright, display.Display(-2.0, "reinhard"))[0, 0, 0])   # 1 -> 1/2 -> sRGB
0.735...
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from local_shading.errors import InputError

from .pixels import luminance, srgb_encode
from .plots import save_figure as _save_figure

__all__ = ["add_display_arguments", "auto_exposure", "check", "configure", "current", "CURVES", "Display",
           "encode", "MAX_EXPOSURE", "photographs", "photographs_png", "set_current", "tone", "TONEMAPS"]

TONEMAPS = ("clip", "reinhard", "aces", "filmic")
MAX_EXPOSURE = 64.0     # stops; beyond this float32 radiance over- or underflows anyway


@dataclasses.dataclass(frozen=True)
class Display:
    """How radiance is shown: ``exposure`` in stops (EV) and a ``tonemap`` from :data:`TONEMAPS`."""
    exposure: float = 0.0
    tonemap: str = "clip"

    def __post_init__(self):
        check(self.exposure, self.tonemap)

    @property
    def label(self) -> str:
        return f"{self.tonemap}, {self.exposure:+g} EV"


def check(exposure, tonemap) -> tuple[float, str]:
    """Validated (exposure, tonemap), or :class:`InputError` with one line."""
    try:
        ev = float(exposure)
    except (TypeError, ValueError):
        raise InputError(f"exposure must be a number of stops, got {exposure!r}") from None
    if not math.isfinite(ev) or abs(ev) > MAX_EXPOSURE:
        raise InputError(f"exposure must be a finite number of stops in [-{MAX_EXPOSURE:g}, "
                         f"{MAX_EXPOSURE:g}], got {exposure!r}")
    if tonemap not in TONEMAPS:
        raise InputError(f"unknown tonemap '{tonemap}' (valid: {', '.join(TONEMAPS)})")
    return ev, str(tonemap)


# -- tone curves: [0, inf) -> [0, 1] ---------------------------------------------------

def _clip(x):
    return np.minimum(x, 1.0)


def _reinhard(x):
    return x / (1.0 + x)


def _aces(x):
    a, b, c, d, e = 2.51, 0.03, 2.43, 0.59, 0.14
    return np.clip(x * (a * x + b) / (x * (c * x + d) + e), 0.0, 1.0)


_HABLE = dict(A=0.15, B=0.50, C=0.10, D=0.20, E=0.02, F=0.30)
_HABLE_WHITE = 11.2


def _hable(x):
    A, B, C, D, E, F = (_HABLE[k] for k in "ABCDEF")
    return (x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F) - E / F


def _filmic(x):
    # exposure bias 2, as in Hable's talk, so that a mid-grey stays near mid-grey
    return np.clip(_hable(2.0 * x) / _hable(_HABLE_WHITE), 0.0, 1.0)


CURVES = {"clip": _clip, "reinhard": _reinhard, "aces": _aces, "filmic": _filmic}


def tone(image, display: Display | None = None) -> np.ndarray:
    """Exposure and tone curve, before encoding: linear display values in [0, 1] (float64)."""
    d = display or current()
    values = np.asarray(image, dtype=np.float64)
    if not np.all(np.isfinite(values)):       # as at every image boundary: never a silent NaN pixel
        raise InputError(f"display: {int(np.sum(~np.isfinite(values)))} value(s) are NaN or infinite")
    linear = np.maximum(values, 0.0) * (2.0 ** d.exposure)
    return CURVES[d.tonemap](linear)


def encode(image, display: Display | None = None) -> np.ndarray:
    """Radiance (HxWx3 linear) → the sRGB-encoded picture in [0, 1] (float32) under ``display``
    (default: :func:`current`)."""
    return srgb_encode(tone(image, display))


# -- the process's display (what --exposure/--tonemap chose) ---------------------------

_current = Display()


def current() -> Display:
    """The display every PNG writer uses unless told otherwise."""
    return _current


def set_current(display: Display) -> Display:
    """Make ``display`` the process's display; returns the previous one."""
    global _current
    previous, _current = _current, display
    return previous


def add_display_arguments(parser) -> None:
    """``--exposure EV`` and ``--tonemap NAME`` on an argparse (sub)parser."""
    parser.add_argument("--exposure", default="0", metavar="EV",
                        help="exposure of every PNG in stops (default 0); EXR data never changes")
    parser.add_argument("--tonemap", default="clip", choices=TONEMAPS,
                        help="tone curve of every PNG (default clip)")


def configure(args) -> Display:
    """Set the process's display from parsed ``--exposure``/``--tonemap`` (see
    :func:`add_display_arguments`); returns it."""
    display = Display(*check(getattr(args, "exposure", 0.0), getattr(args, "tonemap", "clip")))
    set_current(display)
    return display


# -- for the report ---------------------------------------------------------------------

def auto_exposure(image, percentile: float = 99.0, target: float = 0.9) -> float:
    """An exposure (EV, rounded down to 1/3 stop) that puts the ``percentile``-th luminance at
    ``target`` after exposure, so that a bright scene (a furnace, a close light) shows
    structure instead of clipping to white. 0 for a black image.

    Parameters
    ----------
    image : HxWx3 linear radiance.
    percentile : which luminance to place (99: a few hot pixels may still clip).
    target : where to place it, in display-linear units (< 1 leaves headroom).

    Returns
    -------
    float, EV.
    """
    y = luminance(np.asarray(image, dtype=np.float32))
    level = float(np.percentile(y, percentile)) if y.size else 0.0
    if not level > 0 or not math.isfinite(level):
        return 0.0
    ev = math.log2(target / level)
    return float(np.clip(math.floor(ev * 3.0) / 3.0, -MAX_EXPOSURE, MAX_EXPOSURE))   # down: never above target


def photographs(image, exposures=(-2.0, 0.0, 2.0), tonemaps=("clip", "aces")) -> list[dict]:
    """The same radiance, several photographs: ``image`` under each exposure × tone curve.

    Returns
    -------
    list of dict ``{"exposure", "tonemap", "label", "image"}`` (``image`` sRGB-encoded
    float32 HxWx3 in [0, 1], ready for :func:`compare.image.io.write_png` with
    ``encoded=True``), tone curves outer, exposures inner.
    """
    out = []
    for curve in tonemaps:
        for ev in exposures:
            d = Display(float(ev), curve)
            out.append({"exposure": d.exposure, "tonemap": d.tonemap, "label": d.label,
                        "image": encode(image, d)})
    return out


def photographs_png(path, image, exposures=(-2.0, 0.0, 2.0), tonemaps=("clip", "aces"),
                    title: str = "the same radiance, three photographs"):
    """One figure: rows are tone curves, columns exposures; returns the PNG's path."""
    import matplotlib     # heavy (~0.4 s to import): only when a figure is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt     # heavy (~0.4 s to import): only when a figure is drawn
    shots = photographs(image, exposures, tonemaps)
    rows, cols = len(tonemaps), len(exposures)
    fig, axes = plt.subplots(rows, cols, figsize=(2.4 * cols, 2.5 * rows), squeeze=False)
    for ax, shot in zip(axes.ravel(), shots):
        ax.imshow(shot["image"], interpolation="nearest")
        ax.set_title(shot["label"], fontsize=9)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    return _save_figure(fig, path)
