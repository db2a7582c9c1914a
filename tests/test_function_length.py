"""No function over 60 lines in the packages (BRIEF: "no function over 60 lines"), checked with ``ast``.

A function's length is its ``def`` line to its last line, decorators excluded, nested functions
counted in their parent too. ``ALLOWED`` names each exception with its reason; the list may only
shrink: an entry whose function is back under the limit (or gone) fails as well, so it is removed.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("compare", "local_shading", "global_shading", "mitsuba_scenes")
LIMIT = 60

ALLOWED = {
    "compare/metrics/ciede2000.py:delta_e2000": "one formula (Sharma, Wu & Dalal 2005), read top to bottom",
}


def _lengths() -> dict:
    found = {}
    for top in PACKAGES:
        for path in sorted((ROOT / top).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            rel = path.relative_to(ROOT).as_posix()
            for node in ast.walk(tree):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    key = f"{rel}:{node.name}"
                    found[key] = max(found.get(key, 0), node.end_lineno - node.lineno + 1)
    return found


LENGTHS = _lengths()


def test_no_function_over_the_limit():
    long = sorted(f"{key} ({n} lines)" for key, n in LENGTHS.items() if n > LIMIT and key not in ALLOWED)
    assert not long, f"functions over {LIMIT} lines (split them): " + ", ".join(long)


def test_allow_list_only_shrinks():
    stale = sorted(key for key in ALLOWED if LENGTHS.get(key, 0) <= LIMIT)
    assert not stale, "no longer over the limit, remove from ALLOWED: " + ", ".join(stale)


def test_the_measure_counts_lines():
    tree = ast.parse("def f():\n" + "    x = 1\n" * 61)
    node = tree.body[0]
    assert node.end_lineno - node.lineno + 1 == 62
