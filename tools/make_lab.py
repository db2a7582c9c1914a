"""Write the lab's two notebooks from their one source, examples/lab/lab-local-vs-global.py.

    PYTHONPATH=$PWD .venv/bin/python tools/make_lab.py            # writes both notebooks
    PYTHONPATH=$PWD .venv/bin/python tools/make_lab.py --check    # exit 1 if they are not the source's

The source is a Python file of cells, each starting with a line ``# %% KIND``:

- ``md``: markdown (each line's leading ``# `` removed);
- ``code``: code both notebooks share;
- ``solution NAME``: exercise NAME's answer (the solutions notebook);
- ``blank``: the student's version of the solution just before it (``# your code here`` and a
  placeholder that makes the check fail);
- ``check``: the hidden check (and figure) after an exercise, in both notebooks.

``examples/lab-local-vs-global.ipynb`` gets the blank cells (tag ``exercise``), ``examples/
lab-local-vs-global-solutions.ipynb`` the solutions (tag ``solution``); both tag an exercise's
cell with its NAME and the checks ``check``. Cell ids are derived from the position, so writing
twice gives the same files byte for byte.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "examples" / "lab" / "lab-local-vs-global.py"
STUDENT = ROOT / "examples" / "lab-local-vs-global.ipynb"
SOLUTIONS = ROOT / "examples" / "lab-local-vs-global-solutions.ipynb"
KINDS = ("md", "code", "solution", "blank", "check")


def parse(text: str) -> list[tuple[str, str, str]]:
    """The source's cells: (kind, name, body) in order; the lines before the first cell are a comment."""
    cells, kind, name, lines = [], None, "", []
    for line in text.splitlines():
        if line.startswith("# %%"):
            if kind is not None:
                cells.append((kind, name, "\n".join(lines).strip("\n")))
            words = line[4:].split()
            if not words or words[0] not in KINDS:
                raise SystemExit(f"make_lab: unknown cell kind in {line!r} (valid: {', '.join(KINDS)})")
            kind, name, lines = words[0], (words[1] if len(words) > 1 else ""), []
        elif kind is not None:
            lines.append(line)
    if kind is not None:
        cells.append((kind, name, "\n".join(lines).strip("\n")))
    for i, (kind, _, _) in enumerate(cells):
        if kind == "blank" and (i == 0 or cells[i - 1][0] != "solution"):
            raise SystemExit(f"make_lab: cell {i}: a blank cell must follow its solution")
        if kind == "solution" and (i + 1 >= len(cells) or cells[i + 1][0] != "blank"):
            raise SystemExit(f"make_lab: cell {i}: solution '{cells[i][1]}' has no blank cell after it")
    return cells


def _markdown(body: str) -> str:
    return "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in body.splitlines())


def _cell(kind: str, source: str, index: int, tags: list[str], hidden: bool = False) -> dict:
    cell_id = hashlib.sha1(f"{index}:{kind}".encode()).hexdigest()[:8]
    lines = source.splitlines(keepends=True)
    metadata = {}
    if hidden:
        metadata["jupyter"] = {"source_hidden": True}
    if tags:
        metadata["tags"] = tags
    if kind == "markdown":
        return {"cell_type": "markdown", "id": cell_id, "metadata": metadata, "source": lines}
    return {"cell_type": "code", "execution_count": None, "id": cell_id, "metadata": metadata, "outputs": [],
            "source": lines}


def notebook(cells, student: bool) -> dict:
    """The notebook for students (blank exercises) or with the solutions."""
    out = []
    for index, (kind, name, body) in enumerate(cells):
        if kind == "md":
            out.append(_cell("markdown", _markdown(body), index, []))
        elif kind == "code":
            out.append(_cell("code", body, index, []))
        elif kind == "check":
            out.append(_cell("code", body, index, ["check"], hidden=True))
        elif (kind == "solution") != student:         # solution for the solutions, blank for the students
            exercise = name if kind == "solution" else cells[index - 1][1]
            out.append(_cell("code", body, index, ["exercise" if student else "solution", exercise]))
    return {"cells": out, "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python",
                                                      "name": "python3"}, "language_info": {"name": "python"}},
            "nbformat": 4, "nbformat_minor": 5}


def render(nb: dict) -> str:
    return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that the notebooks are up to date")
    args = parser.parse_args(argv)
    cells = parse(SOURCE.read_text(encoding="utf-8"))
    stale = []
    for path, student in ((STUDENT, True), (SOLUTIONS, False)):
        text = render(notebook(cells, student))
        if args.check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(path.name)
        else:
            path.write_text(text, encoding="utf-8")
    if stale:
        print(f"make_lab: {', '.join(stale)} differ from {SOURCE.name}: run tools/make_lab.py", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
