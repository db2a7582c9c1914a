"""HTML reports: for each teaching scene, local next to global, what local misses, and the numbers.

``write(scenes, out_dir)`` runs :func:`compare.comparison.run` per scene (local methods
against the path-traced reference), adds the bounce ladder (how much each bounce of light
adds) as a bar chart, and writes ``index.html`` from ``templates/report.html`` with every
image beside it. Everything is relative to ``out_dir``, so the folder can be copied or
served as it is; nothing is fetched from the network.
"""

from __future__ import annotations

import datetime
import html
from pathlib import Path

import jinja2

import mitsuba_scenes

from . import analysis, atomic, comparison, plots
from .util import check_output_dir
from .metrics import DEFAULT_METRICS, METRICS
from .store import Store

DEFAULT_SCENES = ("cornell-box", "cornell-box-point", "apple", "indirect-room", "mirror-and-glass",
                  "shading-modes", "multiple-lights")
# the local methods each scene is shown with (default: local alone)
SCENE_METHODS = {
    "mirror-and-glass": ("local", "whitted"),          # mirrors and glass need recursion
    "shading-modes": ("local", "local:shading=gouraud", "local:shading=flat"),
}
CAPTIONS = {"local": "local illumination (ray casting)", "whitted": "recursive ray tracing (Whitted)",
            "local:shading=gouraud": "local, Gouraud shading", "local:shading=flat": "local, flat shading"}


def _format(value) -> str:
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "∞" if value > 0 else "−∞"
        return f"{value:.4g}"
    return html.escape(str(value))


def scene_section(name: str, out: Path, store: Store, resolution, spp: int, ref_spp: int,
                  ladder_spp: int, say) -> dict:
    methods = list(SCENE_METHODS.get(name, ("local",)))
    folder = out / name
    result = comparison.run(name, methods, spp=spp, ref_spp=ref_spp, resolution=resolution, store=store,
                            out_dir=folder, progress=lambda m: say(f"{name}: {m}"))
    say(f"{name}: bounce ladder")
    ladder = analysis.bounce_ladder(store, result.scene, spp=ladder_spp, max_depth=8)
    plots.ladder_png(folder / "bounces.png", ladder, f"{name}: light added by each bounce")
    d = mitsuba_scenes.describe(name)
    local = result.rows[0]
    from .methods import parse
    images = [("reference.png", "global illumination (path tracing)")]
    images += [(f"{parse(m).slug}.png", CAPTIONS.get(m, m)) for m in methods]
    images += [("indirect.png", "what local misses: global − local"),
               ("local.signed.png", "signed error of local (blue: too dark)")]
    if result.ambient_fit:
        images.append(("local_fitted_ambient.png",
                       f"local + the best ambient term (I_a = {result.ambient_fit['ambient']:.3g})"))
    return {
        "name": name, "title": d["title"], "look": d["look"], "concepts": d["concepts"],
        "images": [(f"{name}/{f}", caption) for f, caption in images],
        "ladder": f"{name}/bounces.png",
        "headline": f"local illumination misses {100 * local.values['missing_energy']:.0f} % of the light "
                    f"(FLIP {local.values['flip']:.3f})" if "flip" in local.values else "",
        "rows": [{"method": r.method, "side": r.side, "spp": r.spp, "seconds": _format(r.seconds),
                  "values": [(_format(r.values[m]), _format(r.uncertainty[m]) if m in r.uncertainty else "")
                             for m in DEFAULT_METRICS]}
                 for r in result.rows],
        "ambient": None if not result.ambient_fit else {
            "value": _format(result.ambient_fit["ambient"]),
            "values": [_format(result.ambient_fit[m]) for m in DEFAULT_METRICS]},
        "noise": {k: _format(v) for k, v in result.reference_noise.items()},
        "ref_spp": result.reference.spp,
    }


def write(scenes=DEFAULT_SCENES, out_dir="reports", resolution=128, spp: int = 16, ref_spp: int = 512,
          ladder_spp: int = 32, store: Store | None = None, progress=None) -> Path:
    """Render and write the report; returns the path of ``index.html``."""
    import local_shading
    from .render import versions
    say = progress or (lambda message: None)
    out = check_output_dir(out_dir)
    store = store or Store()
    for name in scenes:
        mitsuba_scenes.get(name)          # fail on a bad name before rendering anything
    sections = [scene_section(n, out, store, resolution, spp, ref_spp, ladder_spp, say) for n in scenes]
    env = jinja2.Environment(loader=jinja2.PackageLoader("compare", "templates"),
                             autoescape=jinja2.select_autoescape(["html"]))
    backend = local_shading.BACKEND
    page = env.get_template("report.html").render(
        sections=sections, metrics=[(m, METRICS[m].summary, METRICS[m].better) for m in DEFAULT_METRICS],
        date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), versions=versions(),
        backend=f"{backend.variant}, LLVM {backend.llvm_version or '—'}", spp=spp)
    path = out / "index.html"
    with atomic.open_text(path) as f:
        f.write(page)
    return path
