"""§5's moving eye: the close-up sphere seen from two camera positions, the light fixed. The specular term's
highlight moves over the sphere with the eye; the diffuse term at the same surface points does not change.

Both views are local's AOVs of phong-spheres (the lecture's classic formula); the second camera is turned
about the vertical axis through the middle sphere (the scene's ``orbit``). The same surface points are found
by matching the two views' first-hit positions (nearest neighbour, closer than a pixel's footprint).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .. import metrics
from .claims import claim
from .common import ball, erode

__all__ = ["caption", "claims", "ORBIT", "numbers"]

ORBIT = 25.0           # degrees the second camera is turned (to the right, away from the light)


def _peak(specular_y: np.ndarray, on_sphere: np.ndarray) -> tuple:
    """The (row, column) of the specular term's brightest pixel on the sphere."""
    return np.unravel_index(np.argmax(np.where(on_sphere, specular_y, -np.inf)), specular_y.shape)


def _normal(point, centre) -> np.ndarray:
    normal = np.asarray(point) - np.asarray(centre)
    return normal / np.linalg.norm(normal)


def _predicted_normal(point, light, eye) -> np.ndarray:
    """Where the highlight must be: the normal that mirrors the light into the eye, N ∥ L + E."""
    to_light, to_eye = (np.subtract(v, point) / np.linalg.norm(np.subtract(v, point)) for v in (light, eye))
    h = to_light + to_eye
    return h / np.linalg.norm(h)


def numbers(views, centre, radius, light, eyes, footprint: float) -> dict:
    """``views``: [(diffuse HxWx3, specular HxWx3, positions HxWx3)] for the two cameras at ``eyes``.
    Returns the angle the specular peak moves over the sphere (measured and predicted), its shift in pixels,
    and the diffuse and specular terms' change at the surface points both views see."""
    sphere = [erode(ball(p, centre, radius), 2) for _, _, p in views]
    spec_y = [metrics.luminance(s) for _, s, _ in views]
    diff_y = [metrics.luminance(d) for d, _, _ in views]
    tops = [np.array(_peak(y, m)) for y, m in zip(spec_y, sphere)]
    peaks = [_normal(p[tuple(top)], centre) for top, (_, _, p) in zip(tops, views)]
    predicted = [_predicted_normal(np.asarray(centre) + radius * n, light, e) for n, e in zip(peaks, eyes)]
    angle = lambda a, b: float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))
    a_points, b_points = (views[i][2][sphere[i]] for i in (0, 1))
    distance, index = cKDTree(a_points).query(b_points)
    same = distance < footprint
    a_diffuse, b_diffuse = diff_y[0][sphere[0]][index[same]], diff_y[1][sphere[1]][same]
    a_spec, b_spec = spec_y[0][sphere[0]][index[same]], spec_y[1][sphere[1]][same]
    lit = a_diffuse > 0.1 * a_diffuse.max() if a_diffuse.size else a_diffuse > 0
    rel = np.abs(b_diffuse[lit] / a_diffuse[lit] - 1) if lit.any() else np.ones(1)
    shine = a_spec > 0.1 * a_spec.max() if a_spec.size else a_spec > 0
    spec_rel = np.abs(b_spec[shine] / np.maximum(a_spec[shine], 1e-12) - 1) if shine.any() else np.zeros(1)
    pixel = footprint / radius          # a pixel's width on the sphere, in radians: the jitter of one position sample
    return {"pixel on sphere": pixel, "peak moved deg": angle(*peaks), "predicted moved deg": angle(*predicted),
            "peak off prediction deg": max(angle(p, q) for p, q in zip(peaks, predicted)),
            "peak shift px": float(np.linalg.norm(tops[1] - tops[0])),
            "shared points": float(same.sum()), "diffuse median change": float(np.median(rel)),
            "diffuse p90 change": float(np.percentile(rel, 90)),
            "specular median change": float(np.median(spec_rel))}


def caption(v: dict) -> str:
    return (f"The light stays where it is; the camera is turned {ORBIT:g}° about the vertical axis through the "
            f"sphere. The specular highlight moves over the sphere by {v['peak moved deg']:.1f}° (the formula "
            f"predicts {v['predicted moved deg']:.1f}°: it sits where N halves the angle between L and E) and "
            f"{v['peak shift px']:.0f} px across the picture. At the {v['shared points']:.0f} surface points both "
            f"views see, the diffuse term changes by {100 * v['diffuse median change']:.1f} % (median; "
            f"{100 * v['diffuse p90 change']:.1f} % at the 90th percentile: a pixel averages a slightly different "
            f"patch from each camera), the specular term by {100 * v['specular median change']:.0f} % where the "
            f"first view's highlight is: max(L·N, 0) has no E in it, max(R·E, 0)^n has.")


def claims(v: dict) -> list:
    return [claim(
        f"The highlight moves with the eye ({v['peak moved deg']:.1f}° over the sphere, {v['peak shift px']:.0f} px); "
        f"the diffuse term at the same surface points does not ({100 * v['diffuse median change']:.1f} % median "
        "change).",
        "specular peak moves > 5° over the sphere and lies within two pixels' angle on the sphere of where "
        "N ∥ L + E in both views; at the shared points (diffuse > 10 % of its peak) the diffuse term's median "
        "change < one pixel's width over the radius (what one jittered position sample per pixel can tell "
        "apart); the specular term's median change > 30 % over the first view's highlight",
        v, lambda x: x["peak moved deg"] > 5 and x["shared points"] > 0
        and x["peak off prediction deg"] < 2 * np.degrees(x["pixel on sphere"])
        and x["diffuse median change"] < x["pixel on sphere"] and x["specular median change"] > 0.3)]
