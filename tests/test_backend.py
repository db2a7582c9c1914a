"""Backend choice: bad libLLVMs are rejected or probed in a child process, never loaded here."""

import os
import sys

import pytest

from local_shading import backend


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    # choose() must behave as before drjit's import; it never imports drjit itself.
    monkeypatch.delitem(sys.modules, "drjit", raising=False)
    monkeypatch.delenv("LIGHTGAP_VARIANT", raising=False)
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.setenv("LIGHTGAP_CACHE_DIR", str(tmp_path / "cache"))
    return monkeypatch


def fake_lib(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(b"not a shared library")
    return str(path)


@pytest.mark.parametrize("name, major", [("libLLVM-15.so", 15), ("libLLVM.so.23.1", 23),
                                         ("libLLVM-14.0.6.so.1", 14), ("libLLVM-19.so.1", 19)])
def test_llvm_major_from_file_name(name, major):
    assert backend.llvm_major(f"/usr/lib/x86_64-linux-gnu/{name}") == major


def test_llvm_15_is_rejected_without_being_loaded(clean_env, tmp_path):
    lib = fake_lib(tmp_path, "libLLVM-15.so")
    clean_env.setenv("LIGHTGAP_LLVM_CANDIDATES", lib)
    clean_env.setattr(backend, "probe", lambda path: pytest.fail(f"probed {path}"))
    chosen = backend.choose()
    assert chosen.variant == "scalar_rgb"
    assert "LLVM 15 < 16" in chosen.warning
    assert "DRJIT_LIBLLVM_PATH" not in os.environ


def test_failing_probe_falls_back_to_scalar_with_one_warning_line(clean_env, tmp_path):
    lib = fake_lib(tmp_path, "libLLVM-19.so")
    clean_env.setenv("LIGHTGAP_LLVM_CANDIDATES", lib)
    chosen = backend.choose()          # the real probe, in a child process
    assert chosen.variant == "scalar_rgb" and chosen.degraded
    assert "probe failed" in chosen.warning
    assert backend.FIX_HINT in chosen.warning
    assert "\n" not in chosen.warning
    # the verdict is cached: a second choice does not start another process
    clean_env.setattr(backend.subprocess, "run", lambda *a, **k: pytest.fail("probed twice"))
    assert backend.choose().variant == "scalar_rgb"


def test_newest_working_candidate_wins(clean_env, tmp_path):
    libs = [fake_lib(tmp_path, f"libLLVM-{v}.so") for v in (17, 21, 19)]
    clean_env.setenv("LIGHTGAP_LLVM_CANDIDATES", os.pathsep.join(libs))
    probed = []

    def fake_probe(path):
        probed.append(os.path.basename(path))
        return {"ok": "21" not in os.path.basename(path), "version": "19.1.0", "detail": "x"}
    clean_env.setattr(backend, "probe", fake_probe)
    chosen = backend.choose()
    assert probed == ["libLLVM-21.so", "libLLVM-19.so"]      # newest first; 21 fails its probe
    assert chosen.variant == "llvm_ad_rgb" and chosen.libllvm_path.endswith("libLLVM-19.so")
    assert os.environ["DRJIT_LIBLLVM_PATH"] == chosen.libllvm_path


def test_lightgap_variant_wins(clean_env):
    clean_env.setenv("LIGHTGAP_VARIANT", "scalar_rgb")
    clean_env.setattr(backend, "probe", lambda path: pytest.fail("probed"))
    chosen = backend.choose()
    assert chosen.variant == "scalar_rgb" and chosen.warning is None


def test_explicit_drjit_libllvm_path_is_the_only_candidate(clean_env, tmp_path):
    lib = fake_lib(tmp_path, "libLLVM-99.so")
    clean_env.setenv("DRJIT_LIBLLVM_PATH", lib)
    clean_env.setenv("LIGHTGAP_LLVM_CANDIDATES", fake_lib(tmp_path, "libLLVM-20.so"))
    probed = []
    clean_env.setattr(backend, "probe",
                      lambda path: probed.append(path) or {"ok": True, "version": "99.0", "detail": ""})
    assert backend.choose().libllvm_path == lib and probed == [lib]


def test_this_process_runs_the_fast_backend_with_a_modern_llvm():
    import drjit as dr
    import local_shading
    assert local_shading.BACKEND.variant == "llvm_ad_rgb", local_shading.BACKEND
    assert dr.detail.llvm_version()[0] >= backend.MIN_LLVM_MAJOR


def test_without_llvm_everything_still_works_on_scalar(run_cli, tmp_path):
    env = {"LIGHTGAP_LLVM_CANDIDATES": str(tmp_path / "none.so"), "LIGHTGAP_CACHE_DIR": str(tmp_path),
           "DRJIT_LIBLLVM_PATH": None}
    code, out, err = run_cli("doctor", env=env)
    assert code == 1 and "scalar_rgb" in out
    assert sum("lightgap: warning: no working libLLVM" in line for line in err.splitlines()) == 1
    code, out, err = run_cli("compare", "lit-plane", "--res", 8, "--spp", 1, "--ref-spp", 2,
                             "--out", tmp_path / "out", "--json", env=env)
    assert code == 0, err
    import json
    result = json.loads(out)
    assert result["provenance"]["variant"] == "scalar_rgb"
    # a point-lit plane: local and path agree up to noise, so little energy is missing
    assert abs(result["rows"][0]["missing_energy"]) < 0.1


def test_variant_module_answers_for_both_kinds_of_variant(tmp_path):
    from local_shading import variant
    assert variant.JIT and variant.logical_not(True) is False and not variant.no_emitter(None)
    import subprocess
    code = ("import local_shading, mitsuba as mi\nfrom local_shading import variant\n"
            "assert mi.variant() == 'scalar_rgb' and not variant.JIT\n"
            "assert variant.logical_not(True) is False and variant.logical_not(False) is True\n"
            "assert variant.no_emitter(None)\n"
            "s = mi.load_dict({'type': 'sphere'})\nassert variant.as_mesh(s) is s\nprint('ok')")
    env = {**os.environ, "LIGHTGAP_VARIANT": "scalar_rgb"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
