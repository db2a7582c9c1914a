"""The lightgap command: the first comparison end to end, and one clear line for bad input."""

import json

import pytest

from compare import metrics
from compare.cli import main
from compare.image.io import read_exr


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    import subprocess
    import sys
    from conftest import ROOT
    out = tmp_path_factory.mktemp("report") / "cornell-box"
    proc = subprocess.run([sys.executable, "-m", "compare", "compare", "cornell-box", "--res", "32",
                           "--spp", "4", "--ref-spp", "64", "--out", str(out), "--json"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    return proc, out


def test_compare_writes_images_and_metrics_that_match_them(compared):
    proc, out = compared
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    for name in ("reference.exr", "reference.png", "local.exr", "local.png", "path.exr", "indirect.png",
                 "local.signed.png", "local.flip.png", "metrics.json"):
        assert (out / name).is_file(), name
    ref, test = read_exr(out / "reference.exr"), read_exr(out / "local.exr")
    assert ref.shape == test.shape == (32, 32, 3)
    row = result["rows"][0]
    # the table was computed from exactly the images written
    for name in ("mse", "relmse", "psnr", "missing_energy"):
        assert row[name] == pytest.approx(metrics.compute(ref, test, [name])[name], rel=1e-6)
    assert result["relmse_epsilon"] == 0.01
    # local (direct) lighting misses the Cornell box's interreflections: a sizeable, bounded share
    assert 0.15 < row["missing_energy"] < 0.6
    prov = result["provenance"]
    assert prov["variant"] == "llvm_ad_rgb" and prov["llvm_version"].split(".")[0] >= "16"


def test_compare_table_states_epsilon(tmp_path, capsys):
    code = main(["compare", "lit-plane", "--res", "16", "--spp", "2", "--ref-spp", "8",
                 "--out", str(tmp_path), "-q"])
    out = capsys.readouterr().out
    assert code == 0 and "relmse(ε=0.01)" in out and "local" in out


@pytest.mark.parametrize("args, message", [
    (["compare", "no-such-scene"], "unknown scene 'no-such-scene'"),
    (["compare", "lit-plane", "--spp", "0"], "spp must"),
    (["compare", "lit-plane", "--spp", "-3"], "spp must"),
    (["compare", "lit-plane", "--ref-spp", "many"], "spp must"),
    (["compare", "lit-plane", "--res", "100000"], "outside 1..8192"),
    (["compare", "lit-plane", "--res", "0x5"], "outside 1..8192"),
    (["compare", "lit-plane", "--res", "8000x8000"], "more than 16777216 pixels"),
    (["compare", "lit-plane", "--res", "4096", "--ref-spp", "1000000"], "more than Mitsuba's 2^32"),
    (["compare", "lit-plane", "--methods", "magic"], "unknown method 'magic'"),
    (["compare", "lit-plane", "--metrics", "mse,nope"], "unknown metric nope"),
    (["compare", "lit-plane", "--set", "albedo=2"], "outside its range"),
    (["compare", "lit-plane", "--set", "colour=red"], "unknown parameter colour"),
    (["compare", "lit-plane", "--set", "oops"], "NAME=VALUE"),
    (["frobnicate"], "invalid choice"),
    ([], "no command given"),
])
def test_bad_input_is_one_line_and_exit_2(args, message, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lightgap: error:") and message in err[0], err


def test_unwritable_output_folder(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    assert main(["compare", "lit-plane", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write to output folder" in err[0]


def test_errors_in_a_real_process_show_no_traceback(run_cli):
    code, out, err = run_cli("compare", "cornell-box", "--spp", "-1")
    assert code == 2 and "Traceback" not in err
    assert err.strip().splitlines() == ["lightgap: error: spp must be a positive whole number, got '-1'"]


def test_doctor_reports_the_fast_backend(capsys):
    assert main(["doctor", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["variant"] == "llvm_ad_rgb" and not info["degraded"]
    assert int(info["llvm_version"].split(".")[0]) >= 16


def test_help_has_examples(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    assert "examples:" in capsys.readouterr().out


def test_the_command_starts_without_pyplot():
    """pyplot is half a second of start-up; only commands that draw import it (compare.image.plots.pyplot)."""
    import subprocess
    import sys
    from conftest import ROOT
    probe = "import sys, compare.cli; print('matplotlib.pyplot' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"
