"""What lightgap's HTML pages share: the templates in ``compare/pages/templates`` and the assets they load.

The lecture report (:mod:`compare.lecture.report`), the research report (:mod:`compare.research.page`)
and a sweep's page (:mod:`compare.sweep.page`) render their templates through :func:`templates`;
the two that wipe, flicker and change exposure load ``lecture.js``/``lecture.css``, which
:func:`write_assets` copies beside the page (a page loads nothing from the internet).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import jinja2

from local_shading import atomic

__all__ = ["ASSETS", "templates", "write_assets"]

ASSETS = ("lecture.js", "lecture.css")


def templates() -> jinja2.Environment:
    """The jinja2 environment of ``compare/pages/templates``, HTML autoescaped."""
    return jinja2.Environment(loader=jinja2.PackageLoader("compare.pages", "templates"),
                              autoescape=jinja2.select_autoescape(["html"]))


def write_assets(out: Path) -> None:
    """The pages' script and style into ``out/assets/``."""
    for name in ASSETS:
        text = resources.files("compare.pages").joinpath("templates", name).read_text(encoding="utf-8")
        with atomic.open_text(Path(out) / "assets" / name) as f:
            f.write(text)
