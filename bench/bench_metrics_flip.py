"""Benchmark: the cost of lightgap's FLIP over a bare flip_evaluator call, and of the other default metrics.

Targets (issue 11 §2): our ``flip`` ≤ 1.05 × a bare ``flip_evaluator.evaluate(ref, test, "HDR")``
on the same pair (no overhead of ours: input checks, the exposure range computed from the
reference, the mean), and the rest of the default suite ≤ 0.5 s at 512x512.

Both sides of the FLIP ratio compute the same map: HDR-FLIP at FLIP's own exposures, no
magma colouring. They run in pairs whose order alternates (ours first, then bare first),
so that neither side always follows the other (flip-evaluator runs on OpenMP threads,
which sleep between calls), and the ratio is reported per pair: median, [min, max].
What ours adds is also timed alone. The pair is a path-traced Cornell box and the same
image with noise. The load average before and after is recorded: on a shared machine a
ratio whose spread is wider than its distance from 1 is a tie.
"""

from __future__ import annotations

import os
import statistics

import numpy as np
from harness import repeat, summary, timed

from compare import metrics
from compare.engine.render import render

FLIP_TARGET = 1.05
REST_TARGET_SECONDS = 0.5
REST_RESOLUTION = 512  # the rest of the suite is cheap: always measured at the target's size
NOISE = 0.02           # the test image: the reference plus Gaussian noise of this σ (radiance)


def _pair(resolution: int):
    reference = render("cornell-box", "path", spp=8, resolution=resolution).image
    rng = np.random.default_rng(0)
    test = np.clip(reference + rng.normal(0, NOISE, reference.shape), 0, None).astype(np.float32)
    return reference, test


def alternating(candidate, baseline, pairs: int, warmup: int = 1) -> dict:
    """Time ``candidate`` and ``baseline`` in ``pairs`` pairs, AB then BA then AB ...; ratio per pair."""
    for _ in range(warmup):
        candidate(), baseline()
    a, b = [], []
    for i in range(pairs):
        if i % 2 == 0:
            a.append(timed(candidate))
            b.append(timed(baseline))
        else:
            b.append(timed(baseline))
            a.append(timed(candidate))
    ratios = [x / y for x, y in zip(a, b)]
    return {"candidate": summary(a), "baseline": summary(b), "ratio": statistics.median(ratios),
            "ratio_min": min(ratios), "ratio_max": max(ratios),
            "ratio_of_medians": statistics.median(a) / statistics.median(b), "pairs": pairs}


def flip_ratio(reference, test, pairs: int) -> dict:
    import flip_evaluator
    ours = lambda: metrics.flip(reference, test)                                        # noqa: E731
    bare = lambda: flip_evaluator.evaluate(reference, test, "HDR", applyMagma=False)    # noqa: E731
    result = alternating(ours, bare, pairs)
    # what ours adds to FLIP, timed alone (the ratio above is noisy on a shared machine)
    result["overhead"] = repeat(lambda: (metrics.check_pair(reference, test), metrics.flip_exposures(reference)),
                                times=9)
    exposures = metrics.flip_exposures(reference)
    result["exposures"] = exposures._asdict() if hasattr(exposures, "_asdict") else str(exposures)
    return result


def rest_of_suite(reference, test, times: int) -> dict:
    rest = [name for name in metrics.DEFAULT_METRICS if name != "flip"]
    suite = repeat(lambda: metrics.compute(reference, test, rest), times=times)
    # each metric called alone (so it derives its own sRGB / L*a*b*; compute() shares them)
    alone = {name: repeat(lambda f=metrics.METRICS[name].function: f(reference, test), times=times)["median"]
             for name in rest}
    return {"names": rest, "seconds": suite, "alone": alone}


def run(cfg) -> dict:
    load_before = os.getloadavg()
    flip_resolution = 128 if cfg["quick"] else 512
    # a 5 % target needs more pairs than the render benchmarks: at least 12, alternating
    flip_pairs = max(12, 4 * cfg["pairs"]) if cfg["quick"] else max(10, 2 * cfg["pairs"])
    flip = flip_ratio(*_pair(flip_resolution), pairs=flip_pairs)
    reference, test = _pair(REST_RESOLUTION)
    rest = rest_of_suite(reference, test, times=5 if cfg["quick"] else 9)
    rest_small = rest_of_suite(*_pair(128), times=5)["seconds"]
    return {"flip_resolution": flip_resolution, "flip": flip, "rest": rest, "rest_128": rest_small,
            "load": {"before": load_before, "after": os.getloadavg()}}


def markdown(result, cfg):
    f, r = result["flip"], result["rest"]
    s = r["seconds"]
    flip_size = f"{result['flip_resolution']}x{result['flip_resolution']}"
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    rows = [f"| our flip / bare flip_evaluator.evaluate (HDR), {flip_size} | ≤ {FLIP_TARGET} | {f['ratio']:.3f} | "
            f"{verdict(f['ratio'] <= FLIP_TARGET)} |",
            f"| default suite without flip ({', '.join(r['names'])}), {REST_RESOLUTION}x{REST_RESOLUTION} | "
            f"≤ {REST_TARGET_SECONDS} s | {s['median']:.3f} s | {verdict(s['median'] <= REST_TARGET_SECONDS)} |"]
    load = result["load"]
    details = ["### FLIP's cost and the rest of the default suite", "",
               f"- load average (1, 5, 15 min) before {_load(load['before'])}, after {_load(load['after'])}",
               f"- flip at {flip_size}: ours {_fmt(f['candidate'])} vs bare {_fmt(f['baseline'])}; ratio per pair "
               f"{f['ratio']:.3f} [{f['ratio_min']:.3f}, {f['ratio_max']:.3f}] over {f['pairs']} pairs of "
               f"alternating order; ratio of the medians {f['ratio_of_medians']:.3f}",
               f"- of which ours alone (input checks and the exposure range): {_fmt(f['overhead'], 'ms')}",
               f"- exposures (from the reference, the same for every test of it): {f['exposures']}",
               f"- the rest of the default suite at {REST_RESOLUTION}x{REST_RESOLUTION}: {_fmt(s)} "
               f"(at 128x128: {_fmt(result['rest_128'], 'ms')}); each metric alone (median):",
               "", "| metric | alone |", "|---|---|"]
    details += [f"| {name} | {seconds * 1e3:.1f} ms |" for name, seconds in r["alone"].items()]
    details += ["", "(Alone, PSNR and SSIM each encode both images to sRGB and ΔE2000 converts both to "
                "L*a*b*; in the suite each image is encoded and converted once.)"]
    return rows, details


def _load(triple):
    return ", ".join(f"{x:.2f}" for x in triple)


def _fmt(s, unit="s"):
    scale = 1e3 if unit == "ms" else 1
    return f"{s['median'] * scale:.3f} {unit} [{s['min'] * scale:.3f}, {s['max'] * scale:.3f}]"
