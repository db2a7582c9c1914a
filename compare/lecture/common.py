"""Small helpers the sections share: panels with their labels, region masks and means, commands."""

from __future__ import annotations

import math

import numpy as np

from .. import metrics
from ..engine.methods import parse
from .model import Panel

__all__ = ["ball", "clipped_share", "command", "detail", "erode", "label", "LIGHTGAP", "lum", "NAMES", "panel", "plane",
           "rgb", "shadow_mask", "unclipped_ev"]

LIGHTGAP = ".venv/bin/lightgap"
NAMES = {"local": "local (ray casting)", "whitted": "Whitted ray tracing", "path": "path tracing",
         "ptracer": "light tracing (ptracer)", "direct": "Mitsuba direct"}


def label(method) -> str:
    m = parse(method)
    if m.name == "depth":
        return f"path, max_depth {dict(m.options)['max_depth']}"
    return NAMES.get(m.label, m.label)


def detail(render, extra: str = "") -> str:
    text = f"{render.spp} spp · {render.seconds:.2f} s"
    return f"{text} · {extra}" if extra else text


def panel(ctx, stem: str, render, text: str, exposure: float = 0.0, extra: str = "") -> Panel:
    return Panel(ctx.image(stem, render.image, exposure), text, detail(render, extra))


def ball(p: np.ndarray, centre, radius: float, margin: float = 0.02) -> np.ndarray:
    """Pixels whose first hit lies on the sphere (centre, radius)."""
    distance = np.linalg.norm(p - np.asarray(centre, np.float32), axis=2)
    return np.abs(distance - radius) < margin * max(radius, 1.0)


def plane(p, n, axis: int, value: float, normal_sign: float, tolerance: float = 0.01) -> np.ndarray:
    """Pixels on the plane x_axis = value whose geometric normal points along sign · axis."""
    with np.errstate(invalid="ignore"):
        return (np.abs(p[:, :, axis] - value) < tolerance) & (normal_sign * n[:, :, axis] > 0.9)


def erode(mask: np.ndarray, steps: int = 1) -> np.ndarray:
    """``mask`` shrunk by ``steps`` pixels (4-neighbourhood): keeps region means off object edges,
    where a pixel's samples see two surfaces."""
    m = np.asarray(mask, bool).copy()
    for _ in range(steps):
        inner = m.copy()
        inner[1:, :] &= m[:-1, :]
        inner[:-1, :] &= m[1:, :]
        inner[:, 1:] &= m[:, :-1]
        inner[:, :-1] &= m[:, 1:]
        inner[0, :] = inner[-1, :] = False
        inner[:, 0] = inner[:, -1] = False
        m = inner
    return m


def lum(image: np.ndarray, mask: np.ndarray) -> float:
    """Mean luminance of ``image`` over ``mask`` (nan if the mask is empty)."""
    if not np.any(mask):
        return float("nan")
    return float(metrics.luminance(image)[mask].mean())


def rgb(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    if not np.any(mask):
        return np.full(3, np.nan)
    return image[mask].astype(np.float64).mean(axis=0)


def shadow_mask(lit: np.ndarray, unshadowed: np.ndarray, fraction: float = 0.5) -> np.ndarray:
    """Pixels where shadow rays remove more than ``fraction`` of the unshadowed light."""
    y_lit, y_free = metrics.luminance(lit), metrics.luminance(unshadowed)
    return (y_free > 1e-4) & (y_lit < (1.0 - fraction) * y_free)


def clipped_share(image: np.ndarray, exposure: float = 0.0, mask: np.ndarray | None = None) -> float:
    """Share of the pixels (of ``mask``) that display white clips at ``exposure`` EV: any channel of
    2^EV × radiance above 1, as the page's PNG (``write_png``) clips it. 0 for an empty mask."""
    over = np.any(np.asarray(image, np.float64) * 2.0 ** exposure > 1.0, axis=2)
    if mask is not None:
        over = over[np.asarray(mask, bool)]
    return float(over.mean()) if over.size else 0.0


def unclipped_ev(*images, mask: np.ndarray | None = None) -> float:
    """The largest EV ≤ 0, in half stops, at which no pixel (of ``mask``) of any of ``images`` clips."""
    top = max((float(np.max(np.asarray(i)[mask] if mask is not None else i, initial=0.0)) for i in images),
              default=0.0)
    if not top > 1.0:
        return 0.0
    ev = -math.ceil(2.0 * math.log2(top)) / 2.0
    return ev if top * 2.0 ** ev <= 1.0 else ev - 0.5


def command(*words) -> str:
    return " ".join([LIGHTGAP, *map(str, words)])
