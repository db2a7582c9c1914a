"""The lecture on the page: one section per topic of the lighting lecture, in the lecture's order.

Each section module has ``build(ctx) -> Section``: the concept in plain sentences, the
formula (typeset offline), figures rendered through the store, measured numbers, claims
checked against those numbers, and the command that makes the figure.
:func:`build` runs them all twice — a dry pass that only counts the renders (so the
progress bar's ETA covers everything) and the real one — and returns the sections.
"""

from __future__ import annotations

import importlib

from tqdm import tqdm

from local_shading.errors import InputError

from .. import metrics
from ..engine.store import Store
from . import quality as quality_mod
from .context import Context

__all__ = ["build", "module", "parse_sections", "SECTIONS"]

# id -> module, in the lecture's order
SECTIONS = {
    "light-meets-matter": "light_matter",
    "global-vs-local": "global_local",
    "path-by-path": "path_by_path",
    "ray-casting": "ray_casting",
    "reflectance": "reflectance",
    "phong": "phong_terms",
    "emission": "emission",
    "light-sources": "light_sources",
    "shading": "shading_modes",
    "global-illumination": "gi_phenomena",
    "radiosity": "radiosity_method",
    "transport": "transport",
}


def module(section_id: str):
    if section_id not in SECTIONS:
        raise InputError(f"unknown section '{section_id}' (valid: {', '.join(SECTIONS)})")
    return importlib.import_module(f"{__name__}.{SECTIONS[section_id]}")


def parse_sections(sections) -> list[str]:
    if sections is None:
        return list(SECTIONS)
    if isinstance(sections, str):
        sections = [s.strip() for s in sections.split(",") if s.strip()]
    for s in sections:
        module(s)
    return list(sections)


def build(out, quality="standard", sections=None, store: Store | None = None, progress: bool = True,
          say=None, manifest: list | None = None) -> tuple[list, dict]:
    """Render and assemble the ``sections`` (ids; default all) into ``out``.

    Returns (Section objects, {scene: (spp, seconds, noise, Convergence)} of every path-traced
    reference used). ``manifest``, when given, receives (section, scene, method, width, height) of
    every render the sections made."""
    q = quality_mod.get(quality)
    ids = parse_sections(sections)
    store = store or Store()
    dry = Context(out, q, store, dry=True)
    for sid in ids:
        dry.section = sid
        try:
            module(sid).build(dry)
        except InputError:
            raise
        except Exception as exc:   # planning is best effort: the real pass below reports real errors
            if say:
                say(f"{sid}: could not plan its renders ({type(exc).__name__}: {exc})")
    total = sum(w for _, w, _ in dry.planned)
    fresh = sum(1 for _, _, cached in dry.planned if not cached)
    if say:
        say(f"{len(dry.planned)} renders planned ({fresh} not in the cache), quality {q.name}")
    with tqdm(total=max(round(total, 3), 0.001), unit="Msample", disable=not progress, dynamic_ncols=True,
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} Msamples [{elapsed}<{remaining}] {postfix}") as bar:
        ctx = Context(out, q, store, bar=bar)
        built = []
        with metrics.memo.remembering(store.metrics_root):     # figures and images drawn last time are kept
            for sid in ids:
                ctx.section = sid
                built.append(module(sid).build(ctx))
        bar.update(max(0.0, bar.total - bar.n))
    if manifest is not None:
        manifest.extend(ctx.resolutions)
    return built, ctx.references
