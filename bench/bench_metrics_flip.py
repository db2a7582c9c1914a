"""Benchmark: the cost of lightgap's FLIP over a bare flip_evaluator call, and of the other default metrics.

Targets (issue 11 §2): our ``flip`` ≤ 1.05 × a bare ``flip_evaluator.evaluate(ref, test, "HDR")``
on the same 512x512 pair (no overhead of ours: input checks, the exposure range computed
from the reference, the mean), and the rest of the default suite ≤ 0.5 s at 512x512.
Both sides of the FLIP ratio compute the same map: HDR-FLIP at FLIP's own exposures, no
magma colouring. The pair is a path-traced Cornell box and the same image with noise.
"""

from __future__ import annotations

import numpy as np

from compare import metrics
from compare.render import render
from harness import interleaved, repeat

FLIP_TARGET = 1.05
REST_TARGET_SECONDS = 0.5
NOISE = 0.02           # the test image: the reference plus Gaussian noise of this σ (radiance)


def _pair(resolution: int):
    reference = render("cornell-box", "path", spp=8, resolution=resolution).image
    rng = np.random.default_rng(0)
    test = np.clip(reference + rng.normal(0, NOISE, reference.shape), 0, None).astype(np.float32)
    return reference, test


def run(cfg) -> dict:
    import flip_evaluator
    resolution = 128 if cfg["quick"] else 512
    reference, test = _pair(resolution)
    ours = lambda: metrics.flip(reference, test)                                        # noqa: E731
    bare = lambda: flip_evaluator.evaluate(reference, test, "HDR", applyMagma=False)    # noqa: E731
    flip_timing = interleaved(ours, bare, pairs=cfg["pairs"])
    rest = [name for name in metrics.DEFAULT_METRICS if name != "flip"]
    rest_timing = repeat(lambda: metrics.compute(reference, test, rest), times=3)
    exposures = metrics.flip_exposures(reference)
    # what ours adds to FLIP, timed alone (the ratio above is noisy on a shared machine)
    overhead = repeat(lambda: (metrics.check_pair(reference, test), metrics.flip_exposures(reference)), times=5)
    return {"resolution": resolution, "flip": flip_timing, "rest": rest, "rest_seconds": rest_timing,
            "overhead_seconds": overhead,
            "exposures": exposures._asdict() if hasattr(exposures, "_asdict") else str(exposures)}


def markdown(result, cfg):
    f, r = result["flip"], result["rest_seconds"]
    size = f"{result['resolution']}x{result['resolution']}"
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    rows = [f"| our flip / bare flip_evaluator.evaluate (HDR), {size} | ≤ {FLIP_TARGET} | {f['ratio']:.3f} | "
            f"{verdict(f['ratio'] <= FLIP_TARGET)} |",
            f"| default suite without flip ({', '.join(result['rest'])}), {size} | ≤ {REST_TARGET_SECONDS} s | "
            f"{r['median']:.3f} s | {verdict(r['median'] <= REST_TARGET_SECONDS)} |"]
    e = result["exposures"]
    details = ["### FLIP's cost and the rest of the default suite", "",
               f"- flip: ours {_fmt(f['candidate'])} vs bare {_fmt(f['baseline'])}; ratio {f['ratio']:.3f} "
               f"[{f['ratio_min']:.3f}, {f['ratio_max']:.3f}] over {f['pairs']} interleaved pairs",
               f"- of which ours alone (input checks and the exposure range): {_fmt(result['overhead_seconds'])}",
               f"- exposures (from the reference, the same for every test of it): {e}",
               f"- the rest of the default suite: {_fmt(r)}"]
    return rows, details


def _fmt(s):
    return f"{s['median']:.3f} s [{s['min']:.3f}, {s['max']:.3f}]"
