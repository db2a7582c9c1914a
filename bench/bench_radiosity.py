"""Radiosity on the diffuse Cornell box (``material=mitsuba``): accuracy against path, the form factors'
noise against the discretisation, the whole solve's time, and error vs patches for uniform vs adaptive meshes.

The reference is ``path`` at ``REF_SPP`` (two seeds: half their relMSE is the reference's own noise),
cached as .npy under ``$LIGHTGAP_BENCH_CACHE`` (default ``~/.cache/lightgap/bench``) because it takes
minutes. Radiosity is displayed at ``DISPLAY_SPP`` (the display only casts camera rays: cheap).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import mitsuba as mi
import numpy as np

import global_shading  # noqa: F401
import mitsuba_scenes
from global_shading.radiosity import pipeline, study
from harness import load_average  # noqa: E402  (bench/ is on sys.path: run.py, or python bench/X.py)

DISPLAY_SPP = 64


def _settings(cfg):
    quick = cfg["quick"]
    return {"res": 64 if quick else 256, "ref_spp": 16384 if quick else 4096,
            "uniform": (600, 1200, 2400, 3600), "adaptive": (600,)}


def _scene(res):
    return mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=res, material="mitsuba"))


def reference(res, spp, seed):
    cache = Path(os.environ.get("LIGHTGAP_BENCH_CACHE", Path.home() / ".cache" / "lightgap" / "bench"))
    path = cache / f"cornell-mitsuba-path-{res}-{spp}-{seed}.npy"
    if not path.exists():
        cache.mkdir(parents=True, exist_ok=True)
        image = mi.render(_scene(res), integrator=mi.load_dict({"type": "path"}), spp=spp, seed=seed)
        np.save(path, np.array(image, dtype=np.float64)[:, :, :3])
    return np.load(path)


def accuracy(scene, ref, ref_other):
    """The default method: relMSE against path, its noise (two seeds), the reference's noise, times."""
    result = study.noise_and_discretisation(scene, ref, {}, seeds=(0, 1), spp=DISPLAY_SPP)
    start = time.perf_counter()
    solution = pipeline.solve(scene, 2)         # a third seed: the whole solve, timed alone
    result["solve_s"] = time.perf_counter() - start
    result["parts"] = solution.seconds
    result["passes"] = [p["patches"] for p in solution.passes]
    result["reference_noise"] = study.relmse(ref, ref_other) / 2
    return result


def patch_curve(scene, ref, settings):
    rows = study.patch_study(scene, ref, counts=settings["uniform"], adaptive_counts=settings["adaptive"],
                             spp=DISPLAY_SPP)
    rows += study.patch_study(scene, ref, counts=(), adaptive_counts=settings["adaptive"],
                              options={"display": "flat"}, spp=DISPLAY_SPP)
    rows[-1]["mesh"] = "adaptive, flat"
    match = study.patches_to_match([r for r in rows if r["mesh"] in ("uniform", "adaptive")])
    return {"rows": rows, "match": match}


def run(cfg):
    settings = _settings(cfg)
    scene = _scene(settings["res"])
    ref = reference(settings["res"], settings["ref_spp"], 1)
    ref_other = reference(settings["res"], settings["ref_spp"], 2)
    pipeline.solve(scene, patches=200, adaptive=0)     # kernels compiled once
    return {"settings": settings, "uptime": load_average(), "accuracy": accuracy(scene, ref, ref_other),
            "curve": patch_curve(scene, ref, settings)}




def markdown(result, cfg):
    s, a, c = result["settings"], result["accuracy"], result["curve"]
    ok = lambda flag: "met" if flag else "**missed**"   # noqa: E731
    error = float(np.mean(a["relmse"]))
    rows = [
        f"| radiosity default, diffuse cornell-box {s['res']}²: relMSE vs path {s['ref_spp']} spp | ≤ 0.005 | "
        f"{error:.4f} | {ok(error <= 0.005)} |",
        f"| radiosity: whole default solve ({a['patches']} patches after {len(a['passes']) - 1} adaptive passes) "
        f"| ≤ 10 s | {a['solve_s']:.2f} s | {ok(a['solve_s'] <= 10)} |",
        f"| radiosity: uniform patches for the adaptive mesh's error / adaptive patches | > 1 | "
        f"{c['match']['ratio']:.2f} | {ok(c['match']['ratio'] > 1)} |",
    ]
    lines = [
        "### Radiosity (diffuse cornell-box, material=mitsuba)", "",
        f"- load average while measured: {result['uptime']} (2 cores)",
        f"- default solve: relMSE vs path {a['relmse'][0]:.4f} / {a['relmse'][1]:.4f} (form-factor seeds 0 / 1; "
        f"ε = {study.EPSILON}); form factors' noise (relMSE between the two / 2) {a['noise']:.1e}; "
        f"reference's own noise (two path seeds, relMSE / 2) {a['reference_noise']:.1e}; "
        f"patches per pass {a['passes']}; solve {a['solve_s']:.2f} s: "
        + ", ".join(f"{k} {v:.2f} s" for k, v in a["parts"].items()),
        "", "| mesh | patches asked | patches (per pass) | solve s | relMSE |", "|---|---|---|---|---|",
    ]
    for r in c["rows"]:
        lines.append(f"| {r['mesh']} | {r['patches_asked']} | {r['passes']} | {r['seconds']:.2f} | "
                     f"{r['relmse']:.4f} |")
    m = c["match"]
    lines += ["", f"Adaptive mesh: {m['adaptive_patches']} patches reach relMSE {m['adaptive_relmse']:.4f}; a "
              f"uniform mesh needs about {m['uniform_patches_for_that_error']:.0f} for that (log-log "
              f"interpolation over the uniform rows): ratio {m['ratio']:.2f}."]
    return rows, lines


if __name__ == "__main__":
    import sys
    config = {"quick": "--full" not in sys.argv}
    out = run(config)
    print("\n".join(markdown(out, config)[0] + [""] + markdown(out, config)[1]))
    print(f"(settings {out['settings']})")
