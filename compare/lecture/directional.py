"""Section 7's directional light, measured on the still life: no falloff, and parallel shadows.

A directional light (w = 0) gives every point of the floor the same irradiance E = E₀ cos θ (one θ for the
whole floor), where a point light gives I cos θ / d²; its shadow is the ball pushed along one direction, a
cylinder of the ball's radius, where a point light's is a cone that widens away from the light
(:func:`directional_numbers`, read off local renders of light-types, diffuse AOV without and with shadows).
"""

from __future__ import annotations

import numpy as np

import mitsuba_scenes
from .. import metrics
from .claims import claim

__all__ = ["add", "directional_numbers"]


def _axis_distance(p: np.ndarray, origin, direction) -> np.ndarray:
    """Each position's distance from the line through ``origin`` along ``direction``."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    rel = p - np.asarray(origin, float)
    return np.linalg.norm(rel - (rel @ d)[..., None] * d, axis=-1)


def _touching(mask: np.ndarray, seed: np.ndarray) -> np.ndarray:
    """The connected parts of ``mask`` (8-neighbourhood) that contain a pixel of ``seed``."""
    from scipy import ndimage     # heavy (~0.3 s to import): only when the numbers are measured
    labels, _ = ndimage.label(mask, structure=np.ones((3, 3)))
    return np.isin(labels, np.unique(labels[mask & seed])) & mask


def directional_numbers(diffuse: dict, p: np.ndarray, floor: np.ndarray, light_position, ball) -> dict:
    """``diffuse`` = {(light, shadows): diffuse AOV luminance} for light in directional/point, shadows in
    False/True. The unshadowed floor's spread (std / mean) of the irradiance under each light, the point
    light's spread of E d² / cos θ (constant if E = I cos θ / d²), and the ball's shadow's widest reach from
    its axis (the line from the light through the ball's centre), in ball radii."""
    centre, radius = np.asarray(ball[0], float), float(ball[1])
    light = np.asarray(light_position, float)
    out = {}
    for kind in ("directional", "point"):
        free = diffuse[(kind, False)]
        lit = floor & (free > 0)
        out[f"{kind} spread"] = float(free[lit].std() / free[lit].mean()) if lit.any() else float("nan")
        with np.errstate(invalid="ignore", divide="ignore"):
            shadowed = lit & (diffuse[(kind, True)] < 0.1 * free)   # wholly: edge pixels average both
        axis = centre - light if kind == "point" else -light            # the directional light points at −position
        reach = _axis_distance(p, centre, axis)
        ball_shadow = _touching(shadowed, reach < radius)                # the ball's, not the box's
        out[f"{kind} shadow reach"] = float(reach[ball_shadow].max() / radius) if ball_shadow.any() else float("nan")
    to_light = light - p
    d2 = np.sum(to_light ** 2, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = to_light[..., 1] / np.sqrt(d2)
        law = diffuse[("point", False)] * d2 / cos
    lit = floor & (diffuse[("point", False)] > 0)
    out["point E d²/cos spread"] = float(law[lit].std() / law[lit].mean()) if lit.any() else float("nan")
    return out


def add(ctx, s, floor, ball) -> None:
    """The directional light against the point light on light-types: two claims."""
    diffuse = {}
    for kind in ("directional", "point"):
        for shadows in (False, True):
            r = ctx.render("light-types", f"local:shadows={str(shadows).lower()},aovs=diffuse", light=kind)
            diffuse[(kind, shadows)] = metrics.luminance(np.stack([r.aovs[f"diffuse.{c}"] for c in "RGB"], axis=2))
    p, _ = ctx.positions("light-types")
    light = mitsuba_scenes.build("light-types", light="point")["light"]["position"]
    v = ctx.measured(lambda: directional_numbers(diffuse, p, floor, light, ball),
                     dry={"directional spread": 0.0, "point spread": 1.0, "point E d²/cos spread": 0.0,
                          "directional shadow reach": 1.0, "point shadow reach": 1.2})
    s.values["directional"] = v
    s.claims.append(claim(
        f"A directional light does not fall off: on the unshadowed floor its irradiance E = E₀ cos θ varies by "
        f"{100 * v['directional spread']:.1f} % (std / mean), the point light's at the same place by "
        f"{100 * v['point spread']:.0f} %, and that variation is I cos θ / d² (E d² / cos θ varies by "
        f"{100 * v['point E d²/cos spread']:.1f} %).",
        "diffuse AOV on the unshadowed floor, std / mean: directional < 1 %, point > 10 %, point's E d²/cos θ < 5 % (pixels average over their area)",
        v, lambda x: x["directional spread"] < 0.01 and x["point spread"] > 0.1 and x["point E d²/cos spread"] < 0.05))
    s.claims.append(claim(
        f"A directional light's shadows are parallel: the ball's shadow reaches {v['directional shadow reach']:.2f} "
        f"ball radii from the line through the ball's centre along the light, the ball's own width at any "
        f"distance; the point light's widens away from the light, to {v['point shadow reach']:.2f} radii.",
        "ball's shadow on the floor, widest distance from its axis: directional 1 ± 10 % (a pixel's footprint), point > 1.15 radii",
        v, lambda x: abs(x["directional shadow reach"] - 1) < 0.1 and x["point shadow reach"] > 1.15))
