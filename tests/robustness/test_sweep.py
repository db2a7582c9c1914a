"""Bad input and faults of `lightgap sweep` (issue 10, items 11 12 14 16; issue 24, item 7)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, error_lines

QUICK = ["--methods", "local", "--metrics", "relmse", "--res", "16", "--spp", "1", "--ref-spp", "2", "-q"]
# long enough to be caught running: 12 tasks, each a rebuild (light_size changes the light's shape)
LONG = ["sweep", "cornell-box", "--param", "light_size=0.2:2:12", "--methods", "local,path", "--metrics", "relmse",
        "--res", "32", "--spp", "4", "--ref-spp", "64", "-q"]


def one_error(code, err, *parts):
    lines = error_lines(err)
    assert code == 2 and len(lines) == 1 and lines[0].startswith("lightgap: error:"), (code, err)
    for part in parts:
        assert part in lines[0], (part, lines[0])


def test_unwritable_out_is_refused_before_any_render(run_cli, tmp_path):
    """sweep --out under /proc (unwritable) -> exit 2, one line, nothing rendered (no cache written)"""
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2,0.4", *QUICK,
                           "--out", "/proc/lightgap-sweep", "--cache", tmp_path / "cache")
    one_error(code, err, "cannot write to output folder /proc/lightgap-sweep")
    assert not (tmp_path / "cache").exists()


def test_out_below_a_file_is_refused_before_any_render(run_cli, tmp_path):
    """sweep --out FILE/sub (a file used as a folder) -> exit 2, one line, before any render"""
    (tmp_path / "file").write_text("mine")
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2,0.4", *QUICK,
                           "--out", tmp_path / "file" / "sub", "--cache", tmp_path / "cache")
    one_error(code, err, "cannot write to output folder")
    assert (tmp_path / "file").read_text() == "mine" and not (tmp_path / "cache").exists()


def test_results_file_that_is_a_folder_is_refused_before_any_render(run_cli, tmp_path):
    """sweep whose DIR/results.csv is a folder -> exit 2, one line naming it, before any render"""
    (tmp_path / "out" / "results.csv").mkdir(parents=True)
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2,0.4", *QUICK,
                           "--out", tmp_path / "out", "--cache", tmp_path / "cache")
    one_error(code, err, "results.csv: it is a folder")
    assert not (tmp_path / "cache").exists()


def test_a_folder_with_someone_elses_results_csv_is_left_alone(run_cli, tmp_path):
    """sweep --out DIR holding a results.csv no sweep wrote -> exit 2, the file untouched"""
    (tmp_path / "results.csv").write_text("my,own\n1,2\n")
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2,0.4", *QUICK,
                           "--out", tmp_path, "--cache", tmp_path / "cache")
    one_error(code, err, "was not written by a sweep")
    assert (tmp_path / "results.csv").read_text() == "my,own\n1,2\n"


def test_a_grid_on_the_film_size_is_one_line(run_cli, tmp_path):
    """sweep --param sensor.film.size=16,32 -> exit 2, one line pointing to 'resolution'"""
    code, _, err = run_cli("sweep", "cornell-box", "--param", "sensor.film.size=16,32", *QUICK,
                           "--out", tmp_path / "out")
    one_error(code, err, "sensor.film.size", "sweep the scene parameter 'resolution' instead")


@pytest.mark.parametrize("args, message", [
    (["--executor", "dask", "--scheduler", "garbage"], "--scheduler must be an address like tcp://HOST:8786"),
    (["--executor", "gpu"], "unknown executor 'gpu'"),
    (["--executor", "process", "--workers", "0"], "--workers must be a positive whole number"),
    (["--scheduler", "tcp://127.0.0.1:8786"], "--scheduler is for --executor dask"),
])
def test_bad_executor_options_are_one_line(run_cli, tmp_path, args, message):
    """sweep --scheduler garbage / --executor gpu / --workers 0 -> exit 2, one line"""
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2", *QUICK, *args,
                           "--out", tmp_path / "out")
    one_error(code, err, message)


def test_an_unreachable_scheduler_is_one_line(run_cli, tmp_path):
    """sweep --executor dask --scheduler tcp://127.0.0.1:1 (nothing there) -> exit 2, one line"""
    code, _, err = run_cli("sweep", "cornell-box", "--param", "wall_albedo=0.2", *QUICK, "--executor", "dask",
                           "--scheduler", "tcp://127.0.0.1:1", "--out", tmp_path / "out")
    one_error(code, err, "cannot reach the Dask scheduler at tcp://127.0.0.1:1")


@pytest.mark.parametrize("grid, message", [
    ({"box_exponent": [[1, 2]]}, "parameter 'box_exponent' must be a single number"),
    ({"box.exponent": [[1, 2, 3]]}, "box.exponent: is a scalar Float: give one number"),
    ({"white.diffuse_reflectance.value": [[1, 2]]}, "is a Color3f: give one number or three"),
    ({"sensor.to_world": [1.0]}, "sensor.to_world: is a 4x4 transform"),
])
def test_values_of_the_wrong_shape_are_one_line(tmp_path, capsys, grid, message):
    """sweep grid: a list for a scalar key, a number for a 4x4 transform key -> exit 2, one line"""
    from compare.cli import main
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"scene": "cornell-box", "params": {"resolution": 8, "box_specular": 0.1},
                                "grid": grid}))
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "c")])
    one_error(code, capsys.readouterr().err, message)
    assert not (tmp_path / "c").exists()


def children(pid: int) -> list[int]:
    """Live (not zombie) processes whose parent is ``pid``."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def alive(pids) -> list[int]:
    out = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.append(pid)
    return out


def start_process_sweep(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "compare", *LONG, "--executor", "process", "--workers", "2",
                             "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = tmp_path / "out" / "results.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:      # until the workers are rendering
        if results.exists() and len(results.read_text().splitlines()) > 1:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep finished before the fault"
    workers = children(proc.pid)
    assert workers, "no worker processes"
    return proc, workers


def wait_gone(pids, seconds=15.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while alive(pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive(pids)


def test_killing_the_parent_of_a_process_sweep_ends_its_workers(tmp_path):
    """SIGKILL to the parent of a --executor process sweep -> its workers exit within seconds, none idles on"""
    proc, workers = start_process_sweep(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = wait_gone(workers)
    for pid in left:                     # do not leave them behind even when the test fails
        os.kill(pid, signal.SIGKILL)
    assert not left, f"workers still running after their parent was killed: {left}"


def test_sigterm_stops_a_process_sweep_like_ctrl_c(tmp_path):
    """SIGTERM to a --executor process sweep -> cleaned up like Ctrl-C (exit 143), workers stopped, whole tasks kept"""
    proc, workers = start_process_sweep(tmp_path)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "re-run the same command to resume" in err
    assert "Traceback" not in err
    assert not wait_gone(workers)
    info = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert info["status"] == "interrupted"
    from compare.sweep.results import read_table
    rows = read_table(tmp_path / "out" / "results.csv")
    assert rows and len(rows) % 2 == 0 and len(rows) < 12 * 2      # whole tasks of two methods


# -- fuzzing the sweep's parsers ---------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from local_shading.errors import InputError  # noqa: E402

RANGE_TEXT = st.from_regex(r"[-+0-9.eEinfa:,;log ]{0,24}", fullmatch=True)
LEAF = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), RANGE_TEXT,
                 st.text(max_size=12))
VALUE = st.recursive(LEAF, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
    st.sampled_from(["wall_albedo", "box_exponent", "local.ambient", "box.exponent", "x"]), inner, max_size=3),
    max_leaves=12)
KEYS = st.sampled_from(["scene", "scenes", "params", "grid", "zip", "methods", "metrics", "spp", "ref_spp",
                        "seed", "repeats", "epsilon", "colour"])
SPEC = st.fixed_dictionaries({"scene": st.sampled_from(["cornell-box", "apple", "nope", ""])}) | st.just({})


def only_input_errors(function, *args):
    try:
        return function(*args)
    except InputError:
        return None


@settings(max_examples=80, deadline=None)
@given(SPEC, st.dictionaries(KEYS, VALUE, max_size=6))
def test_arbitrary_sweep_specs_are_input_errors(base, fields):
    """fuzzed sweep specs (any field, any nesting of lists, tables, numbers, text) -> a Spec or InputError, nothing else"""
    from compare.sweep.spec import validate
    only_input_errors(validate, {**base, **fields})


@settings(max_examples=300, deadline=None)
@given(st.one_of(RANGE_TEXT, st.text(max_size=30)))
def test_arbitrary_value_text_is_a_list_or_an_input_error(text):
    """fuzzed --param values (ranges a:b:n[:log], lists, any text) -> a list of values or InputError"""
    from compare.sweep.spec import parse_values
    values = only_input_errors(parse_values, text)
    assert values is None or isinstance(values, list) and values


@settings(max_examples=60, deadline=None)
@given(st.text(max_size=200), st.sampled_from([".toml", ".json"]))
def test_arbitrary_sweep_files_are_input_errors(tmp_path_factory, text, suffix):
    """fuzzed sweep files (any text as TOML or JSON) -> a spec or InputError, nothing else"""
    from compare import sweep
    path = tmp_path_factory.mktemp("fuzz") / f"s{suffix}"
    path.write_text(text)
    only_input_errors(sweep.load, path)


def test_a_scheduler_that_accepts_and_never_answers_is_one_line(tmp_path):
    """sweep --executor dask --scheduler at a TCP server that accepts and never answers -> exit 2 within the stated 10 s bound, one line"""
    import socket
    import threading
    server = socket.create_server(("127.0.0.1", 0))
    accepted = []

    def accept():
        while True:
            try:
                accepted.append(server.accept()[0])
            except OSError:
                return
    threading.Thread(target=accept, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    try:
        proc = subprocess.run([sys.executable, "-m", "compare", "sweep", "cornell-box", "--param", "wall_albedo=0.2",
                               *QUICK, "--executor", "dask", "--scheduler", address, "--out", str(tmp_path / "out")],
                              cwd=ROOT, capture_output=True, text=True, timeout=120)
    finally:
        server.close()
        for conn in accepted:
            conn.close()
    assert accepted, "the sweep never connected"
    one_error(proc.returncode, proc.stderr, f"the Dask scheduler at {address} did not answer within 10 s")
