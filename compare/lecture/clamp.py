"""§5's max(·, 0): what the clamp keeps out, computed on the close-up sphere of the term figure.

The diffuse term of one light is k_d I max(L·N, 0)/d². Where L·N < 0 the light is behind the
surface: it cannot light it, and without the clamp its term is negative and *subtracts* the light
that other lights bring. The figure adds a second light behind the middle sphere of phong-spheres
and sums both lights' terms over the sphere's pixels (their world positions, the analytic normal),
with and without the clamp; beside it the specular lobe cos^n α, whose unclamped even power rises
again to 1 at α = 180°, a false highlight where R points away from the eye.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .claims import claim, fmt
from .figures import save

__all__ = ["BEHIND", "build_figure", "caption", "claims", "diffuse_sum", "LOBE_EXPONENT", "lobe", "numbers"]

# the second light: behind the middle sphere (as seen from the camera at z = 11), up and to the right;
# half as bright as the scene's own (point_light at (-3, 6, 6), 120 W/sr)
BEHIND = ((4.0, 3.0, -6.0), 60.0)
LOBE_EXPONENT = 4          # even: (R·E)^n > 0 again for R·E < 0


def diffuse_sum(points: np.ndarray, normals: np.ndarray, lights, clamp: bool = True) -> np.ndarray:
    """Σ over ``lights`` [(position, intensity)] of I (L·N)/d² at each point (k_d = 1), each light's
    cosine clamped at 0 when ``clamp``. ``points``, ``normals``: ...x3."""
    total = np.zeros(points.shape[:-1])
    for position, intensity in lights:
        to_light = np.asarray(position, np.float64) - points
        d2 = np.sum(to_light * to_light, axis=-1)
        cosine = np.sum(to_light * normals, axis=-1) / np.sqrt(d2)
        total += intensity * (np.maximum(cosine, 0.0) if clamp else cosine) / d2
    return total


def lobe(alpha_degrees: np.ndarray, n: int, clamp: bool = True) -> np.ndarray:
    """Phong's lobe max(cos α, 0)^n, or cos^n α without the clamp."""
    c = np.cos(np.radians(alpha_degrees))
    return (np.maximum(c, 0.0) if clamp else c) ** n


def numbers(points: np.ndarray, on_sphere: np.ndarray, centre, radius: float, front) -> dict:
    """The clamped and unclamped two-light sums over the sphere's pixels and what they differ by."""
    lights = [front, BEHIND]
    normals = (points - np.asarray(centre)) / radius
    p, nrm = points[on_sphere], normals[on_sphere]
    clamped, raw = diffuse_sum(p, nrm, lights), diffuse_sum(p, nrm, lights, clamp=False)
    facing = [np.sum((np.asarray(pos) - p) * nrm, axis=-1) > 0 for pos, _ in lights]
    lit_side = facing[0] & ~facing[1]            # faces the front light, the one behind is behind it
    return {"clamped": clamped, "raw": raw,
            "lit side pixels": float(lit_side.sum()),
            "lit side kept": float(raw[lit_side].mean() / clamped[lit_side].mean()) if lit_side.any() else 1.0,
            "negative share": float((raw < 0).mean()),
            "false peak": float(lobe(np.array(180.0), LOBE_EXPONENT, clamp=False)),
            "clamped at 180": float(lobe(np.array(180.0), LOBE_EXPONENT)),
            "odd at 180": float(lobe(np.array(180.0), LOBE_EXPONENT + 1, clamp=False))}


def _image(values: np.ndarray, on_sphere: np.ndarray) -> np.ndarray:
    out = np.full(on_sphere.shape, np.nan)
    out[on_sphere] = values
    return out


def build_figure(png: Path, on_sphere: np.ndarray, v: dict) -> list[Path]:
    """Clamped | unclamped (one diverging scale, 0 white) | the specular lobe with and without the clamp."""
    from ..image.plots import pyplot
    plt = pyplot()
    limit = float(max(np.max(np.abs(v["raw"]), initial=1e-6), np.max(v["clamped"], initial=1e-6)))
    # fixed axes (figure fractions), no layout engine: the constrained one doubled the drawing time
    fig = plt.figure(figsize=(14.5, 4.6))
    axes = [fig.add_axes(box) for box in ((0.0, 0.02, 0.29, 0.88), (0.29, 0.02, 0.29, 0.88),
                                          (0.705, 0.12, 0.29, 0.78))]
    for ax, key, title in ((axes[0], "clamped", "Σ I max(L·N, 0)/d²"), (axes[1], "raw", "Σ I (L·N)/d², no clamp")):
        cmap = plt.get_cmap("RdBu_r").with_extremes(bad="0.85")
        im = ax.imshow(_image(v[key], on_sphere), cmap=cmap, vmin=-limit, vmax=limit, interpolation="nearest")
        ax.set_title(title, fontsize=12)
        ax.axis("off")
    axes[0].text(0.02, 0.98, "light 1: front left\nlight 2: behind, right", transform=axes[0].transAxes,
                 va="top", fontsize=9)
    bar = fig.colorbar(im, cax=fig.add_axes((0.59, 0.08, 0.012, 0.76)))
    bar.set_label("diffuse term (k_d = 1); blue: below black", fontsize=10)
    alpha = np.linspace(0.0, 180.0, 361)
    ax = axes[2]
    ax.plot(alpha, lobe(alpha, LOBE_EXPONENT), lw=2.5, label=f"max(cos α, 0)^{LOBE_EXPONENT}")
    ax.plot(alpha, lobe(alpha, LOBE_EXPONENT, clamp=False), "--", lw=2, label=f"cos^{LOBE_EXPONENT} α, no clamp")
    ax.plot(alpha, lobe(alpha, LOBE_EXPONENT + 1, clamp=False), ":", lw=2,
            label=f"cos^{LOBE_EXPONENT + 1} α, no clamp (odd n)")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axvline(90.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("α, the angle between R and E (degrees)")
    ax.set_ylabel("specular lobe")
    ax.set_xticks([0, 45, 90, 135, 180])
    ax.set_title("the specular lobe", fontsize=12)
    ax.legend(fontsize=9, loc="lower left")
    return save(fig, png)


def caption(v: dict) -> str:
    return (f"Computed at the pixels of the close-up's sphere (their world positions; N = (p − c)/r) under the "
            f"scene's light (front left) and a second light, half as intense, behind the sphere (right). "
            f"Where L·N < 0 a light is behind the surface and cannot reach it: the clamp makes its term 0. Without "
            f"it the light behind subtracts: where only the front light reaches, the sphere keeps "
            f"{100 * v['lit side kept']:.0f} % of the light the clamped sum gives it, and {100 * v['negative share']:.0f} % of the sphere goes below black (blue). The "
            f"specular term needs the clamp too: at α > 90° R points away from the eye and (R·E) < 0; raised to an "
            f"even n = {LOBE_EXPONENT} it rises again to {fmt(v['false peak'])} at 180°, a false highlight as "
            f"bright as the true one, and an odd n gives negative light.")


def claims(v: dict) -> list:
    return [claim(
        f"Without the clamp a light behind the surface subtracts light: where only the front light reaches, the "
        f"sphere keeps {100 * v['lit side kept']:.0f} % of its light and {100 * v['negative share']:.0f} % of the sphere is darker than "
        f"black; with the clamp no pixel is.",
        "unclamped / clamped mean on the pixels facing the front light but not the one behind < 0.9; share of the "
        "sphere's pixels with an unclamped sum < 0 > 5 %; clamped sum ≥ 0 everywhere",
        {"lit side kept": v["lit side kept"], "negative share": v["negative share"],
         "lit side pixels": v["lit side pixels"], "clamped min": float(np.min(v["clamped"], initial=0.0))},
        lambda x: x["lit side pixels"] > 0 and x["lit side kept"] < 0.9 and x["negative share"] > 0.05
        and x["clamped min"] >= 0),
        claim(f"Unclamped, an even exponent (n = {LOBE_EXPONENT}) gives a second highlight facing away from R, as "
              f"bright as the real one, and an odd one (n = {LOBE_EXPONENT + 1}) negative light; the clamp removes both.",
              "cos^n(180°) = 1 and max(cos 180°, 0)^n = 0; with n + 1 (odd), cos^(n+1)(180°) = −1",
              {"false peak": v["false peak"], "clamped": v["clamped at 180"], "odd": v["odd at 180"]},
              lambda x: abs(x["false peak"] - 1) < 1e-9 and x["clamped"] == 0 and abs(x["odd"] + 1) < 1e-9)]
