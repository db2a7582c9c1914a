"""Ctrl-C and SIGTERM while lightgap is still importing (issue 24 item 23): one line and the CLI's exit code."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# what the `lightgap` console script does (pip's wrapper: argv[0] is the script, then compare.cli:main)
CONSOLE_SCRIPT = "import sys; sys.argv[0] = '/venv/bin/lightgap'; from compare.cli import main; sys.exit(main())"


def _importing_the_renderer(pid: int) -> bool:
    """Whether process ``pid`` has begun loading drjit's native library (Linux: its memory map names it)."""
    try:
        return "drjit" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def stopped_early(command, signum, timeout_s=60.0):
    """Start ``command``, send ``signum`` once it is loading the renderer's native libraries (during the
    imports: a fixed delay would be too early on a slow start and too late on a fast one); (code, stderr)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    while not _importing_the_renderer(child.pid) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    assert child.poll() is None, "the command ended before it loaded the renderer"
    child.send_signal(signum)
    out, err = child.communicate(timeout=120)
    return child.returncode, err


# `doctor` imports Mitsuba and the rendering stack (a second or more) before it does anything; `scenes` and
# `--help` are done in a tenth of a second since issue 29, too soon to be stopped "during the imports"
@pytest.mark.parametrize("command", [[sys.executable, "-m", "compare", "doctor"],
                                     [sys.executable, "-c", CONSOLE_SCRIPT, "doctor"]],
                         ids=["python -m compare", "lightgap console script"])
def test_ctrl_c_during_the_imports_is_one_line(command):
    """SIGINT while `python -m compare doctor` (or the `lightgap` script) loads drjit's native library -> 'lightgap: interrupted', exit 130, no traceback"""
    code, err = stopped_early(command, signal.SIGINT)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 130 and lines == ["lightgap: interrupted"], (code, err[-2000:])


def test_sigterm_during_the_imports_is_one_line():
    """SIGTERM while `python -m compare doctor` loads drjit's native library -> 'lightgap: terminated', exit 143 (as later in a command)"""
    code, err = stopped_early([sys.executable, "-m", "compare", "doctor"], signal.SIGTERM)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 143 and lines == ["lightgap: terminated"], (code, err[-2000:])


def test_importing_compare_as_a_library_keeps_pythons_ctrl_c():
    """`python -c 'import compare'` (a notebook, a script) -> SIGINT's handler is still Python's default (KeyboardInterrupt)"""
    probe = "import signal, compare; print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)"
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "True", out.stderr[-2000:]
