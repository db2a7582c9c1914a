"""The rendering backend under hostile set-ups: import order, bad variants, bad libLLVMs, shared caches.

Each case runs in a child process where the fault would kill or confuse the interpreter."""

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from local_shading import backend

ROOT = Path(__file__).resolve().parents[2]
SYSTEM_LLVM_15 = "/usr/lib/x86_64-linux-gnu/libLLVM-15.so"

# A kernel with the operations that abort a bad LLVM (fminimum/fmaximum on wide vectors).
KERNEL = """
import drjit as dr
x = dr.arange(mi.Float, 4096) * 0.25
print("sum", dr.sum(dr.minimum(x, 3.0) + dr.maximum(x, 1.0))[0])
print("llvm", dr.detail.llvm_version()[0], local_shading.BACKEND.variant)
"""


def run_python(code, env=None, args=()):
    full = {**os.environ, **(env or {})}
    full = {k: v for k, v in full.items() if v is not None}
    out = subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, capture_output=True, text=True,
                         env=full, timeout=300)
    return out.returncode, out.stdout, out.stderr


def run_cli(*args, env=None):
    full = {**os.environ, **(env or {})}
    full = {k: v for k, v in full.items() if v is not None}
    out = subprocess.run([sys.executable, "-m", "compare", *args], cwd=ROOT, capture_output=True, text=True,
                         env=full, timeout=300)
    return out.returncode, out.stdout, out.stderr


def lines(text):
    return [line for line in text.splitlines() if line.strip()]


def test_mitsuba_imported_before_lightgap_renders_on_the_probed_llvm():
    """`import mitsuba as mi` before `import local_shading`, then a kernel -> runs on LLVM >= 16 (the venv's .pth), no SIGABRT."""
    pth = Path(sysconfig.get_paths()["purelib"]) / backend.PTH_NAME
    assert pth.is_file(), f"{pth} missing: run tools/bootstrap.sh"
    code, out, err = run_python("import mitsuba as mi\nimport local_shading\n" + KERNEL,
                                env={"DRJIT_LIBLLVM_PATH": None})
    assert code == 0, err
    major, variant = out.split("llvm ")[1].split()
    assert int(major) >= backend.MIN_LLVM_MAJOR and variant == "llvm_ad_rgb"
    assert "warning" not in err


@pytest.mark.skipif(not os.path.isfile(SYSTEM_LLVM_15), reason="needs the system's LLVM 15")
def test_drjit_first_with_a_bad_llvm_is_refused_before_any_kernel():
    """drjit imported first with LLVM 15 (fails the probe here) -> one 'lightgap: error' line, exit 2, not SIGABRT."""
    verdict = backend.probe(SYSTEM_LLVM_15)
    code, out, err = run_python("import drjit, mitsuba as mi\nimport local_shading\n" + KERNEL,
                                env={"DRJIT_LIBLLVM_PATH": SYSTEM_LLVM_15})
    if verdict["ok"]:       # a CPU where LLVM 15 works: then the order must simply work
        assert code == 0 and "sum" in out, err
    else:
        assert code == 2, (code, err)
        assert lines(err) == [lines(err)[0]] and lines(err)[0].startswith("lightgap: error: drjit was imported "
                                                                          "before lightgap and loaded LLVM 15")
        assert "import local_shading before mitsuba" in err and "sum" not in out


def test_a_passed_verdict_is_not_reused_on_another_cpu(tmp_path, monkeypatch):
    """a cached 'passed' verdict written on a CPU with other flags -> ignored, the library is probed again here."""
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path))
    fake = tmp_path / "libLLVM-19.so"
    fake.write_bytes(b"not a library")
    here = backend._cache_key(str(fake))
    elsewhere = here.replace(backend.cpu_fingerprint(), "0123456789abcdef")
    assert elsewhere != here
    (tmp_path / "llvm-probe.json").write_text(json.dumps({elsewhere: {"ok": True, "version": "19.1", "detail": "passed"}}))
    verdict = backend.probe(str(fake))          # a real probe, in a child process
    assert not verdict["ok"] and not verdict.get("cached")
    # the same verdict file keyed by this CPU would have been trusted
    (tmp_path / "llvm-probe.json").write_text(json.dumps({here: {"ok": True, "version": "19.1", "detail": "passed"}}))
    assert backend.probe(str(fake)) == {"ok": True, "version": "19.1", "detail": "passed", "cached": True}


def test_cpu_fingerprint_reads_model_and_flags():
    """/proc/cpuinfo of this machine -> a 16-hex fingerprint, the same in every process (so verdicts stay valid here)."""
    fp = backend.cpu_fingerprint()
    assert len(fp) == 16 and fp == backend.cpu_fingerprint()
    code, out, _ = run_python("from local_shading import backend; print(backend.cpu_fingerprint())")
    assert code == 0 and out.strip() == fp         # the same in another process


@pytest.mark.parametrize("verdicts", ["[]", "{", '{"k": "passed"}', "null"])
def test_a_corrupt_verdict_file_means_probe_again(tmp_path, monkeypatch, verdicts):
    """llvm-probe.json that is [] / torn / has a non-dict verdict / null -> no crash, the library is probed."""
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path))
    fake = tmp_path / "libLLVM-19.so"
    fake.write_bytes(b"x")
    (tmp_path / "llvm-probe.json").write_text(verdicts.replace('"k"', json.dumps(backend._cache_key(str(fake)))))
    calls = []
    monkeypatch.setattr(backend.subprocess, "run", lambda *a, **k: calls.append(a) or subprocess.CompletedProcess(
        a, 0, "LLVM 19.1.0\n", ""))
    assert backend.probe(str(fake))["ok"] and len(calls) == 1
    assert isinstance(json.loads((tmp_path / "llvm-probe.json").read_text()), dict)


def test_a_killed_verdict_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    """the process killed while writing llvm-probe.json -> the previous verdicts intact, no temporary file left."""
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path))
    (tmp_path / "llvm-probe.json").write_text('{"old": {"ok": false}}')

    def killed(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(backend.json, "dump", killed)
    with pytest.raises(KeyboardInterrupt):
        backend._write_verdict("new", {"ok": True})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["llvm-probe.json"]
    assert json.loads((tmp_path / "llvm-probe.json").read_text()) == {"old": {"ok": False}}


def test_garbage_variant_is_one_line_for_a_render_and_no_matter_for_scenes(tmp_path):
    """LIGHTGAP_VARIANT=garbage -> `lightgap render` gives one 'lightgap: error' line naming the variant, exit 2; `lightgap scenes` (which needs no Mitsuba) lists the scenes."""
    code, out, _ = run_cli("scenes", env={"LIGHTGAP_VARIANT": "garbage"})
    assert code == 0 and "cornell-box" in out
    code, out, err = run_cli("render", "cornell-box", "--res", "4", "--spp", "1", "-o", str(tmp_path / "x.exr"),
                             env={"LIGHTGAP_VARIANT": "garbage"})
    assert code == 2 and out == "" and not (tmp_path / "x.exr").exists()
    assert lines(err) == [lines(err)[0]] and "LIGHTGAP_VARIANT='garbage' is not a Mitsuba variant" in err
    assert "llvm_ad_rgb" in err and "Traceback" not in err


def test_garbage_variant_in_a_script_is_one_line():
    """`import local_shading` in a script with LIGHTGAP_VARIANT=garbage -> one error line, exit 2, no traceback."""
    code, out, err = run_python("import local_shading", env={"LIGHTGAP_VARIANT": "garbage"})
    assert code == 2 and len(lines(err)) == 1 and "Traceback" not in err


def test_garbage_variant_can_be_caught_by_a_notebook():
    """`import local_shading` inside try/except with a bad variant -> an ordinary InputError (a ValueError) to catch."""
    code, out, err = run_python("try:\n    import local_shading\nexcept ValueError as e:\n"
                                "    print(type(e).__name__, 'caught')\n", env={"LIGHTGAP_VARIANT": "garbage"})
    assert code == 0 and out.strip() == "InputError caught", err


def test_scalar_fallback_warns_in_exactly_one_line(tmp_path):
    """DRJIT_LIBLLVM_PATH naming a broken library -> `lightgap doctor` runs on scalar_rgb (exit 1: degraded) with one warning line (drjit's own lines folded) and its one degraded line."""
    fake = tmp_path / "libLLVM-19.so"
    fake.write_bytes(b"not a library")
    code, out, err = run_cli("doctor", env={"DRJIT_LIBLLVM_PATH": str(fake), "LIGHTGAP_CACHE_DIR": str(tmp_path)})
    assert code == 1 and "scalar_rgb" in out
    assert len(lines(err)) == 2 and lines(err)[1] == "lightgap: doctor: degraded: running on the slow scalar backend", err
    assert lines(err)[0].startswith("lightgap: warning: no working libLLVM") and "scalar_rgb" in err
    assert "jit_find_library" not in err and "jitc_llvm_init" not in err


def test_empty_cache_dir_variable_is_refused():
    """LIGHTGAP_CACHE_DIR='' (an unset $VAR) -> backend.cache_dir() raises the one-line input error, never means '.'."""
    from local_shading.errors import InputError
    old = os.environ.get("LIGHTGAP_CACHE_DIR")
    os.environ["LIGHTGAP_CACHE_DIR"] = ""
    try:
        with pytest.raises(InputError, match="LIGHTGAP_CACHE_DIR is set but empty"):
            backend.cache_dir()
    finally:
        os.environ["LIGHTGAP_CACHE_DIR"] = old


def test_an_unwritable_verdict_cache_costs_only_a_probe(tmp_path, monkeypatch):
    """LIGHTGAP_CACHE_DIR under a regular file (cannot be created) -> the probe verdict is not stored, no error."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(blocker / "cache"))
    backend._write_verdict("k", {"ok": True})
    assert backend._read_verdicts() == {}


@pytest.mark.parametrize("env, expected", [
    ({}, "LIB"),                                             # nothing set: the probed library
    ({"DRJIT_LIBLLVM_PATH": "/mine.so"}, "/mine.so"),         # the user's choice wins
    ({"LIGHTGAP_LLVM_CANDIDATES": "/x.so"}, "unset"),         # the tests' planted candidates win
])
def test_the_pth_line_sets_the_library_only_when_nobody_else_did(tmp_path, env, expected):
    """the .pth written by install_pth, run at interpreter start with/without a user's DRJIT_LIBLLVM_PATH -> never overrides it."""
    lib = tmp_path / "libLLVM.so.23.1"
    lib.write_bytes(b"x")
    chosen = backend.Backend("llvm_ad_rgb", str(lib), "23.1", "passed", None)
    pth = backend.install_pth(chosen, site_dir=tmp_path)
    line = pth.read_text().strip()
    assert line.startswith("import ") and "\n" not in line          # what site.py executes
    base = {k: v for k, v in os.environ.items() if k not in ("DRJIT_LIBLLVM_PATH", "LIGHTGAP_LLVM_CANDIDATES")}
    out = subprocess.run([sys.executable, "-S", "-c", line + "\nprint(os.environ.get('DRJIT_LIBLLVM_PATH', 'unset'))"],
                         env={**base, **env}, capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == expected.replace("LIB", str(lib)), out.stderr
    # a degraded backend removes the file instead of pointing at nothing
    assert backend.install_pth(backend.Backend("scalar_rgb", None, None, "x", "w"), site_dir=tmp_path) is None
    assert not pth.exists()


def test_a_cuda_variant_without_a_gpu_lists_only_the_variants_that_run_here(tmp_path):
    """LIGHTGAP_VARIANT=cuda_ad_rgb on a machine without CUDA -> `lightgap render` gives one 'lightgap: error' line, exit 2, whose list of variants holds none of the cuda_* it refuses."""
    import drjit as dr
    code, out, err = run_cli("render", "cornell-box", "--res", "4", "--spp", "1", "-o", str(tmp_path / "x.exr"),
                             env={"LIGHTGAP_VARIANT": "cuda_ad_rgb"})
    if dr.has_backend(dr.JitBackend.CUDA):
        assert code == 0
        return
    assert code == 2 and lines(err) == [lines(err)[0]]
    listed = lines(err)[0].split("one of ")[1]
    assert "llvm_ad_rgb" in listed and "cuda" not in listed
