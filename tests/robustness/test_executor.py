"""Bad input and faults of --executor, --scheduler, --workers and --chunk-spp on compare, render, report, research (issue 29)."""

import os

import pytest
from conftest import error_lines

from compare.cli import main

RENDER = ["render", "cornell-box", "--method", "path", "--res", "8", "--spp", "2", "-q"]
COMMANDS = {
    "compare": ["compare", "cornell-box", "--res", "8", "--spp", "1", "--ref-spp", "2", "-q"],
    "render": RENDER,
    "report": ["report", "--quality", "draft", "--sections", "none", "--scenes", "none", "-q"],
    "research": ["research", "--scenes", "cornell-box", "--methods", "local", "--res", "8", "-q"],
}


def one_error(code, err, *parts):
    lines = error_lines(err)
    assert code == 2 and len(lines) == 1 and lines[0].startswith("lightgap: error:"), (code, err)
    for part in parts:
        assert part in lines[0], (part, lines[0])


@pytest.mark.parametrize("command", ["compare", "render"])
def test_an_unreachable_scheduler_is_one_line(run_cli, tmp_path, command):
    """compare/render --executor dask --scheduler tcp://127.0.0.1:1 (nothing listens) -> exit 2, one line, nothing rendered"""
    out = ["-o", tmp_path / "x.exr"] if command == "render" else ["--out", tmp_path / "out"]
    code, _, err = run_cli(*COMMANDS[command], *out, "--cache", tmp_path / "cache", "--executor", "dask",
                           "--scheduler", "tcp://127.0.0.1:1")
    one_error(code, err, "cannot reach the Dask scheduler at tcp://127.0.0.1:1")
    assert not (tmp_path / "cache").exists() and not (tmp_path / "x.exr").exists()


@pytest.mark.parametrize("command", ["report", "research"])
def test_a_malformed_scheduler_address_is_one_line(tmp_path, capsys, command):
    """report/research --executor dask --scheduler host-a (no tcp://, no port) -> exit 2, one line with the form"""
    code = main([*COMMANDS[command], "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache"),
                 "--executor", "dask", "--scheduler", "host-a"])
    one_error(code, capsys.readouterr().err, "--scheduler must be an address like tcp://HOST:8786, got 'host-a'")
    assert not (tmp_path / "cache").exists()


def test_the_dask_executor_without_dask_installed_is_one_line(run_cli, tmp_path):
    """compare --executor dask where `import distributed` fails -> exit 2, one line naming pip install 'lightgap[cluster]'"""
    fake = tmp_path / "site"
    (fake / "distributed").mkdir(parents=True)
    (fake / "distributed" / "__init__.py").write_text("raise ImportError(\"No module named 'distributed'\")\n")
    path = os.pathsep.join([str(fake), os.environ.get("PYTHONPATH", "")])
    code, _, err = run_cli(*COMMANDS["compare"], "--out", tmp_path / "out", "--cache", tmp_path / "cache",
                           "--executor", "dask", env={"PYTHONPATH": path})
    one_error(code, err, "the dask executor needs dask and distributed", "lightgap[cluster]")


@pytest.mark.parametrize("args, message", [
    (["--executor", "gpu"], "unknown executor 'gpu' (valid: inprocess, process, dask)"),
    (["--executor", "process", "--workers", "0"], "--workers must be a positive whole number, 1..256, got '0'"),
    (["--scheduler", "tcp://127.0.0.1:8786"], "--scheduler is for --executor dask"),
    (["--chunk-spp", "0"], "--chunk-spp must be a whole number of samples per pixel, 1..1048576, got '0'"),
    (["--chunk-spp", "banana"], "--chunk-spp must be a whole number of samples per pixel"),
    (["--chunk-spp", "2097152"], "1..1048576, got '2097152'"),
])
def test_bad_executor_options_are_one_line(tmp_path, capsys, args, message):
    """render --executor gpu / --workers 0 / --scheduler without dask / --chunk-spp 0, banana, 2^21 -> exit 2, one line"""
    code = main([*RENDER, "-o", str(tmp_path / "x.exr"), "--cache", str(tmp_path / "cache"), *args])
    one_error(code, capsys.readouterr().err, message)
    assert not (tmp_path / "x.exr").exists()


def test_more_chunks_than_the_cap_is_one_line_naming_the_chunk_size_that_fits(tmp_path, capsys):
    """render --spp 1048576 --chunk-spp 1 (2^20 chunks > 65536) -> exit 2, one line naming --chunk-spp 16, before any render"""
    code = main([*RENDER[:-3], "--spp", "1048576", "--chunk-spp", "1", "-q", "-o", str(tmp_path / "x.exr"),
                 "--cache", str(tmp_path / "cache")])
    one_error(code, capsys.readouterr().err, "1048576 chunks, more than 65536", "raise --chunk-spp to at least 16")
    assert not (tmp_path / "cache").exists()
