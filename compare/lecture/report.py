"""The HTML report: the lighting lecture section by section, then every teaching scene measured.

``write(out_dir, quality=...)`` builds the lecture's sections (:mod:`compare.lecture`:
concept, formula, figures, numbers, checked captions, commands), then runs
:func:`compare.studies.comparison.run` per teaching scene (local methods against the path-traced
reference, with the bounce ladder), and writes ``index.html`` from
``templates/lecture.html`` with its script and style in ``assets/``, and ``slides.html`` from
``templates/slides.html``: the same sections, one figure per screen, arrow keys to move. Everything is
relative to ``out_dir``, so the folder can be copied or opened from ``file://`` as it is;
nothing is fetched from the network. ``sections.json`` keeps every claim with the values
it was checked on.
"""

from __future__ import annotations

import datetime
import json
import time
from pathlib import Path

import local_shading
import mitsuba_scenes
from local_shading import atomic

from .. import lecture, pages
from ..engine.methods import parse
from ..engine.render import versions
from ..engine.store import Store
from ..engine.util import check_output_dir, json_safe
from ..engine import numbers
from ..image import plots
from ..metrics import DEFAULT_METRICS, METRICS
from ..studies import analysis, comparison
from . import formulas, glossary, quality as quality_mod
from .context import scene_reference

__all__ = ["CAPTIONS", "DEFAULT_SCENES", "headline", "REPORT_METRICS", "SCENE_METHODS", "scene_section", "write"]

DEFAULT_SCENES = ("cornell-box", "cornell-box-point", "apple", "indirect-room", "mirror-and-glass",
                  "shading-modes", "multiple-lights")
# the local methods each scene is shown with (default: local alone)
SCENE_METHODS = {
    "mirror-and-glass": ("local", "whitted"),          # mirrors and glass need recursion
    "shading-modes": ("local", "local:shading=gouraud", "local:shading=flat"),
}
# the scene tables' columns: the missing light twice, that of the surfaces (lamp left out) first
REPORT_METRICS = ("missing_reflected",) + DEFAULT_METRICS
CAPTIONS = {"local": "local illumination (ray casting)", "whitted": "recursive ray tracing (Whitted)",
            "local:shading=gouraud": "local, Gouraud shading", "local:shading=flat": "local, flat shading"}


def headline(local_row, reference) -> str:
    """'local misses X % of the light surfaces reflect (Y % of all of it) and is N× faster', with both
    times (``local_row``: a comparison Row). The reflected share leads: the lamp's own pixels are
    emitted light every method shows alike."""
    speed = reference.seconds / max(local_row.seconds, 1e-9)
    reflected = local_row.values.get("missing_reflected", float("nan"))
    lead = "" if reflected != reflected else f"{100 * reflected:.0f} % of the light that surfaces reflect ("
    tail = "" if not lead else ", counting the lamp's own pixels)"
    return (f"local misses {lead}{100 * local_row.values['missing_energy']:.0f} % of {'all ' if lead else ''}"
            f"the light{tail} and is {speed:.0f}× faster ({local_row.seconds:.2f} s at {local_row.spp} spp "
            f"against {reference.seconds:.2f} s for the path-traced reference at {reference.spp} spp)")


def ladder_text(rows) -> str:
    """The bounce ladder in words: the share of the last rung's light at each path length, the lamp alone first."""
    total = rows[-1]["energy"] or 1.0
    words = {1: "the lamp alone", 2: "+ direct light"}
    parts = [f"{words.get(r['depth'], 'max_depth ' + str(r['depth']))}: {100 * r['energy'] / total:.1f} %"
             for r in rows]
    return ("; ".join(parts) + f" of the light of the last rung (max_depth {rows[-1]['depth']}), not of an unbounded "
            "path tracer (§3's ladder divides by that, so its shares are a little lower).")


def scene_section(name: str, out: Path, store: Store, resolution, spp: int, ref_spp: int,
                  ladder_spp: int, say, cap: int | None = None) -> dict:
    methods = list(SCENE_METHODS.get(name, ("local",)))
    folder = out / "scenes" / name      # not reports/NAME: that is where `lightgap compare` writes
    ref, done = scene_reference(name, store, resolution, methods, spp, ref_spp, cap or ref_spp)
    say(f"{name}: reference {done.text()}")
    result = comparison.run(name, methods, spp=spp, ref_spp=ref_spp, resolution=resolution, store=store,
                            out_dir=folder, progress=lambda m: say(f"{name}: {m}"), given_reference=ref)
    say(f"{name}: bounce ladder")
    ladder = analysis.bounce_ladder(store, result.scene, spp=ladder_spp, max_depth=8, first_depth=1)
    plots.ladder_png(folder / "bounces.png", ladder, f"{name}: light added by each bounce")
    d = mitsuba_scenes.describe(name)
    local = result.rows[0]
    images = [("reference.png", "global illumination (path tracing)")]
    images += [(f"{parse(m).slug}.png", CAPTIONS.get(m, m)) for m in methods]
    images += [("indirect.png", "what local misses: global − local"),
               ("local.signed.png", "signed error of local (blue: too dark)")]
    if result.ambient_fit:
        images.append(("local_fitted_ambient.png",
                       f"local + the ambient term fitted to this path-traced reference "
                       f"(I_a = {result.ambient_fit['ambient']:.3g})"))
    return {
        "name": name, "title": d["title"], "look": d["look"], "concepts": d["concepts"],
        "images": [(f"scenes/{name}/{f}", caption) for f, caption in images],
        "ladder": f"scenes/{name}/bounces.png",
        "ladder_text": ladder_text(ladder),
        "headline": headline(local, result.reference) if "missing_energy" in local.values else "",
        "rows": [{"method": r.method, "side": r.side, "spp": r.spp, "seconds": numbers.cell(r.seconds),
                  "values": [(numbers.cell(r.values[m]), numbers.cell(r.uncertainty[m]) if m in r.uncertainty else "")
                             for m in REPORT_METRICS]}
                 for r in result.rows],
        "ambient": None if not result.ambient_fit else {
            "value": numbers.cell(result.ambient_fit["ambient"]),
            "values": [numbers.cell(result.ambient_fit.get(m, float("nan"))) for m in REPORT_METRICS]},
        "noise": {k: numbers.cell(v) for k, v in result.reference_noise.items()},
        "ref_spp": result.reference.spp,
        "convergence": done.as_dict(), "convergence_text": done.text(),
        "width": int(ref.image.shape[1]), "height": int(ref.image.shape[0]),
    }


def write(scenes=DEFAULT_SCENES, out_dir="reports", resolution=None, spp: int | None = None,
          ref_spp: int | None = None, ladder_spp: int | None = None, store: Store | None = None, progress=None,
          quality="standard", sections=None, progress_bar: bool = False) -> Path:
    """Render and write the report; returns the path of ``index.html``.

    ``quality`` (draft | standard | final) sets the image size and sample counts; ``resolution``,
    ``spp``, ``ref_spp`` and ``ladder_spp`` override it for the scene pages. ``sections``: the
    lecture's section ids (default all; ``[]`` for none); ``scenes``: the teaching scenes measured
    after them (``[]`` for none)."""
    started = time.perf_counter()
    say = progress or (lambda message: None)
    q = quality_mod.get(quality)
    out = check_output_dir(out_dir)
    store = store or Store()
    for name in scenes:
        mitsuba_scenes.get(name)          # fail on a bad name before rendering anything
    section_ids = lecture.parse_sections(sections) if sections != [] else []
    resolutions = []
    built, references = (lecture.build(out, q, section_ids, store, progress=progress_bar, say=say,
                                       manifest=resolutions) if section_ids else ([], {}))
    spp, ref_spp, ladder_spp = spp or q.spp, ref_spp or q.ref_spp, ladder_spp or q.ladder_spp
    scene_pages = []
    for n in scenes:
        res = resolution or "x".join(map(str, q.resolution(n)))
        scene_pages.append(scene_section(n, out, store, res, spp, ref_spp, ladder_spp, say, q.ref_cap))
    pages.write_assets(out)
    env = pages.templates()
    backend = local_shading.BACKEND
    headlines = [s.values["headline"] for s in built if "headline" in s.values]
    references = sorted(references.items())
    manifest = [dict(zip(("section", "scene", "method", "width", "height"), r)) for r in resolutions]
    manifest += [{"section": "scenes", "scene": s["name"], "method": "all", "width": s["width"], "height": s["height"]}
                 for s in scene_pages]
    page = env.get_template("lecture.html").render(
        tex_of=formulas.tex_of, sections=built, scenes=scene_pages, headlines=headlines, references=references, glossary=glossary.ENTRIES, quality=q,
        metrics=[(m, METRICS[m].summary, METRICS[m].better) for m in REPORT_METRICS],
        date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), versions=versions(),
        backend=f"{backend.variant}, LLVM {backend.llvm_version or '—'}",
        build_seconds=f"{time.perf_counter() - started:.0f}")
    with atomic.open_text(out / "sections.json") as f:
        json.dump(json_safe({"quality": q.name, "sections": [s.as_dict() for s in built], "renders": manifest,
                             "references": {k: {"spp": r[0], "seconds": r[1], "noise": r[2],
                                                "convergence": r[3].as_dict() if r[3] else None}
                                            for k, r in references}}), f, indent=1)
    path = out / "index.html"
    with atomic.open_text(path) as f:
        f.write(page)
    slides = env.get_template("slides.html").render(tex_of=formulas.tex_of, sections=built)
    with atomic.open_text(out / "slides.html") as f:       # the same sections, one figure per screen
        f.write(slides)
    return path
