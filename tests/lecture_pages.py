"""The lecture's draft page of a few sections, as the section tests read it: the folder, the page's text and
``sections.json`` by section id."""

import html
import json

from compare.lecture import report


def write_draft(tmp_path_factory, store, name: str, sections: list[str]):
    """Build ``sections`` at draft quality into a new folder ``name``: (folder, page text, {id: section})."""
    out = tmp_path_factory.mktemp(name)
    path = report.write([], out, quality="draft", sections=sections, store=store)
    data = json.loads((out / "sections.json").read_text())
    return out, html.unescape(path.read_text()), {s["id"]: s for s in data["sections"]}


def figure_of(section: dict, figure_id: str) -> dict:
    return next(f for f in section["figures"] if f["id"] == figure_id)


def claim_of(section: dict, start: str) -> dict:
    return next(c for c in section["claims"] if c["text"].startswith(start))
