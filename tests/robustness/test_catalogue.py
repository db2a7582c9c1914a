"""The catalogue itself: every robustness test documents its case, and the README lists them all."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import catalogue  # noqa: E402


def test_every_case_has_a_one_line_docstring():
    """a robustness test without an 'input or fault -> expected behaviour' docstring -> this test fails, naming it."""
    rows = catalogue.cases()
    assert rows and all(fault and expected for fault, expected, _ in rows)


def test_the_readme_is_generated_from_the_tests():
    """tests/robustness/README.md out of date with the tests' docstrings -> this test fails (run tools/catalogue.py)."""
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "catalogue.py"), "--check"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
