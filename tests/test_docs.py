"""The docs a newcomer enters by: README.md short, its links alive, docs/METHODS.md generated."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from compare.engine import methods

ROOT = Path(__file__).resolve().parents[1]
README_MAX_LINES = 150
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def _links(path: Path) -> list:
    return [m.group(1) for m in LINK.finditer(path.read_text(encoding="utf-8")) if "://" not in m.group(1)]


def test_readme_is_at_most_150_lines():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines; move sections to docs/"


def test_every_link_of_the_readme_and_docs_exists():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    dead = [f"{page.relative_to(ROOT)} -> {target}" for page in pages for target in _links(page)
            if not (page.parent / target).exists()]
    assert not dead, "links to missing files: " + ", ".join(dead)


def test_readme_links_every_docs_page():
    linked = {Path(t).name for t in _links(ROOT / "README.md") if t.startswith("docs/")}
    pages = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert linked, "README.md links no docs/*.md"
    assert pages <= linked, "docs pages the README does not link: " + ", ".join(sorted(pages - linked))


def test_methods_doc_is_the_registry_output():
    text = (ROOT / "docs" / "METHODS.md").read_text(encoding="utf-8")
    assert text == methods.markdown(), "docs/METHODS.md is stale: lightgap methods > docs/METHODS.md"


def test_methods_doc_states_every_option_with_a_description_and_a_range():
    missing = [f"{name}.{key}" for name, spec in methods.SPECS.items() for key, option in spec.options.items()
               if not option.doc or not methods.option_range(option)]
    assert not missing, "options without a description or a range: " + ", ".join(missing)
    assert all(spec.doc for spec in methods.SPECS.values())


def test_lightgap_methods_prints_the_table():
    done = subprocess.run([sys.executable, "-m", "compare", "methods"], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == methods.markdown()
    assert "| `light_samples` | int | 1 .. 256 | 4 |" in done.stdout


def _doc_commands() -> list:
    """Every ``lightgap ...`` line of a shell block in README.md and docs/*.md (continuations joined)."""
    found = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = re.sub(r"\\\n\s*", " ", page.read_text(encoding="utf-8"))
        for block in re.findall(r"```sh\n(.*?)```", text, re.S):
            for line in block.splitlines():
                match = re.search(r"(?:^|\s)(?:\.venv/bin/)?lightgap (.*)$", line)
                if match:
                    found.append((page.name, match.group(1)))
    return found


def test_every_documented_command_parses():
    import shlex
    from compare.cli.lightgap import UsageError, build_parser
    parser = build_parser()
    commands = _doc_commands()
    assert len(commands) >= 30
    bad = []
    for page, line in commands:
        try:
            parser.parse_args(shlex.split(line, comments=True))
        except (SystemExit, UsageError):      # argparse's exit, or the CLI's one-line usage error
            bad.append(f"{page}: lightgap {line}")
    assert not bad, "documented commands the parser refuses: " + "; ".join(bad)
