"""Figures for slides: each figure of a section (or a scene's comparison) as PNG, PDF and SVG with its caption.

Labels are burned into the picture (method, spp, seconds, parameter values), so a figure
pasted on a slide still says what it shows; the figure's own title, caption and alt text go into
``FIGURE.txt`` beside it, and the section's checked claims (with their rules) into
``SECTION-claims.txt``: one figure's text is not the whole section's.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from local_shading import atomic

from .. import metrics
from ..image.io import srgb
from ..studies import comparison
from . import figures
from .context import exposure_for, scene_reference

__all__ = ["FORMATS", "scene_figure", "section_figures"]

FORMATS = ("svg", "pdf")


def section_figures(section, report_dir: Path, out: Path) -> list[Path]:
    """Export every figure of ``section`` (built into ``report_dir``) to ``out``; returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    files = []
    claims = "\n".join(f"- {c.sentence} [{c.rule}]" for c in section.claims)
    for f in section.figures:
        stem = out / f"{section.id}-{f.id}"
        if f.panels:
            files += figures.strip(stem.with_suffix(".png"), [report_dir / p.src for p in f.panels],
                                   [p.label for p in f.panels], [p.detail for p in f.panels], f.title,
                                   columns=min(len(f.panels), 4 if len(f.panels) > 4 else len(f.panels)),
                                   formats=FORMATS)
        elif f.slider:
            rows = f.slider["rows"]
            images = [report_dir / src for row in rows for src in row["srcs"]]
            labels = [f"{row['label']}" for row in rows for _ in row["srcs"]]
            details = [f"{f.slider['name']}: {v}" for _ in rows for v in f.slider["values"]]
            files += figures.strip(stem.with_suffix(".png"), images, labels, details, f.title,
                                   columns=len(f.slider["values"]), formats=FORMATS)
        elif f.plot:
            for suffix in (".png", ".svg", ".pdf"):
                source = (report_dir / f.plot).with_suffix(suffix)
                if source.is_file():
                    with atomic.target(stem.with_suffix(suffix)) as tmp:
                        shutil.copyfile(source, tmp)
                    files.append(stem.with_suffix(suffix))
        caption = f"{f.title}\n\n{f.caption}".strip() + f"\n\nAlt: {f.alt_text}\n"
        with atomic.open_text(stem.with_suffix(".txt")) as handle:
            handle.write(caption)
        files.append(stem.with_suffix(".txt"))
    if claims:
        path = out / f"{section.id}-claims.txt"
        with atomic.open_text(path) as handle:
            handle.write(claims + "\n")
        files.append(path)
    return files


def scene_figure(scene: str, out: Path, quality, store) -> list[Path]:
    """A scene as local | path | signed colour error (with its colour bar), labelled, with a caption."""

    resolution = "x".join(map(str, quality.resolution(scene)))
    given, _ = scene_reference(scene, store, resolution, ["local"], quality.spp, quality.ref_spp, quality.ref_cap)
    result = comparison.run(scene, ["local"], spp=quality.spp, ref_spp=quality.ref_spp, resolution=resolution,
                            store=store, out_dir=out / f"{scene}-data", write_error_maps=False, fit_ambient=False,
                            given_reference=given)
    local, reference = result.renders["local"], result.reference
    ev = exposure_for(reference.image, 99.0)
    signed, limit = figures.signed_colour(local.image, reference.image, ev)
    row = result.rows[0].values
    speed = reference.seconds / max(local.seconds, 1e-9)
    caption = (f"{scene}: local is {speed:.0f}× faster ({local.seconds:.2f} s, {local.spp} spp, against "
               f"{reference.seconds:.2f} s, {reference.spp} spp) and misses {100 * row['missing_energy']:.0f} % of "
               f"the light (FLIP {row.get('flip', float('nan')):.3f}). Images at {ev:+.1f} EV; the error map shows "
               f"path − local per channel, grey = 0, full scale ±{limit:.3g}.")
    files = figures.strip(out / f"{scene}.png", [srgb(local.image, ev), srgb(reference.image, ev), signed],
                          ["local (ray casting)", "path tracing", "path − local (colour)"],
                          [f"{local.spp} spp · {local.seconds:.2f} s", f"{reference.spp} spp · {reference.seconds:.2f} s",
                           f"±{limit:.3g} per channel"], scene, formats=FORMATS)
    signed_y = metrics.luminance(reference.image) - metrics.luminance(local.image)
    top = float(np.percentile(np.abs(signed_y), 99.0)) or 1e-6
    files += figures.colourbar_map(out / f"{scene}-missing.png", signed_y, "Y(path) − Y(local) (radiance)",
                                   "RdBu", -top, top, f"{scene}: light local misses (red) or adds (blue)",
                                   formats=FORMATS)
    with atomic.open_text(out / f"{scene}.txt") as handle:
        handle.write(caption + "\n")
    return files + [out / f"{scene}.txt"]
