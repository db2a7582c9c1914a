"""Benchmark: lightgap's CIEDE2000 (compare/metrics/ciede2000.py) against colour-science's.

The module exists for speed only, so it is kept while this ratio says it is worth its lines
(target: at least 1.9x faster, i.e. ours / colour's ≤ 1 / 1.9). Two ratios, at 256x256 and 512x512:

- *pipeline*: linear sRGB pair → ΔE00 map, ours ``delta_e2000(lab_planes(r), lab_planes(t))`` against
  ``colour.difference.delta_E_CIE2000(XYZ_to_Lab(RGB_to_XYZ(clip(r), "sRGB")), ...)``, what the metric does;
- *formula*: from L*a*b* already computed, ``delta_e2000`` against ``delta_E_CIE2000`` alone.

The pair is a path-traced Cornell box and the same image with Gaussian noise (so hues and
achromatic pixels both occur). Ours and colour's run interleaved in one process after a
warm-up (harness.interleaved); the ratio is per pair, median [min, max]. The largest
difference between the two maps is reported beside it. The load average before and after is
recorded: on a shared machine a ratio whose spread is wider than its distance from the target is a tie.
"""

from __future__ import annotations

import os

import numpy as np
from harness import interleaved

from compare.engine.render import render
from compare.metrics import ciede2000

TARGET_SPEEDUP = 1.9       # below this the module is not worth its 190 lines: use colour-science
RESOLUTIONS = (256, 512)
NOISE = 0.02               # σ of the Gaussian noise added to the test image (radiance)


def _pair(resolution: int):
    reference = render("cornell-box", "path", spp=4, resolution=resolution).image
    rng = np.random.default_rng(0)
    test = np.clip(reference + rng.normal(0, NOISE, reference.shape), 0, None).astype(np.float32)
    return reference, test


def _colour_lab(image):
    import colour     # heavy (colour-science): only the baseline needs it
    return colour.XYZ_to_Lab(colour.RGB_to_XYZ(np.clip(np.asarray(image, np.float64), 0, 1), "sRGB"))


def _one_size(resolution: int, pairs: int) -> dict:
    import colour     # heavy (colour-science): only the baseline needs it
    reference, test = _pair(resolution)
    ours_pipeline = lambda: ciede2000.delta_e2000(ciede2000.lab_planes(reference),    # noqa: E731
                                                  ciede2000.lab_planes(test))
    colour_pipeline = lambda: colour.difference.delta_E_CIE2000(_colour_lab(reference),  # noqa: E731
                                                                _colour_lab(test))
    lab_r, lab_t = ciede2000.lab_planes(reference), ciede2000.lab_planes(test)
    lab_r_last, lab_t_last = np.moveaxis(lab_r, 0, -1).copy(), np.moveaxis(lab_t, 0, -1).copy()
    ours_formula = lambda: ciede2000.delta_e2000(lab_r, lab_t)                               # noqa: E731
    colour_formula = lambda: colour.difference.delta_E_CIE2000(lab_r_last, lab_t_last)       # noqa: E731
    difference = float(np.max(np.abs(ours_pipeline() - colour_pipeline())))
    return {"pipeline": interleaved(ours_pipeline, colour_pipeline, pairs=pairs),
            "formula": interleaved(ours_formula, colour_formula, pairs=pairs),
            "max_difference": difference}


def run(cfg) -> dict:
    load_before = os.getloadavg()
    pairs = max(7, 2 * cfg["pairs"])          # cheap calls, and a ratio to state: more pairs than a render
    sizes = {str(n): _one_size(n, pairs) for n in RESOLUTIONS}
    return {"sizes": sizes, "load": {"before": load_before, "after": os.getloadavg()}}


def speedup(timing: dict) -> float:
    """colour's time over ours (the ratio is ours / colour's)."""
    return 1.0 / timing["ratio"]


def markdown(result, cfg):
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    rows, details = [], ["### CIEDE2000: ours against colour-science's delta_E_CIE2000", "",
                         f"- load average (1, 5, 15 min) before {_load(result['load']['before'])}, "
                         f"after {_load(result['load']['after'])}"]
    for size, r in result["sizes"].items():
        p, f = r["pipeline"], r["formula"]
        rows.append(f"| CIEDE2000 map (sRGB → ΔE00), colour / ours, {size}x{size} | ≥ {TARGET_SPEEDUP} | "
                    f"{speedup(p):.2f} | {verdict(speedup(p) >= TARGET_SPEEDUP)} |")
        details += [f"- {size}x{size}, sRGB → ΔE00: ours {_fmt(p['candidate'])} vs colour {_fmt(p['baseline'])}; "
                    f"colour / ours {speedup(p):.2f} [{1 / p['ratio_max']:.2f}, {1 / p['ratio_min']:.2f}] "
                    f"over {p['pairs']} pairs",
                    f"- {size}x{size}, L*a*b* → ΔE00 only: ours {_fmt(f['candidate'])} vs colour "
                    f"{_fmt(f['baseline'])}; colour / ours {speedup(f):.2f} "
                    f"[{1 / f['ratio_max']:.2f}, {1 / f['ratio_min']:.2f}]",
                    f"- {size}x{size}: largest |ΔE ours − ΔE colour| {r['max_difference']:.1e}"]
    return rows, details


def _load(triple):
    return ", ".join(f"{x:.2f}" for x in triple)


def _fmt(s):
    return f"{s['median'] * 1e3:.1f} ms [{s['min'] * 1e3:.1f}, {s['max'] * 1e3:.1f}]"


if __name__ == "__main__":          # QUICK alone: PYTHONPATH=. python bench/bench_ciede2000.py
    import json
    import sys
    measured = run({"quick": True, "pairs": 3})
    print(json.dumps(measured, indent=1, default=str))
    print("\n".join(sum(markdown(measured, {}), [])), file=sys.stderr)
