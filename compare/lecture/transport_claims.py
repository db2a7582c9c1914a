"""Sentences of section 10 that judge the equal-time images: who wins (or ties), what relMSE says in the caustic
spot and what it misses there, and what relMSE's large values on the door scene mean.

Every sentence is a :class:`.claims.Claim` built from the numbers the figures show: each image's relMSE scaled
to the budget T with its standard error (:func:`.equal_time.errors_at_budget`), and a region's mean against
the reference's (:func:`spot_means`).
"""

from __future__ import annotations

import numpy as np

from .. import metrics
from . import equal_time
from .claims import claim, fmt

__all__ = ["caustic_light_claim", "dim_room_claim", "door_claim", "FIREFLY_SHARE", "relmse_text", "SHORT", "spot_means", "winner_claim",
           "WORST_PIXELS"]

SHORT = {"ptracer": "forward (ptracer)", "path": "backward (path)", "bdpt": "bidirectional (bdpt)"}
WORST_PIXELS = 0.01      # door-ajar: the share of pixels whose relMSE terms are the largest ...
FIREFLY_SHARE = 0.5      # ... holds more than this share of the image's relMSE: fireflies, not a uniform error


def relmse_text(value: float, se: float) -> str:
    """'0.0256 ± 0.0013': a relMSE with its standard error, as the captions and the sentences write it."""
    return f"{fmt(value)} ± {fmt(se, 2)}"


def _pairs(values: dict) -> tuple[dict, dict]:
    """A claim's values back into ({method: relMSE(T)}, {(m1, m2): SE of the difference})."""
    errors = {k.split()[0]: v for k, v in values.items() if k.endswith(" relMSE")}
    pair = {tuple(k.split()[0].split("−")): v for k, v in values.items() if k.endswith(" difference SE")}
    return errors, pair


def winner_claim(scene: str, what: str, winner: tuple, value: dict, se: dict, pair: dict, spp_best: str,
                 spp_top: int, spps: dict, aside: str = ""):
    """The scene's sentence: who wins at equal time, or which methods tie (a difference within
    :data:`.equal_time.TIE_Z` standard errors), from the numbers; honest when the expected winner loses, and
    then followed by ``aside`` (a sentence on what whole-image relMSE does not say)."""
    tied, order = equal_time.ranked(value, pair)
    best = order[0]
    listed = ", ".join(f"{m} {relmse_text(value[m], se[m])}" for m in order)
    values = {**{f"{m} relMSE": value[m] for m in order}, **{f"{m} SE": se[m] for m in order},
              **{f"{a}−{b} difference SE": s for (a, b), s in pair.items()}}
    predicate = lambda v, w=winner: bool(set(equal_time.ranked(*_pairs(v))[0]) & set(w))
    rule = (f"the lowest relMSE at equal time is {' or '.join(winner)}, or ties with it (difference within "
            f"{equal_time.TIE_Z:g} standard errors)")
    if len(tied) > 1:
        gaps = "; ".join(f"{m} − {best} = {relmse_text(value[m] - value[best], pair[tuple(sorted((m, best)))])}"
                         for m in tied[1:])
        outcome = (f"{' and '.join(SHORT[m] for m in tied)} tie at equal time: relMSE {listed} ({gaps}, within "
                   f"{equal_time.TIE_Z:g} standard errors: a difference the noise could make).")
    else:
        second = order[1]
        outcome = (f"{SHORT[best]} wins at equal time: relMSE {listed} (the next, {second}, is worse by "
                   f"{relmse_text(value[second] - value[best], pair[tuple(sorted((second, best)))])}, beyond "
                   f"{equal_time.TIE_Z:g} standard errors).")
    text = f"On {scene} ({what}) {outcome}"
    if set(tied) & set(winner):
        return claim(text, rule, values, predicate)
    expected = " or ".join(SHORT[m] for m in winner)
    runner = min(winner, key=value.get)
    at_spp = (f"at equal spp ({spp_top}) {SHORT[spp_best]} is lowest" +
              (f", so {SHORT[runner]} loses on its cost per sample" if spp_best == runner else ""))
    otherwise = (f"On {scene} ({what}) the expected winner, {expected}, does not win on whole-image relMSE (noise "
                 f"over the whole image, not who finds the light): {outcome[:-1]}; "
                 f"{SHORT[runner]} is {value[runner] / value[best]:.1f}× worse, at {spps[runner]} spp against "
                 f"{spps[best]}; {at_spp}." + (f" {aside}" if aside else ""))
    return claim(f"On {scene} ({what}) {expected} wins at equal time.", rule, values, predicate, otherwise=otherwise)


def dim_room_claim(scene: str, ev: float, share: float, clipped: float):
    """light-gap, door-ajar: the row is shown bright enough to see the room, at the cost of its brightest pixels."""
    return claim(
        f"The {scene} row is shown at {f'{ev:+g}' if ev else '0'} EV so that the dim room shows, not only the light through the gap: "
        f"{100 * share:.1f} % of the reference's pixels, its brightest, clip to white.",
        f"at most {100 * clipped:g} % of the reference's pixels clip at the figure's exposure",
        {"EV": ev, "clipped share": share}, lambda v: v["clipped share"] <= clipped)


def spot_means(reference, images: dict, again: dict, spot) -> dict:
    """{method: (mean luminance over ``spot`` / the reference's, its standard error)}. The error is the render's
    noise, from ``again`` (the same spp, another seed: :func:`.equal_time.paired_error`), over the reference's
    mean there (the reference's own noise, far smaller, is stated at the figure as its relMSE)."""
    y_ref = metrics.luminance(np.asarray(reference, np.float64))
    ref = float(y_ref[spot].mean())
    y = lambda image: metrics.luminance(np.asarray(image, np.float64))
    return {m: (float(y(image)[spot].mean()) / ref, equal_time.paired_error(y(image), y(again[m]), spot) / ref)
            for m, image in images.items()}


def caustic_light_claim(ratio: dict, error: dict):
    """glass-caustic: what relMSE rewards in the spot. Where a method has less than a tenth of the spot's light
    and yet a lower relMSE there than one whose mean is the reference's within its noise, relMSE ranks the
    image that misses the caustic above the one that finds it; the sentence says why."""
    values = {**{f"{m} spot mean / reference": r for m, (r, _) in ratio.items()},
              **{f"{m} spot mean SE": s for m, (_, s) in ratio.items()}, **{f"{m} spot relMSE": e for m, e in error.items()}}
    means = ", ".join(f"{m} {fmt(r)} ± {fmt(s, 2)}" for m, (r, s) in ratio.items())
    relmse = ", ".join(f"{m} {fmt(e)}" for m, e in error.items())

    def rewarded(v):
        found = [m for m in ratio if abs(v[f"{m} spot mean / reference"] - 1) <= equal_time.TIE_Z * v[f"{m} spot mean SE"] + 0.1]
        missed = [m for m in ratio if v[f"{m} spot mean / reference"] < 0.1]
        return [(a, b) for a in missed for b in found if v[f"{a} spot relMSE"] < v[f"{b} spot relMSE"]]
    pairs = rewarded(values)
    a = pairs[0][0] if pairs else "path"
    beaten = [b for m, b in pairs if m == a] or [m for m in ratio if m != a][:1]
    text = (f"relMSE rewards missing the caustic: in the spot, {a} has {100 * ratio[a][0]:.1f} % of the reference's "
            "light and " + " and ".join(f"{b} {100 * ratio[b][0]:.0f} %" for b in beaten) + f", yet {a}'s relMSE "
            f"there is the lower ({fmt(error[a])} against " + " and ".join(fmt(error[b]) for b in beaten) + "). A pixel with no light scores (0 − R)² / (R² + ε) ≈ 1 however bright the caustic, "
            "while a correct but noisy pixel scores its relative variance, which can be far above 1: relMSE "
            "measures noise, not who finds the light. What the lesson is about is the spot's mean against the "
            f"reference's (± its standard error): {means}; relMSE in the spot at T: {relmse}.")
    return claim(text, f"a method with < 10 % of the spot's light has a lower spot relMSE than one whose spot mean "
                       f"is the reference's within {equal_time.TIE_Z:g} standard errors + 10 %", values,
                 lambda v: bool(rewarded(v)),
                 otherwise=(f"relMSE and the spot's light agree in the caustic spot here: spot mean against the "
                            f"reference's (± its standard error) {means}; relMSE in the spot at T: {relmse}."))


def door_claim(scene: str, maps: dict, value: dict, dark: float):
    """door-ajar: what relMSE values in the tens mean. relMSE is a mean of each pixel's squared error relative
    to its own brightness (plus ε); where the reference is dark (``dark``: the share of pixels below √ε in
    luminance) a few bright samples far above their pixel's light (fireflies) dominate it: the
    :data:`WORST_PIXELS` of the pixels hold most of each large relMSE."""
    share = {}
    for m, x in maps.items():
        flat = np.sort(np.asarray(x, np.float64).ravel())[::-1]
        worst = max(1, int(round(WORST_PIXELS * flat.size)))
        share[m] = float(flat[:worst].sum() / flat.sum()) if flat.sum() > 0 else 0.0
    large = [m for m in value if value[m] > 1.0]
    values = {**{f"{m} relMSE": value[m] for m in value}, **{f"{m} worst-pixel share": share[m] for m in value},
              "dark pixels": dark}
    listed = ", ".join(f"{m} {fmt(value[m])} ({100 * share[m]:.0f} %)" for m in value)
    text = (f"What a relMSE of {fmt(max(value.values()))} means: relMSE averages each pixel's squared error over "
            "its own brightness² + ε, so an error ten times a pixel's brightness counts 100. This room is lit only "
            f"through the gap: {100 * dark:.0f} % of its pixels are darker than √ε = 0.1, and a rare bright sample "
            "there (a firefly) counts hugely, so the worst "
            f"{100 * WORST_PIXELS:g} % of the pixels hold most of each large relMSE: relMSE (that 1 % share) "
            f"{listed}.")
    return claim(text, f"every relMSE > 1: its {100 * WORST_PIXELS:g} % largest pixel terms hold > "
                       f"{100 * FIREFLY_SHARE:g} % of it", values,
                 lambda v, ms=tuple(large): bool(ms) and all(v[f"{m} worst-pixel share"] > FIREFLY_SHARE for m in ms),
                 otherwise=(f"On {scene} at this quality: relMSE (in brackets the share its worst "
                            f"{100 * WORST_PIXELS:g} % of the pixels hold) {listed}."))
