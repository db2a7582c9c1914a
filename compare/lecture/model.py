"""What a section is on the page: concept, formulas, figures, numbers, claims, commands."""

from __future__ import annotations

import dataclasses

__all__ = ["Figure", "Panel", "Section"]


@dataclasses.dataclass
class Panel:
    src: str                 # PNG path relative to the report folder
    label: str               # what it is (method, parameter value)
    detail: str = ""         # spp, seconds, ... (burned into exported figures)


@dataclasses.dataclass
class Figure:
    id: str
    title: str
    panels: list = dataclasses.field(default_factory=list)   # images that can be wiped/flickered
    plot: str | None = None          # a matplotlib figure (PNG) instead of panels
    plot_svg: str | None = None
    caption: str = ""
    exposure: float = 0.0            # EV the panels were written at
    compare: bool = True             # show the wipe/flicker tool over the panels
    slider: dict | None = None       # {"name", "values", "rows": [{"label", "srcs"}]}
    alt: str = ""                    # what the figure shows, for a reader who cannot see it (default: its title)

    @property
    def alt_text(self) -> str:
        return self.alt or f"{self.title}. {self.caption}".strip()


@dataclasses.dataclass
class Section:
    id: str
    number: int
    title: str
    concept: list                                          # two or three plain sentences
    formulas: list = dataclasses.field(default_factory=list)   # (caption, svg text)
    figures: list = dataclasses.field(default_factory=list)
    numbers: list = dataclasses.field(default_factory=list)    # (name, value text, note)
    claims: list = dataclasses.field(default_factory=list)
    commands: list = dataclasses.field(default_factory=list)
    notes: list = dataclasses.field(default_factory=list)
    code: str = ""                                         # annotated pseudo-code
    values: dict = dataclasses.field(default_factory=dict)     # raw measured numbers (JSON, tests)

    def as_dict(self) -> dict:
        return {"id": self.id, "number": self.number, "title": self.title,
                "claims": [c.as_dict() for c in self.claims], "values": self.values,
                "figures": [{"id": f.id, "title": f.title, "caption": f.caption, "exposure": f.exposure, "alt": f.alt_text,
                             "panels": [dataclasses.asdict(p) for p in f.panels], "plot": f.plot}
                            for f in self.figures],
                "commands": self.commands}
