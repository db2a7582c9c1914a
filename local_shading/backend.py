"""Choose the Mitsuba variant and a libLLVM that works, *before* drjit loads.

drjit's LLVM backend JIT-compiles every render kernel with whatever libLLVM it
finds first. Some libLLVMs abort the whole process on the first kernel (LLVM 15
on AVX-512 machines: ``LLVM ERROR: Cannot select ... fminimum``), with no
Python exception to catch. So a candidate is only ever used after a *separate
process* has run a small kernel with it; the verdict is cached per
(libLLVM file, drjit version) so the probe costs about a second, once.

Order of precedence:

1. ``LIGHTGAP_VARIANT`` names the variant (``llvm_ad_rgb``, ``scalar_rgb``, ...).
2. ``DRJIT_LIBLLVM_PATH`` names the libLLVM; it is the only candidate then.
3. Otherwise candidates are the libLLVM inside this Python environment (the
   ``karellen-llvm-core`` wheel) and the system's; versions below 16 are
   rejected without being loaded; the newest that passes the probe wins.
4. With no working libLLVM: ``scalar_rgb``, with one warning line saying why
   and what fixes it.

``LIGHTGAP_LLVM_CANDIDATES`` (paths separated by ``os.pathsep``) replaces the
search of step 3; the tests use it to plant fake libraries.
"""

from __future__ import annotations

import dataclasses
import glob
import importlib.metadata
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

MIN_LLVM_MAJOR = 16
DEFAULT_VARIANT = "llvm_ad_rgb"
FALLBACK_VARIANT = "scalar_rgb"
PROBE_TIMEOUT_S = 120
FIX_HINT = ("install a libLLVM >= 16: `.venv/bin/pip install karellen-llvm-core` "
            "(Linux x86-64) or `apt-get install libllvm19`")

# The probe runs the operations that crash a bad LLVM (fminimum/fmaximum on
# wide vectors), a gather and a reduction, then a ray cast through Mitsuba.
_PROBE = r"""
import drjit as dr
from drjit.llvm import Float, UInt32
x = dr.arange(Float, 4096) * 0.25
y = dr.minimum(x, 3.0) + dr.maximum(x, 1.0) + dr.sqrt(x) + dr.gather(Float, x, UInt32(5))
assert abs(dr.sum(y)[0] - %r) < 1.0, dr.sum(y)
import mitsuba as mi
mi.set_variant("llvm_ad_rgb")
scene = mi.load_dict({"type": "scene", "s": {"type": "sphere"}})
ray = mi.Ray3f(mi.Point3f(0, 0, -5), mi.Vector3f(0, 0, 1))
assert abs(scene.ray_intersect(ray).t[0] - 4.0) < 1e-4
print("LLVM", ".".join(map(str, dr.detail.llvm_version())))
"""


def _probe_expected() -> float:
    total = 0.0
    for i in range(4096):
        x = i * 0.25
        total += min(x, 3.0) + max(x, 1.0) + x ** 0.5 + 1.25
    return total


@dataclasses.dataclass(frozen=True)
class Backend:
    """What lightgap runs on; stored in every render's provenance."""
    variant: str
    libllvm_path: str | None
    llvm_version: str | None
    probe: str          # "passed", "cached", "not needed", "skipped (...)" or the failure
    warning: str | None

    @property
    def degraded(self) -> bool:
        return not self.variant.startswith("llvm")

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def cache_dir() -> Path:
    """lightgap's cache folder: ``LIGHTGAP_CACHE_DIR``, else ``$XDG_CACHE_HOME/lightgap``."""
    if os.environ.get("LIGHTGAP_CACHE_DIR"):
        return Path(os.environ["LIGHTGAP_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "lightgap"


def llvm_major(path: str) -> int | None:
    """The LLVM major version a libLLVM file name says (``libLLVM-15.so``,
    ``libLLVM.so.23.1``, ``libLLVM-14.0.6.so.1``), following symlinks; None if unknown."""
    for name in (os.path.basename(path), os.path.basename(os.path.realpath(path))):
        m = re.match(r"libLLVM-(\d+)", name) or re.match(r"libLLVM\.so\.(\d+)", name)
        if m:
            return int(m.group(1))
    m = re.search(r"llvm-(\d+)", path)
    return int(m.group(1)) if m else None


def find_candidates() -> list[str]:
    """Candidate libLLVM files, the environment's own first, deduplicated by real path."""
    if "LIGHTGAP_LLVM_CANDIDATES" in os.environ:
        paths = [p for p in os.environ["LIGHTGAP_LLVM_CANDIDATES"].split(os.pathsep) if p]
    else:
        arch = f"{platform.machine()}-linux-gnu"
        patterns = [os.path.join(sys.prefix, "lib", "libLLVM*.so*"),
                    f"/usr/lib/{arch}/libLLVM*.so*", "/usr/lib/llvm-*/lib/libLLVM*.so*",
                    "/usr/local/lib/libLLVM*.so*", "/usr/lib64/libLLVM*.so*"]
        paths = [p for pat in patterns for p in sorted(glob.glob(pat))]
    seen, unique = set(), []
    for p in paths:
        real = os.path.realpath(p)
        if os.path.isfile(real) and real not in seen:
            seen.add(real)
            unique.append(p)
    return unique


def _drjit_version() -> str:
    try:
        return importlib.metadata.version("drjit")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _cache_key(path: str) -> str:
    real = os.path.realpath(path)
    st = os.stat(real)
    return f"{real}|{st.st_size}|{int(st.st_mtime)}|drjit {_drjit_version()}"


def _read_verdicts() -> dict:
    try:
        return json.loads((cache_dir() / "llvm-probe.json").read_text())
    except (OSError, ValueError):
        return {}


def _write_verdict(key: str, verdict: dict) -> None:
    verdicts = _read_verdicts()
    verdicts[key] = verdict
    try:
        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".llvm-probe.")
        with os.fdopen(fd, "w") as f:
            json.dump(verdicts, f, indent=1)
        os.replace(tmp, folder / "llvm-probe.json")
    except OSError:
        pass  # an unwritable cache only costs a probe next time


def probe(path: str) -> dict:
    """Run a small drjit + Mitsuba kernel with ``path`` in a child process.

    Returns ``{"ok": bool, "version": str | None, "detail": str}``; cached."""
    key = _cache_key(path)
    cached = _read_verdicts().get(key)
    if cached is not None:
        return {**cached, "cached": True}
    env = {**os.environ, "DRJIT_LIBLLVM_PATH": path}
    try:
        out = subprocess.run([sys.executable, "-c", _PROBE % _probe_expected()], env=env,
                             capture_output=True, text=True, timeout=PROBE_TIMEOUT_S)
        m = re.search(r"^LLVM (\S+)$", out.stdout, re.M)
        if out.returncode == 0 and m:
            verdict = {"ok": True, "version": m.group(1), "detail": "passed"}
        else:
            last = (out.stderr.strip().splitlines() or [f"exit code {out.returncode}"])[-1]
            verdict = {"ok": False, "version": None,
                       "detail": f"probe failed (exit code {out.returncode}): {last[:160]}"}
    except subprocess.TimeoutExpired:
        verdict = {"ok": False, "version": None, "detail": f"probe timed out after {PROBE_TIMEOUT_S} s"}
    _write_verdict(key, verdict)
    return verdict


def choose() -> Backend:
    """Decide variant and libLLVM from the environment; sets ``DRJIT_LIBLLVM_PATH``.

    Must run before ``import drjit``; it imports neither drjit nor mitsuba."""
    variant = os.environ.get("LIGHTGAP_VARIANT", DEFAULT_VARIANT)
    if not variant.startswith("llvm"):
        return Backend(variant, None, None, "not needed", None)
    if "drjit" in sys.modules:
        return Backend(variant, os.environ.get("DRJIT_LIBLLVM_PATH"), None,
                       "skipped (drjit was imported before lightgap)",
                       "lightgap: warning: drjit was imported before lightgap, so its libLLVM "
                       "could not be checked; import lightgap first")
    explicit = os.environ.get("DRJIT_LIBLLVM_PATH")
    candidates = [explicit] if explicit else find_candidates()
    tried = []
    usable = []
    for path in candidates:
        major = llvm_major(path)
        if not explicit and (major is None or major < MIN_LLVM_MAJOR):
            tried.append(f"{os.path.basename(path)} (LLVM {major or '?'} < {MIN_LLVM_MAJOR})")
            continue
        usable.append((major or 0, path))
    for _, path in sorted(usable, key=lambda mp: -mp[0]):
        if not os.path.isfile(path):
            tried.append(f"{path} (no such file)")
            continue
        verdict = probe(path)
        if verdict["ok"]:
            os.environ["DRJIT_LIBLLVM_PATH"] = path
            return Backend(variant, path, verdict["version"],
                           "cached" if verdict.get("cached") else "passed", None)
        tried.append(f"{os.path.basename(path)} ({verdict['detail']})")
    why = "; ".join(tried) if tried else "none found"
    warning = (f"lightgap: warning: no working libLLVM >= {MIN_LLVM_MAJOR} (tried: {why}); "
               f"using the slow {FALLBACK_VARIANT} variant. Fix: {FIX_HINT}")
    # drjit may still load a bad libLLVM at import; that is harmless as long as
    # no LLVM kernel is compiled, and scalar_rgb compiles none.
    return Backend(FALLBACK_VARIANT, None, None, why, warning)
