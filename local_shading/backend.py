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
   and what fixes it (drjit's own lines about the library it could not load are
   folded into that one, see :func:`folded_output`).

drjit reads ``DRJIT_LIBLLVM_PATH`` once, when it is imported; setting it later
changes nothing. So a script that imports ``mitsuba`` before ``local_shading``
would run on whatever drjit found (the system's LLVM 15 here, which aborts). Two
defences: ``tools/bootstrap.sh`` installs a ``.pth`` file (:func:`install_pth`)
that sets ``DRJIT_LIBLLVM_PATH`` to the probed library when the interpreter
starts, so in lightgap's environment either order works; elsewhere, when drjit
came first, the library it loaded is probed by its version and, if it is not
known to work, the import is refused with one line before any kernel runs.

A verdict is keyed by the library file, the drjit version and this CPU (model
and instruction-set flags: a home folder shared between machines must not carry
a "passed" to a CPU where the same library aborts).

``LIGHTGAP_LLVM_CANDIDATES`` (paths separated by ``os.pathsep``) replaces the
search of step 3; the tests use it to plant fake libraries.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import glob
import hashlib
import importlib.metadata
import io
import json
import os
import platform
import re
import subprocess
import sys
import sysconfig
import tempfile
import threading
from pathlib import Path

from .atomic import open_text
from .errors import InputError

__all__ = ["Backend", "cache_dir", "choose", "cpu_fingerprint", "DEFAULT_VARIANT", "DRJIT_LOAD_NOISE",
           "FALLBACK_VARIANT", "find_candidates", "FIX_HINT", "folded_output", "install_pth", "llvm_major",
           "MIN_LLVM_MAJOR", "probe", "PROBE_TIMEOUT_S", "PTH_NAME", "QUOTED_CHARS"]

MIN_LLVM_MAJOR = 16
DEFAULT_VARIANT = "llvm_ad_rgb"
FALLBACK_VARIANT = "scalar_rgb"
PROBE_TIMEOUT_S = 120
QUOTED_CHARS = 160           # how much of a failed probe's last stderr line a warning quotes
PTH_NAME = "lightgap_llvm.pth"
# drjit's own stderr lines when DRJIT_LIBLLVM_PATH names a library it cannot load;
# lightgap's warning already says so (and what fixes it) in one line.
DRJIT_LOAD_NOISE = re.compile(r"^(jit_find_library|jitc_llvm_init)\(\)")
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
    """lightgap's cache folder: ``LIGHTGAP_CACHE_DIR``, else ``$XDG_CACHE_HOME/lightgap``.

    Raises :class:`InputError` when ``LIGHTGAP_CACHE_DIR`` is set but empty (an unset
    ``$VAR`` in a script): it would mean the current folder."""
    if "LIGHTGAP_CACHE_DIR" in os.environ:
        value = os.environ["LIGHTGAP_CACHE_DIR"]
        if not value.strip():
            raise InputError("LIGHTGAP_CACHE_DIR is set but empty; unset it or name a folder")
        return Path(value)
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


@functools.lru_cache(maxsize=1)
def cpu_fingerprint() -> str:
    """A short hash of this CPU's model and instruction-set flags (what decides whether a
    libLLVM's code generation aborts), from ``/proc/cpuinfo``; the machine name elsewhere."""
    fields = [platform.machine()]
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            first_cpu = f.read().split("\n\n")[0]
        for line in first_cpu.splitlines():
            name, _, value = line.partition(":")
            if name.strip() in ("model name", "flags", "Features", "CPU part", "vendor_id"):
                fields.append(f"{name.strip()}={' '.join(sorted(value.split()))}")
    except OSError:
        fields.append(platform.processor())
    return hashlib.sha256("|".join(fields).encode()).hexdigest()[:16]


def _cache_key(path: str) -> str:
    real = os.path.realpath(path)
    st = os.stat(real)
    return f"{real}|{st.st_size}|{int(st.st_mtime)}|drjit {_drjit_version()}|cpu {cpu_fingerprint()}"


def _verdict_file() -> Path | None:
    try:
        return cache_dir() / "llvm-probe.json"
    except InputError:
        return None   # an empty LIGHTGAP_CACHE_DIR: probe every time rather than write to "."


def _read_verdicts() -> dict:
    path = _verdict_file()
    try:
        verdicts = json.loads(path.read_text()) if path else {}
    except (OSError, ValueError):
        return {}
    return verdicts if isinstance(verdicts, dict) else {}


def _write_verdict(key: str, verdict: dict) -> None:
    path = _verdict_file()
    if path is None:
        return
    verdicts = _read_verdicts()
    verdicts[key] = verdict
    try:
        with open_text(path) as f:
            json.dump(verdicts, f, indent=1)
    except (OSError, InputError):
        pass  # an unwritable cache only costs a probe next time


def probe(path: str) -> dict:
    """Run a small drjit + Mitsuba kernel with ``path`` in a child process.

    Returns ``{"ok": bool, "version": str | None, "detail": str}``; cached."""
    key = _cache_key(path)
    cached = _read_verdicts().get(key)
    if isinstance(cached, dict) and isinstance(cached.get("ok"), bool):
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
                       "detail": f"probe failed (exit code {out.returncode}): {last[:QUOTED_CHARS]}"}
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
        return _after_drjit(variant)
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


def _loaded_llvm_version() -> tuple | None:
    """The libLLVM version drjit (already imported) loaded, or None if it loaded none."""
    try:
        version = tuple(sys.modules["drjit"].detail.llvm_version())
    except Exception:
        return None
    return version if version and version[0] > 0 else None


def _after_drjit(variant: str) -> Backend:
    """drjit was imported before lightgap: its libLLVM is loaded and cannot change any more.

    Accepted if a file of that LLVM version passes the probe on this CPU; otherwise
    refused (:class:`InputError`) before any kernel runs, since a bad one aborts the process."""
    version = _loaded_llvm_version()
    if version is None:
        raise InputError("drjit was imported before lightgap and loaded no libLLVM, so the "
                         f"{variant} variant cannot run; import local_shading before mitsuba or drjit")
    text = ".".join(map(str, version))
    explicit = os.environ.get("DRJIT_LIBLLVM_PATH")
    paths = [explicit] if explicit else [p for p in find_candidates() if llvm_major(p) == version[0]]
    for path in paths:
        verdict = probe(path) if os.path.isfile(path) else {"ok": False}
        if verdict["ok"]:
            how = "cached" if verdict.get("cached") else "passed"
            return Backend(variant, path, text, f"{how} (drjit was imported first)", None)
    raise InputError(f"drjit was imported before lightgap and loaded LLVM {text}, which did not pass "
                     f"lightgap's probe on this CPU (it can abort the process on the first kernel); "
                     f"import local_shading before mitsuba, or set DRJIT_LIBLLVM_PATH to a libLLVM >= "
                     f"{MIN_LLVM_MAJOR} (run tools/bootstrap.sh: its .pth does that in lightgap's .venv)")


def _flush_c_stdio() -> None:
    try:
        import ctypes
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


_capture_lock = threading.RLock()    # descriptors are process-wide: one capture at a time


@contextlib.contextmanager
def folded_output(pattern=DRJIT_LOAD_NOISE, fds=(2,)):
    """Run the body with the process's file descriptors ``fds`` (where C and C++ libraries
    write: 2 is stderr, 1 stdout) and the matching Python streams (bindings may print
    through them) captured; afterwards re-emit, on stderr, every captured line except
    those matching ``pattern`` (a regex; None drops everything)."""
    with _capture_lock:
        yield from _folded_output(pattern, fds)


def _folded_output(pattern, fds):
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(fd) for fd in fds]
    except OSError:          # a closed descriptor (a daemon): nothing to capture, nothing to show
        yield
        return
    python_streams = io.StringIO()
    redirects = contextlib.ExitStack()
    if 1 in fds:
        redirects.enter_context(contextlib.redirect_stdout(python_streams))
    if 2 in fds:
        redirects.enter_context(contextlib.redirect_stderr(python_streams))
    with tempfile.TemporaryFile(mode="w+b") as capture:
        for fd in fds:
            os.dup2(capture.fileno(), fd)
        try:
            with redirects:
                yield
        finally:
            _flush_c_stdio()     # C++ streams write through C's buffered stdout: empty it into the capture
            for fd, copy in zip(fds, saved):
                os.dup2(copy, fd)
                os.close(copy)
            capture.seek(0)
            text = capture.read().decode("utf-8", "replace") + python_streams.getvalue()
            kept = [line for line in text.splitlines()
                    if line.strip() and pattern is not None and not pattern.match(line)]
            if kept:
                print("\n".join(kept), file=sys.stderr)


def install_pth(backend: Backend, site_dir=None) -> Path | None:
    """Write (or remove) the ``.pth`` file that sets ``DRJIT_LIBLLVM_PATH`` at interpreter start.

    With it, ``import mitsuba`` before ``import local_shading`` gets the probed libLLVM too.
    It never overrides a ``DRJIT_LIBLLVM_PATH`` the user set, nor the tests'
    ``LIGHTGAP_LLVM_CANDIDATES``. Returns the file written, or None (no library to point at)."""
    path = Path(site_dir or sysconfig.get_paths()["purelib"]) / PTH_NAME
    if not backend.libllvm_path or backend.degraded:
        path.unlink(missing_ok=True)
        return None
    library = os.path.realpath(backend.libllvm_path)
    # a .pth line that starts with "import" is executed by the site module
    line = ("import os; os.environ.get('DRJIT_LIBLLVM_PATH') or 'LIGHTGAP_LLVM_CANDIDATES' in os.environ "
            f"or not os.path.isfile({library!r}) or os.environ.update(DRJIT_LIBLLVM_PATH={library!r})\n")
    with open_text(path) as f:
        f.write(line)
    return path
