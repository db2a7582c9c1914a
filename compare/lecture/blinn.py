"""The caption and claim of §5's Blinn-against-Phong figure, from the numbers of :func:`.diagrams.blinn_match`.

The fit of n′ is over the whole hemisphere of view directions; the figure shows the two slices through R
that tell it apart: the plane of incidence (where Blinn's half angle is exactly α/2, so n′ = 4n matches
at every light angle) and across it (where, at a grazing light, Blinn's lobe is much narrower than
Phong's). The sentences quote the fitted n′/n, the hemisphere errors and the half-peak widths measured.
"""

from __future__ import annotations

from .claims import claim

__all__ = ["ACROSS", "caption", "dry_match", "mirror_side_claim", "PLANE", "the_claim"]

PLANE, ACROSS = "plane of incidence", "across it, through R"


def dry_match(angles=(20.0, 80.0)) -> dict:
    """What the dry pass (which draws nothing) stands in for :func:`.diagrams.blinn_match`'s result."""
    widths = {PLANE: {"phong": 1.0, "4n": 1.0, "best": 1.0}, ACROSS: {"phong": 1.0, "4n": 1.0, "best": 1.0}}
    return {a: {"best": 64.0, "ratio": 4.0, "error_4n": 0.0, "error_best": 0.0, "width": widths, "light_at": -a,
                "mirror_at": a, "phong_peak_at": a} for a in angles}


def _across(m: dict) -> float:
    """Blinn 4n's half-peak width across the plane of incidence, as a share of Phong's."""
    return m["width"][ACROSS]["4n"] / m["width"][ACROSS]["phong"]


def caption(match: dict, near_angle: float = 20.0, grazing_angle: float = 80.0) -> str:
    near, grazing = match[near_angle], match[grazing_angle]
    return (f"n′ is fitted by least squares over every view direction of the hemisphere; the plots show the two "
            f"slices through R. In the top plots the view angle is measured from N, positive on the mirror side: the "
            f"light L is drawn at {near['light_at']:+g}° and {grazing['light_at']:+g}°, its mirror direction R at "
            f"{near['mirror_at']:+g}° and {grazing['mirror_at']:+g}°, and Phong's lobe peaks at "
            f"{near['phong_peak_at']:+.1f}° and {grazing['phong_peak_at']:+.1f}°: the highlight is seen on the "
            f"other side of N from the light. Best n′: {near['ratio']:.1f} n with the light at {near_angle:g}°, "
            f"{grazing['ratio']:.1f} n at {grazing_angle:g}°. Top, the plane of incidence: there the angle between N "
            f"and H is exactly half of α, so n′ = 4n lies on Phong's lobe at every light angle. Bottom, across that "
            f"plane: at {grazing_angle:g}° Blinn's lobe with 4n is {100 * _across(grazing):.0f} % as wide as Phong's "
            f"(half-peak widths {grazing['width'][ACROSS]['4n']:.1f}° and {grazing['width'][ACROSS]['phong']:.1f}°; "
            f"{100 * _across(near):.0f} % at {near_angle:g}°). No single n′ matches both slices: the hemisphere RMS "
            f"error is {100 * grazing['error_4n']:.0f} % with 4n and still {100 * grazing['error_best']:.0f} % with "
            f"the best n′ at {grazing_angle:g}°, against {100 * near['error_4n']:.0f} % at {near_angle:g}°.")


def the_claim(match: dict, near_angle: float = 20.0, grazing_angle: float = 80.0):
    near, grazing = match[near_angle], match[grazing_angle]
    return claim(
        f"Near the normal Blinn-Phong matches Phong with n′ ≈ 4n (measured: {near['ratio']:.1f} n); at a grazing "
        f"light the best n′ is {grazing['ratio']:.1f} n and still misses: Blinn's lobe is narrower across the plane "
        f"of incidence ({100 * _across(grazing):.0f} % of Phong's width with 4n), so the rule fails where the two "
        "differ most.",
        "fitted n′/n at 20° within 3–5, at 80° differs from it by more than 10 %, and 4n's width across the plane "
        "at 80° < 50 % of Phong's",
        {"near": near["ratio"], "grazing": grazing["ratio"], "across width share 80°": _across(grazing),
         "hemisphere error 4n 80°": grazing["error_4n"]},
        lambda v: 3 <= v["near"] <= 5 and abs(v["grazing"] - v["near"]) > 0.1 * v["near"]
        and v["across width share 80°"] < 0.5)


def mirror_side_claim(match: dict):
    """The top plots' sign convention, checked on their own curves: Phong's lobe peaks at R, opposite the light."""
    peaks = {f"peak {a:g}°": m["phong_peak_at"] for a, m in match.items()}
    return claim(
        "In the plane of incidence the highlight peaks at the mirror direction R, on the other side of N from the "
        "light: " + ", ".join(f"{m['phong_peak_at']:+.1f}° for the light at {m['light_at']:+g}°"
                              for m in match.values()) + ".",
        "Phong's plotted lobe peaks within 0.5° of R's marked angle, whose sign is opposite the light's, at "
        "every light angle", {**peaks, **{f"R {a:g}°": m["mirror_at"] for a, m in match.items()},
                              **{f"L {a:g}°": m["light_at"] for a, m in match.items()}},
        lambda v: all(abs(m["phong_peak_at"] - m["mirror_at"]) < 0.5 and m["mirror_at"] * m["light_at"] < 0
                      for m in match.values()))
