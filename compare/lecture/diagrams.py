"""The lecture's geometric pictures, drawn by matplotlib from the numbers of the scenes they stand beside.

- :func:`vectors`: N, L, R, E (V), H and the angles θ, α at a point of ``phong-spheres`` (its light and
  camera), with R = 2N(N·L) − L constructed (the projection of L on N, doubled, minus L);
- :func:`blinn_match`: the exponent n′ that makes Blinn-Phong's lobe max(N·H, 0)^n′ closest to Phong's
  max(R·E, 0)^n, measured at a near-normal and at a grazing light (the "≈ 4n" rule and where it fails);
- :func:`spot`: the spotlight's cone and its cos^e φ falloff, for the exponents the page renders;
- :func:`inverse_square`: a point light's spheres of radius d, 2d, 3d and the irradiance 1/d² on them;
- :func:`rays`: the eye ray and shadow ray of ray casting, and Whitted's reflected and refracted rays.

Each returns the measured numbers it drew, so that captions and tests read the same values.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..image.plots import pyplot
from .figures import save

__all__ = ["best_blinn_exponent", "blinn_match", "hemisphere", "inverse_square", "lobe_cosines", "lobe_error", "lobe_fit",
           "rays", "ray_casting_geometry", "reflect", "spot", "vectors"]


def _unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def reflect(light_dir, normal) -> np.ndarray:
    """R = 2N(N·L) − L (unit L and N)."""
    return 2.0 * normal * float(np.dot(normal, light_dir)) - light_dir


def _arc(ax, a, b, radius: float, colour, text: str) -> str:
    """An arc between the 2-D directions ``a`` and ``b`` at ``radius``, labelled with ``text`` beside its middle."""
    start, end = math.atan2(a[1], a[0]), math.atan2(b[1], b[0])
    if end - start > math.pi:
        end -= 2 * math.pi
    elif start - end > math.pi:
        end += 2 * math.pi
    t = np.linspace(start, end, 40)
    ax.plot(radius * np.cos(t), radius * np.sin(t), color=colour, lw=1.2)
    past = end + math.copysign(0.12, end - start)         # the label just past ``b``, off the arrows
    ax.text(radius * math.cos(past), radius * math.sin(past), text, fontsize=8, color=colour,
            ha="left" if math.cos(past) >= 0 else "right", va="center")
    return text


def vectors(png: Path, point, normal, light_pos, eye_pos, exponent: float) -> dict:
    """N, L, E, R, H at ``point`` drawn in the plane of N and L (E and H projected onto it), with the
    construction of R; returns the angles θ (N, L), α (R, E), the half-angle (N, H) and R·E."""
    n = _unit(normal)
    l_dir, e_dir = _unit(np.subtract(light_pos, point)), _unit(np.subtract(eye_pos, point))
    r_dir, h_dir = reflect(l_dir, n), _unit(l_dir + e_dir)
    theta = math.degrees(math.acos(np.clip(np.dot(n, l_dir), -1, 1)))
    alpha = math.degrees(math.acos(np.clip(np.dot(r_dir, e_dir), -1, 1)))
    half = math.degrees(math.acos(np.clip(np.dot(n, h_dir), -1, 1)))
    side = _unit(l_dir - n * np.dot(n, l_dir))                    # the plane of N and L: (side, n)
    flat = lambda v: np.array([np.dot(v, side), np.dot(v, n)])    # noqa: E731
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    ax.plot([-1.3, 1.3], [0, 0], color="0.3", lw=2)
    ax.text(1.28, -0.08, "surface", fontsize=8, ha="right", color="0.3")
    colours = {"N": "black", "L": "#d08000", "R": "#c03030", "E": "#2060c0", "H": "#208040"}
    for name, v in (("N", n), ("L", l_dir), ("R", r_dir), ("E", e_dir), ("H", h_dir)):
        x, y = flat(v)
        ax.annotate("", (x, y), (0, 0), arrowprops=dict(arrowstyle="->", lw=2, color=colours[name]))
        ax.text(1.08 * x, 1.08 * y, name, fontsize=12, color=colours[name], ha="center", va="center")
    # R = 2N(N·L) − L: the projection of L on N, doubled, then minus L
    proj = n * np.dot(n, l_dir)
    px, py = flat(2 * proj)
    lx, ly = flat(l_dir)
    ax.plot([0, px], [0, py], ":", color=colours["N"], lw=1)
    ax.plot([lx, px], [ly, py], ":", color=colours["R"], lw=1)
    ax.text(px + 0.03, py, "2N(N·L)", fontsize=8)
    arcs = [_arc(ax, flat(n), flat(l_dir), 0.45, colours["L"], f"θ = {theta:.1f}°"),
            _arc(ax, flat(e_dir), flat(r_dir), 0.75, colours["E"], f"α = {alpha:.1f}°")]    # E drawn projected
    ax.set_title(f"R = 2N(N·L) − L; θ = {theta:.1f}°, α = {alpha:.1f}°, (N, H) = {half:.1f}°; "
                 f"(R·E)^{exponent:g} = {max(np.dot(r_dir, e_dir), 0) ** exponent:.3f}", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(-1.4, 1.4)
    ax.set_ylim(-0.15, 2.2)
    ax.axis("off")
    save(fig, png)
    return {"theta": theta, "alpha": alpha, "half_angle": half, "R·E": float(np.dot(r_dir, e_dir)),
            "R": r_dir.tolist(), "L": l_dir.tolist(), "N": n.tolist(), "arcs": arcs}


def _lobes(theta_light: float, exponent: float, exponents_blinn, count: int = 721):
    """Phong's and Blinn-Phong's lobes over the view angle in the plane of incidence (degrees from N,
    positive on the side opposite the light), for a light at ``theta_light``."""
    view = np.radians(np.linspace(-89.5, 89.5, count))
    t = math.radians(theta_light)
    light = np.array([-math.sin(t), math.cos(t)])
    eyes = np.stack([np.sin(view), np.cos(view)], axis=1)
    r = np.array([-light[0], light[1]])                           # R = 2N(N·L) − L with N = (0, 1)
    phong = np.maximum(eyes @ r, 0.0) ** exponent
    h = light + eyes
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    blinn = {m: np.maximum(h[:, 1], 0.0) ** m for m in exponents_blinn}
    return np.degrees(view), phong, blinn


def hemisphere(theta_light: float, count: int = 181):
    """Every view direction E of the hemisphere (N = z; HxWx3), each direction's solid-angle weight, and
    the direction L to a light in the x-z plane at ``theta_light`` degrees from N."""
    theta = np.radians(np.linspace(0.25, 89.75, count))
    phi = np.radians(np.linspace(-180, 180, 2 * count, endpoint=False))
    t, p = np.meshgrid(theta, phi, indexing="ij")
    eyes = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    weight = np.sin(t)                                            # dω ∝ sin θ dθ dφ
    a = math.radians(theta_light)
    return eyes, weight, np.array([-math.sin(a), 0.0, math.cos(a)])


def lobe_cosines(eyes: np.ndarray, light: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two lobes' cos α by the lecture's formulas: max(R·E, 0) (Phong) and max(N·H, 0) (Blinn)."""
    r = np.array([-light[0], -light[1], light[2]])                # R = 2N(N·L) − L with N = z
    h = light + eyes
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    return np.maximum(eyes @ r, 0.0), np.maximum(h[..., 2], 0.0)


def best_blinn_exponent(weight: np.ndarray, cos_phong: np.ndarray, cos_blinn: np.ndarray, exponent: float) -> float:
    """The Blinn exponent n′ (of 160 from n to 16 n, geometric) whose lobe cos_blinn^n′ is closest to
    cos_phong^n, least squares weighted by ``weight`` (solid angle)."""
    candidates = np.geomspace(exponent, 16 * exponent, 160)
    phong = cos_phong ** exponent
    errors = [float(np.sum(weight * (cos_blinn ** m - phong) ** 2)) for m in candidates]
    return float(candidates[int(np.argmin(errors))])


def _hemisphere(theta_light: float, exponent: float, exponents_blinn):
    """Phong's lobe and Blinn-Phong's (one per exponent) over every view direction of :func:`hemisphere`,
    with each direction's solid angle."""
    eyes, weight, light = hemisphere(theta_light)
    cos_phong, cos_blinn = lobe_cosines(eyes, light)
    return weight, cos_phong ** exponent, {m: cos_blinn ** m for m in exponents_blinn}


def lobe_fit(theta_light: float, exponent: float) -> float:
    """The Blinn exponent n′ whose lobe is closest to Phong's lobe of exponent n — least squares over
    every view direction of the hemisphere, weighted by solid angle — for a light at ``theta_light``
    degrees from the normal. In the plane of incidence the half angle is exactly α/2 at every light
    angle; across it Blinn's lobe narrows as the light grazes, which moves the best n′."""
    eyes, weight, light = hemisphere(theta_light)
    return best_blinn_exponent(weight, *lobe_cosines(eyes, light), exponent)


def _across(theta_light: float, exponent: float, exponents_blinn, count: int = 721):
    """Both lobes over the view directions across the plane of incidence through R: E = cos s · R + sin s · y
    (s in degrees, y normal to that plane), where Blinn's lobe narrows as the light grazes."""
    s = np.radians(np.linspace(-89.5, 89.5, count))
    a = math.radians(theta_light)
    light = np.array([-math.sin(a), 0.0, math.cos(a)])
    r = np.array([-light[0], 0.0, light[2]])
    eyes = np.cos(s)[:, None] * r + np.sin(s)[:, None] * np.array([0.0, 1.0, 0.0])
    phong = np.maximum(eyes @ r, 0.0) ** exponent
    h = light + eyes
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    return np.degrees(s), phong, {m: np.maximum(h[:, 2], 0.0) ** m for m in exponents_blinn}


def lobe_error(theta_light: float, exponent: float, exponents_blinn) -> dict:
    """Blinn's lobe against Phong's over the hemisphere (solid-angle weighted): RMS difference / RMS of Phong's,
    for each Blinn exponent."""
    weight, phong, blinn = _hemisphere(theta_light, exponent, exponents_blinn)
    norm = float(np.sum(weight * phong ** 2))
    return {m: math.sqrt(float(np.sum(weight * (blinn[m] - phong) ** 2)) / norm) for m in exponents_blinn}


def _half_width(x, y) -> float:
    """The width (in x's units) of the region where y is at least half its peak."""
    above = x[y >= 0.5 * y.max()]
    return float(above.max() - above.min())


def _mark_directions(ax, angle: float) -> None:
    """The plane-of-incidence plot's directions: N at 0, the light L at −θ, its mirror direction R at +θ (where
    Phong's lobe peaks): the highlight is seen on the side of N away from the light."""
    marks = ((-angle, "L (light)", "#d08000", "right"), (0.0, "N", "0.4", "center"),
             (angle, "R (mirror)", "#1f77b4", "left"))
    for at, name, colour, align in marks:
        ax.axvline(at, color=colour, lw=1.0, ls="-.", alpha=0.8)
        ax.text(at, 1.02, f"{name} {at:+g}°" if at else name, transform=ax.get_xaxis_transform(), ha=align,
                va="bottom", fontsize=7, color=colour)


def blinn_match(png: Path, exponent: float, angles=(20.0, 80.0)) -> dict:
    """Phong's lobe and Blinn-Phong's with n′ = 4n and with the best-fitting n′ (over the hemisphere), for a
    light near the normal and a grazing one, in the two slices of the hemisphere through R: the plane of
    incidence (top) and across it (bottom). Returns {angle: {"best", "ratio", "peak_shift", "error_4n",
    "error_best", "width": {slice: {curve: half-peak width}}}}."""
    plt = pyplot()
    fig, axes = plt.subplots(2, len(angles), figsize=(5.0 * len(angles), 5.6), squeeze=False)
    out = {}
    for column, angle in enumerate(angles):
        best = lobe_fit(angle, exponent)
        error = lobe_error(angle, exponent, (4 * exponent, best))
        widths = {}
        for row, (name, lobes) in enumerate((("plane of incidence", _lobes), ("across it, through R", _across))):
            ax = axes[row][column]
            view, phong, blinn = lobes(angle, exponent, (4 * exponent, best))
            curves = {"phong": phong, "4n": blinn[4 * exponent], "best": blinn[best]}
            widths[name] = {k: _half_width(view, y) for k, y in curves.items()}
            if row == 0:
                out[angle] = {"best": best, "ratio": best / exponent, "error_4n": error[4 * exponent],
                              "error_best": error[best], "light_at": -angle, "mirror_at": angle,
                              "phong_peak_at": float(view[np.argmax(phong)]),
                              "peak_shift": float(view[np.argmax(blinn[4 * exponent])] - view[np.argmax(phong)])}
                _mark_directions(ax, angle)
            ax.plot(view, phong, lw=2, label=f"Phong, n = {exponent:g}")
            ax.plot(view, curves["4n"], "--", lw=2, label=f"Blinn, n′ = 4n = {4 * exponent:g}")
            ax.plot(view, curves["best"], ":", lw=2, label=f"Blinn, best n′ = {best:.0f} ({best / exponent:.1f} n)")
            what = ("view angle from N, + on the mirror side\n(the light is on the − side)" if row == 0 else
                    "view angle from R, across the plane")
            ax.set_xlabel(f"{what} (degrees); light at {angle:g}°", fontsize=9)
            ax.set_ylabel(f"lobe: {name}", fontsize=8)
            ax.legend(fontsize=7)
            ax.grid(True, alpha=0.3)
        axes[0][column].set_title(f"light at {angle:g}° from N: hemisphere RMS error 4n {100 * error[4 * exponent]:.0f} %, "
                                  f"best {100 * error[best]:.0f} %", fontsize=9, pad=14)
        out[angle]["width"] = widths
    fig.tight_layout()
    save(fig, png)
    return out


def spot(png: Path, exponents, cutoff_deg: float = 90.0) -> dict:
    """Left: the cone of a spotlight with its axis and the angle φ; right: cos^e φ for each exponent e
    with its half-intensity angle, φ½ = arccos(0.5^(1/e)); returns {e: φ½ in degrees}."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    half = {e: math.degrees(math.acos(0.5 ** (1.0 / e))) for e in exponents}
    a.plot([0], [0], "o", color="#d08000", ms=10)
    a.annotate("", (0, -2.0), (0, 0), arrowprops=dict(arrowstyle="->", lw=1.5))
    a.text(-0.05, -2.12, "axis", fontsize=8, ha="right", va="top")
    for row, (e, phi) in enumerate(sorted(half.items(), key=lambda item: item[1])):
        x = 2.0 * math.tan(math.radians(phi))
        a.plot([0, -x], [0, -2.0], color="0.5", lw=0.8)
        a.plot([0, x], [0, -2.0], color="0.5", lw=0.8)
        # one row per cone, the narrowest on top: labels of neighbouring cones never share a line
        a.plot([x, x], [-2.0, -2.12 - 0.24 * row], color="0.8", lw=0.6)
        a.text(x, -2.12 - 0.24 * row, f"e={e:g}", fontsize=7, ha="left", va="top")
    widest = math.radians(max(half.values()))
    t = np.linspace(-math.pi / 2, -math.pi / 2 + widest, 30)
    a.plot(0.7 * np.cos(t), 0.7 * np.sin(t), color="#d08000", lw=1)       # φ: from the axis to a cone's edge
    a.text(0.75 * math.cos(-math.pi / 2 + widest / 2) + 0.05, 0.75 * math.sin(-math.pi / 2 + widest / 2), "φ",
           fontsize=12, color="#d08000")
    a.set_title("cone at half intensity, φ½ = arccos(0.5^(1/e))", fontsize=9)
    a.set_aspect("equal")
    a.axis("off")
    phi = np.linspace(0, 90, 300)
    for e in exponents:
        b.plot(phi, np.cos(np.radians(phi)) ** e, lw=2, label=f"e = {e:g} (φ½ = {half[e]:.1f}°)")
    b.axhline(0.5, color="0.6", ls=":")
    b.set_xlabel("angle φ from the spot's axis (degrees)", fontsize=9)
    b.set_ylabel("I(φ) / I₀ = cos^e φ", fontsize=9)
    b.legend(fontsize=8)
    b.grid(True, alpha=0.3)
    save(fig, png)
    return half


def inverse_square(png: Path, distances) -> dict:
    """The light of a point source crossing spheres of radius d: the same power over 4πd², so the
    irradiance is I/d²; drawn as circles with the share of a unit patch each receives."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.plot([0], [0], "o", color="#d08000", ms=10)
    d0 = distances[0]
    out = {}
    top = max(distances)
    for i, d in enumerate(sorted(distances)):     # whole circles; the labels in a column right of them, with leaders
        ax.add_patch(pyplot().Circle((0, 0), d, fill=False, color="0.4", lw=1))
        out[d] = (d0 / d) ** 2
        y = top * (0.75 - 0.5 * i)
        ax.plot([d * math.cos(math.radians(30 - 20 * i)), 1.15 * top], [d * math.sin(math.radians(30 - 20 * i)), y],
                color="0.75", lw=0.7)
        ax.text(1.17 * top, y, f"d = {d:g}: E = {out[d]:.3g} E₀", fontsize=8, ha="left", va="center")
    lim = 1.05 * top
    ax.set_xlim(-lim, 1.9 * top)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("one point light: the same power through each sphere of area 4πd²", fontsize=9)
    save(fig, png)
    return out


RAYS_EYE, RAYS_LIGHT = (0.0, 1.5), (3.7, 2.6)
RAYS_HITS = ((1.5, 0.0), (3.0, 0.0))      # the lit point, the shadowed point
OCCLUDER_AT, OCCLUDER_RADIUS = 0.55, 0.25  # the occluder's centre: this far along the shadowed point's shadow ray


def ray_casting_geometry() -> dict:
    """The ray-casting panel's geometry: each shadow ray leaves its hit point toward the light; the occluder
    sits on the second one, which stops where it enters the occluder."""
    light = np.array(RAYS_LIGHT)
    rays = []
    for i, hit in enumerate(map(np.array, RAYS_HITS)):
        d = light - hit
        if i == 0:
            rays.append({"from": hit, "to": light, "blocked": False})
            continue
        centre = hit + OCCLUDER_AT * d
        stop = OCCLUDER_AT - OCCLUDER_RADIUS / np.linalg.norm(d)      # the ray meets the occluder's near side
        rays.append({"from": hit, "to": hit + stop * d, "blocked": True})
    return {"eye": np.array(RAYS_EYE), "light": light, "shadow_rays": rays,
            "occluder": (hit + OCCLUDER_AT * (light - hit), OCCLUDER_RADIUS)}


def rays(png: Path) -> dict:
    """Left: ray casting — the eye ray to the first hit, and one shadow ray to the light (blocked or not).
    Right: Whitted — at glass the reflected and the refracted ray both continue (Snell: n₁ sin θ₁ = n₂ sin θ₂).
    Returns the ray-casting panel's geometry (:func:`ray_casting_geometry`)."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 3.4))
    for ax in (a, b):
        ax.plot([-0.2, 4.2], [0, 0], color="0.3", lw=2)
        ax.plot(*RAYS_EYE, "s", color="0.2", ms=8)
        ax.text(RAYS_EYE[0], RAYS_EYE[1] + 0.2, "eye", fontsize=8, ha="center")
        ax.plot(*RAYS_LIGHT, "o", color="#d08000", ms=10)
        ax.text(RAYS_LIGHT[0], RAYS_LIGHT[1] + 0.2, "light", fontsize=8, ha="center")
        ax.set_aspect("equal")
        ax.axis("off")
    g = ray_casting_geometry()
    lit, shadowed = g["shadow_rays"]
    a.annotate("", lit["from"], RAYS_EYE, arrowprops=dict(arrowstyle="->", lw=1.5, color="#2060c0"))
    a.text(0.55, 0.9, "eye ray", fontsize=8, color="#2060c0")
    a.plot(*zip(lit["from"], lit["to"]), "--", color="#d08000", lw=1.2)
    a.text(2.3, 1.45, "shadow ray:\nlit", fontsize=8, color="#d08000", ha="right")
    centre, radius = g["occluder"]
    a.add_patch(pyplot().Circle(tuple(centre), radius, color="0.75"))
    a.annotate("", shadowed["from"], RAYS_EYE, arrowprops=dict(arrowstyle="->", lw=1, color="#2060c0", alpha=0.5))
    a.plot(*zip(shadowed["from"], shadowed["to"]), "--", color="0.4", lw=1.2)
    a.plot(*zip(shadowed["to"], g["light"]), ":", color="0.75", lw=1)       # the rest of the way, not reached
    a.plot(*shadowed["to"], "x", color="0.2", ms=6)
    a.text(3.3, 0.45, "shadow ray:\nblocked", fontsize=8, color="0.3")
    a.text(centre[0] + radius + 0.08, centre[1] - 0.1, "occluder:\nshadow", fontsize=7)
    a.set_title("ray casting: one eye ray, one shadow ray per light", fontsize=9, pad=22)
    # Whitted at a glass slab surface (y = 0): incidence 45°, n = 1.5
    b.fill_between([-0.2, 4.2], [0, 0], [-1.6, -1.6], color="#cfe3f5")
    hit = np.array([1.5, 0.0])
    b.annotate("", hit, (0, 1.5), arrowprops=dict(arrowstyle="->", lw=1.5, color="#2060c0"))
    t1 = math.radians(45.0)
    t2 = math.asin(math.sin(t1) / 1.5)
    b.annotate("", (hit[0] + 1.5, 1.5), hit, arrowprops=dict(arrowstyle="->", lw=1.5, color="#c03030"))
    b.text(2.4, 0.8, "reflected (F)", fontsize=8, color="#c03030")
    end = hit + 1.1 * np.array([math.sin(t2), -math.cos(t2)])
    b.annotate("", end, hit, arrowprops=dict(arrowstyle="->", lw=1.5, color="#208040"))
    b.text(end[0] + 0.1, end[1] + 0.2, "refracted (1 − F)", fontsize=8, color="#208040")
    b.plot([hit[0], 3.7], [0, 2.6], "--", color="#d08000", lw=1)
    b.text(-0.1, -1.5, f"glass n = 1.5: θ₁ = 45°, θ₂ = {math.degrees(t2):.1f}°", fontsize=8)
    b.set_title("Whitted: both rays at glass, each traced on to its own hits", fontsize=9, pad=22)
    save(fig, png)
    return g
