"""What a research report was made from, and the one command that makes it again.

Scene files by SHA-256 (a user's XML and every file it loads, :mod:`compare.engine.scenefiles`;
a named scene by its parameters and lightgap's version), each method with every option (the
Mitsuba integrator it stands for, defaults included),
spp per method and scene (the equal-time ones are measured, so the command gives
``--equal-time`` rather than the spp: into the same folder on this machine it reuses the
calibration from memo.json, elsewhere it calibrates again), seeds, machine and versions.
"""

from __future__ import annotations

import os
import platform
import shlex

import drjit as dr

from ..engine import scenefiles
from ..engine.reference import reference_seeds
from ..engine.render import backend_provenance, versions

__all__ = ["collect", "command", "machine", "scene_files"]


def scene_files(scene) -> list[dict]:
    """[{file, sha256}] of a user's XML and what it loads; [] for a named scene."""
    if scene.spec is None or not scene.spec.xml:
        return []
    try:
        found = scenefiles.scene_files(scene.spec.xml, dict(scene.spec.params))
    except scenefiles.Unkeyable as exc:
        return [{"file": scene.entry, "sha256": None, "why": str(exc)}]
    return [{"file": str(path), "sha256": scenefiles._sha256(path)} for _, path in found]


def machine() -> dict:
    return {"host": platform.node(), "machine": platform.machine(), "processor": platform.processor(),
            "cpus": os.cpu_count(), "threads": dr.thread_count(), "system": platform.platform(),
            "python": platform.python_version()}


def command(p, out: str, extra: list | None = None) -> str:
    """The ``lightgap research`` command line that rebuilds this report from the plan ``p``."""
    argv = ["lightgap", "research", "--scenes", ",".join(s.entry for s in p.scenes),
            "--methods", ",".join(m.label for m in p.methods)]
    if p.reference:
        argv += ["--reference", p.reference]
    argv += ["--spp", str(p.spp), "--ref-spp", str(p.ref_spp), "--seed", str(p.seed),
             "--metrics", ",".join(p.metrics), "--epsilon", f"{p.epsilon:g}"]
    params = dict(p.params)
    if "resolution" in params:
        argv += ["--res", str(params.pop("resolution"))]
    for k, v in params.items():
        argv += ["--set", f"{k}={v}"]
    if p.repeats > 1:
        argv += ["--repeats", str(p.repeats)]
    if p.equal_time:
        argv += ["--equal-time", f"{p.equal_time:g}"]
    if p.inset:
        argv += ["--inset", ",".join(map(str, p.inset))]
    argv += list(extra or []) + ["--out", out]
    return shlex.join(argv)


def collect(p, results, out: str, extra: list | None = None) -> dict:
    """Everything above as one dict (``provenance.json`` and the page's provenance section)."""
    scenes = []
    for s in p.scenes:
        entry = {"scene": s.label, "entry": s.entry, "params": dict(s.spec.params) if s.spec else {},
                 "files": scene_files(s), "size": s.size, "error": s.error,
                 "reference": {"label": s.reference.label, "integrator": s.reference.integrator()}
                 if s.reference else None}
        scenes.append(entry)
    spp = {r.scene.label: {m.method.label: m.spp for m in r.measured} for r in results}
    # a reference above the chunk size: per half, its chunks' spp, seeds and workers, and the executor
    chunks = {r.scene.label: r.reference.render.provenance["chunks"] for r in results
              if "chunks" in r.reference.render.provenance}
    return {"command": command(p, out, extra), "scenes": scenes,
            "methods": [{"label": m.label, **m.as_dict(), "integrator": m.integrator()} for m in p.methods],
            "reference": {"method": p.reference or "path (volpath in a medium)", "spp": p.ref_spp},
            "spp": spp, "seeds": {"test": [(p.seed + r) % 2 ** 32 for r in range(p.repeats)],
                                  "reference": list(reference_seeds(p.seed))},
            **({"reference_chunks": chunks} if chunks else {}),
            "equal_time_s": p.equal_time, "machine": machine(), "versions": versions(),
            "backend": backend_provenance()}
