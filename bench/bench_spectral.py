"""Benchmark: what wavelength and media cost.

- spectral / RGB time of ``local`` and ``path`` on the Cornell box (expect ~1.5–3×: four wavelengths
  per sample, spectra evaluated instead of RGB triples). The variant is per process, so each side runs
  in a child process of its own (warm-up, then timed renders); the children alternate RGB, spectral,
  RGB, ... and each pair gives one ratio.
- ``local`` on the fog scene / the same scene without its medium (target ≤ 1.1: Beer–Lambert costs one
  exponential per ray when the haze fills the room, no extra rays).
- ``volpath`` / ``path`` on the fog scene (what the participating medium costs the global side).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import mitsuba as mi
import numpy as np

import mitsuba_scenes
from harness import interleaved

FOG_TARGET = 1.1
ROOT = Path(__file__).resolve().parents[1]
_CHILD = r"""
import json, sys, time
sys.path.insert(0, %(root)r)
import local_shading, mitsuba as mi, numpy as np, mitsuba_scenes
scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=%(res)d))
integrator = mi.load_dict({"type": %(method)r})
np.array(mi.render(scene, integrator=integrator, spp=%(spp)d))            # warm-up: compiles
times = []
for seed in range(%(repeats)d):
    start = time.perf_counter()
    np.array(mi.render(scene, integrator=integrator, spp=%(spp)d, seed=seed + 1))
    times.append(time.perf_counter() - start)
print(json.dumps({"variant": mi.variant(), "seconds": sorted(times)[len(times) // 2]}))
"""


def _child(variant: str, method: str, cfg) -> float:
    code = _CHILD % {"root": str(ROOT), "res": cfg["res"], "method": method, "spp": cfg["spp"],
                     "repeats": 5}
    env = {**os.environ, "LIGHTGAP_VARIANT": variant}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(f"{variant} {method}: {out.stderr.strip().splitlines()[-1:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["variant"] == variant, result
    return result["seconds"]


def _spectral_vs_rgb(method: str, cfg) -> dict:
    spectral = "llvm_ad_spectral" if mi.variant().startswith("llvm") else "scalar_spectral"
    rgb = "llvm_ad_rgb" if mi.variant().startswith("llvm") else "scalar_rgb"
    pairs = [(_child(rgb, method, cfg), _child(spectral, method, cfg)) for _ in range(3)]
    ratios = [s / r for r, s in pairs]
    return {"rgb": [r for r, _ in pairs], "spectral": [s for _, s in pairs], "ratio": statistics.median(ratios),
            "ratio_min": min(ratios), "ratio_max": max(ratios), "pairs": len(pairs)}


def _render(scene, integrator, spp, seed=0):
    integ = mi.load_dict(integrator)
    return lambda: np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed))


def run(cfg) -> dict:
    out = {"local": _spectral_vs_rgb("local", cfg), "path": _spectral_vs_rgb("path", cfg)}
    hazy = mitsuba_scenes.build("fog", resolution=cfg["res"])
    clear = dict(hazy)
    clear.pop("haze")
    clear["sensor"] = {k: v for k, v in hazy["sensor"].items() if k != "medium"}
    hazy_scene, clear_scene = mi.load_dict(hazy), mi.load_dict(clear)
    out["fog"] = interleaved(_render(hazy_scene, {"type": "local"}, cfg["spp"]),
                             _render(clear_scene, {"type": "local"}, cfg["spp"]), pairs=cfg["pairs"])
    out["volpath"] = interleaved(_render(hazy_scene, {"type": "volpath"}, cfg["spp"]),
                                 _render(hazy_scene, {"type": "path"}, cfg["spp"]), pairs=cfg["pairs"])
    return out


def markdown(result, cfg):
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    size = f"{cfg['res']}x{cfg['res']}, {cfg['spp']} spp"
    rows = [f"| local with fog / without (fog scene, {size}) | ≤ {FOG_TARGET} | {result['fog']['ratio']:.3f} | "
            f"{verdict(result['fog']['ratio'] <= FOG_TARGET)} |"]
    details = ["### Wavelength and media", ""]
    for method in ("local", "path"):
        r = result[method]
        details.append(f"- {method} on the Cornell box ({size}), spectral / RGB: {r['ratio']:.2f} "
                       f"[{r['ratio_min']:.2f}, {r['ratio_max']:.2f}] over {r['pairs']} pairs of child processes "
                       f"(RGB {statistics.median(r['rgb']):.3f} s, spectral {statistics.median(r['spectral']):.3f} s; "
                       f"expected ~1.5–3×)")
    f, v = result["fog"], result["volpath"]
    details.append(f"- local on the fog scene with its haze / without: {f['ratio']:.3f} "
                   f"[{f['ratio_min']:.3f}, {f['ratio_max']:.3f}] ({f['candidate']['median']:.3f} s vs "
                   f"{f['baseline']['median']:.3f} s)")
    details.append(f"- volpath / path on the fog scene: {v['ratio']:.2f} [{v['ratio_min']:.2f}, {v['ratio_max']:.2f}] "
                   f"({v['candidate']['median']:.3f} s vs {v['baseline']['median']:.3f} s)")
    return rows, details
