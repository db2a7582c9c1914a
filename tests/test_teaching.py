"""docs/TEACHING.md: every command in its table runs, as a user types it, at a tiny image size."""

import re
import shlex
from pathlib import Path

import pytest

from compare.cli import main

ROOT = Path(__file__).resolve().parents[1]
PREFIX = ".venv/bin/lightgap"


def commands() -> list[str]:
    text = (ROOT / "docs" / "TEACHING.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("|") and "`" in line]
    found = []
    for row in rows:
        cell = row.strip("|").split("|")[-1]
        found += re.findall(r"`([^`]+)`", cell)
    return found


def tiny(words: list[str], out: Path) -> list[str]:
    """The same command at a tiny size, writing under ``out``: sizes and sample counts appended (the last
    value of an option wins in argparse), output paths moved into ``out``."""
    command = words[0]
    words = [str(out / Path(w).name) if prev in ("-o", "--out") else w for prev, w in zip([""] + words, words)]
    extra = {"compare": ["--res", "12", "--spp", "1", "--ref-spp", "2", "--out", str(out / "compare")],
             "render": ["--res", "12", "--spp", "1"],
             "converge": ["--res", "12", "--spps", "1,2", "--seeds", "1", "--ref-spp", "2", "--out", str(out / "conv")],
             "report": ["--quality", "draft", "--sections", "phong", "--scenes", "none", "--out", str(out / "report")],
             "figure": ["--quality", "draft", "--out", str(out / "figure")]}
    return words + extra.get(command, [])


def test_the_table_has_a_command_per_topic():
    found = commands()
    assert len(found) >= 20
    assert all(c.startswith(PREFIX + " ") for c in found), [c for c in found if not c.startswith(PREFIX)]


@pytest.mark.parametrize("line", commands())
def test_each_command_runs(line, tmp_path, cache_dir):
    words = shlex.split(line)
    assert words[0] == PREFIX
    argv = tiny(words[1:], tmp_path)
    if argv[0] in ("report", "figure"):
        argv += ["--cache", str(cache_dir / "renders")]
    assert main(argv) == 0, argv
