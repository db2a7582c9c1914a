"""A research report, end to end: plan -> per scene (reference, methods, files) -> tables -> page.

:func:`write` never loses a report to one scene: a scene that fails to load or render is
recorded (:class:`Report` ``failures``) and shown on the page, and every other scene is
built. Files, under ``out``::

    index.html                 the page (templates/research.html, assets/ shared with the lecture)
    tables.csv, tables.json    tidy: scene, method, metric, value, plus_minus, spp, seconds, note
    memo.json                  what a re-run into this folder reuses (compare/research/memo.py)
    table.tex                  booktabs: the mean over scenes per method; table-SCENE.tex per scene
    provenance.json            scene hashes, methods, spp, seeds, machine, versions, the command
    scenes/SCENE/              reference and METHOD .exr/.png, .inset.png, .error.png/.exr,
                               .flip.png/.exr (FLIP's map), grid.pdf and grid.png (the figure for a paper)
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

from local_shading import atomic
from local_shading.errors import InputError

from ..engine import folder_lock
from ..engine.store import Store
from ..engine.util import check_output_dir, json_safe
from ..studies import light_paths
from ..image import display
from ..metrics import DEFAULT_METRICS, RELMSE_EPSILON, flip_map, maps
from . import figures, insets, measure, memo as memo_mod, page, plan as plan_mod, provenance, tables

__all__ = ["PANEL_FILES", "Report", "SCENE_FILES_LAYOUT", "write"]


PANEL_FILES = ("image", "inset", "exr", "error", "flip", "flip_exr")   # a panel's files, relative to the out dir
SCENE_FILES_LAYOUT = 2         # the files a scene's memo entry names (2: with the FLIP maps)


@dataclasses.dataclass
class Report:
    path: Path                   # index.html
    results: list                # measure.SceneResult per scene that was built
    failures: list               # (scene label, method label or None, why)
    rows: list                   # the tidy rows
    seconds: dict                # {"renders", "measuring", "scene_files", "total"}: seconds

    def summary_line(self) -> str:
        built = len(self.results)
        lines = [f"{label}{f' ({method})' if method else ''}: {why}" for label, method, why in self.failures]
        return f"built {built} scene(s); {len(self.failures)} failure(s): " + "; ".join(lines)


def _scene_files(out: Path, p, result, say) -> dict:
    """The scene's images, insets, error maps and grid; returns what the page shows of them."""
    scene = result.scene
    folder = out / "scenes" / scene.label
    folder.mkdir(parents=True, exist_ok=True)
    ref = result.reference.image
    images = [m.renders[0].image for m in result.measured]
    errors = [maps.absolute_error(ref, image) for image in images]
    vmax = figures.error_scale(errors)
    if p.inset is not None:
        inset, chosen = p.inset, "given (--inset)"
    else:
        inset = insets.worst_window(sum(errors) if errors else ref.mean(axis=2), insets.auto_size(*scene.size))
        chosen = "automatic: the window where the methods' summed |error| is largest"
    times = insets.factor(inset)
    say(f"{scene.label}: writing images, insets ({inset[2]}x{inset[3]} at {inset[0]},{inset[1]}, x{times}) and the grid")
    shown = [display.encode(image) for image in [ref] + images]       # every picture of it: one display
    coloured = [None] + [figures.false_colour(error, vmax) for error in errors]
    labels = [f"reference: {scene.reference.label}, {p.ref_spp} spp"] + [f"{m.method.label}, {m.spp} spp"
                                                                         for m in result.measured]
    slugs = ["reference"] + [m.method.slug for m in result.measured]
    flips = [None] + [_flip_map(p, result.reference, m, image) for m, image in zip(result.measured, images)]
    panels = [{"label": label, **figures.write_images(folder, slug, image, pixels, inset, times, error, colours,
                                                      flip)}
              for label, slug, image, pixels, error, colours, flip
              in zip(labels, slugs, [ref] + images, shown, [None] + errors, coloured, flips)]
    figures.grid(folder / "grid.png", scene.label, list(zip(labels, shown, coloured)), inset, vmax)
    prefix = f"scenes/{scene.label}/"
    for pan in panels:
        for key in PANEL_FILES:
            if key in pan:
                pan[key] = prefix + pan[key]
    return {"panels": panels, "inset": inset, "inset_how": chosen, "magnification": times, "vmax": vmax,
            "grid": prefix + "grid.png", "grid_pdf": prefix + "grid.pdf"}


def _flip_map(p, reference, measured, image):
    """The FLIP map whose mean is ``measured``'s flip (its first repeat): as measured, or again
    when the row came from the memo; None without flip among the metrics or where it is undefined."""
    if "flip" not in p.metrics or measured.cells["flip"].undefined:
        return None
    if measured.flip_map is not None:
        return measured.flip_map
    return flip_map(reference.image, image, exposures=reference.exposures)


def _memoised_scene_files(out: Path, p, result, memo, say) -> dict:
    """:func:`_scene_files`, or what the memo holds for the same renders, inset and display (when
    every file it names is still there)."""
    keys = [m.memo_keys[0] for m in result.measured]
    k = None if None in keys else memo_mod.key("scene-files", SCENE_FILES_LAYOUT, result.scene.label, keys, p.inset,
                                                p.ref_spp, "flip" in p.metrics, dataclasses.asdict(display.current()))
    cached = memo.get(k, lambda shown: shown if all((out / f).is_file() for f in _files(shown)) else None)
    if cached is not None:
        say(f"{result.scene.label}: images, insets and the grid unchanged")
        return cached
    shown = _scene_files(out, p, result, say)
    memo.put(k, shown)
    return shown


def _files(shown: dict) -> list[str]:
    return [shown["grid"], shown["grid_pdf"]] + [pan[key] for pan in shown["panels"] for key in PANEL_FILES
                                                 if key in pan]


def write(scenes, out_dir, methods=plan_mod.DEFAULT_METHODS, reference=None, spp=16, ref_spp=256, seed=0,
          repeats=1, equal_time=None, inset=None, metrics=None, epsilon=None, params=None,
          store: Store | None = None, progress=None, command_extra=None, classes=None) -> Report:
    """Build the research report (see the module doc); bad input raises before any render."""
    started = time.perf_counter()
    say = progress or (lambda message: None)
    p = plan_mod.make(scenes, methods, reference, metrics or DEFAULT_METRICS, spp, ref_spp, seed, repeats,
                      equal_time, inset, RELMSE_EPSILON if epsilon is None else epsilon, params)
    if classes is not None:     # a column per class: the reference's shares, each method's missing light by class
        p = dataclasses.replace(p, classes=light_paths.parse(classes))
    out = check_output_dir(out_dir)
    with folder_lock.hold(out, "research report"):      # a second report into this folder is refused
        return _build(p, out, str(out_dir), store or Store(), say, started, command_extra)


def _build(p, out: Path, out_dir: str, store, say, started: float, command_extra) -> Report:
    failures = [(s.label, None, s.error) for s in p.scenes if s.error]
    results, shown, render_s, measure_s, files_s = [], {}, 0.0, 0.0, 0.0
    memo = memo_mod.Memo(out)
    for scene in p.scenes:
        if scene.error:
            say(f"{scene.label}: not built: {scene.error}")
            continue
        began = time.perf_counter()
        try:
            result = measure.measure_scene(p, scene, store, say, memo)
        except InputError as exc:      # the reference could not be rendered
            scene.error = str(exc)
            failures.append((scene.label, None, scene.error))
            continue
        finally:
            measure_s += time.perf_counter() - began
        failures += [(scene.label, label, why) for label, why in result.failed.items()]
        render_s += result.reference.render.seconds + sum(sum(r.seconds for r in m.rows) for m in result.measured)
        results.append(result)
        began = time.perf_counter()
        shown[scene.label] = _memoised_scene_files(out, p, result, memo, say)
        files_s += time.perf_counter() - began
    memo.save()
    rows = tables.tidy(results, p.equal_time)
    summary_rows = tables.summary(rows)
    prov = provenance.collect(p, results, str(out_dir), command_extra)
    files = [tables.write_csv(out / "tables.csv", rows),
             tables.write_json(out / "tables.json", rows, results, summary_rows,
                               {"equal_time": {r.scene.label: {m.method.label: m.calibration.as_dict()
                                                               for m in r.measured if m.calibration}
                                               for r in results} if p.equal_time else None,
                                "failures": [{"scene": s, "method": m, "why": w} for s, m, w in failures]})]
    if rows:
        files.append(tables.write_latex(out / "table.tex", _caption(p, len(results), summary_rows),
                                        *tables.summary_latex(summary_rows)))
        if len(results) > 1:
            for r in results:
                files.append(tables.write_latex(out / f"table-{r.scene.label}.tex",
                                                f"{r.scene.label}: each method against the reference",
                                                *tables.scene_latex(rows, r.scene.label)))
    with atomic.open_text(out / "provenance.json") as f:
        json.dump(json_safe(prov), f, indent=1)
    # renders: their own seconds (stored ones included); measuring: reference, renders, store and metrics;
    # scene_files: images, maps, insets, grids; total: the whole build (tables, provenance and page too)
    seconds = {"renders": render_s, "measuring": measure_s, "scene_files": files_s,
               "total": time.perf_counter() - started}
    for line in memo.ignored:
        say(line)
    path = page.write(out, p, results, shown, rows, summary_rows, failures, prov, seconds, memo.ignored)
    return Report(path, results, failures, rows, seconds)


def _caption(p, built: int, summary_rows: list) -> str:
    ref = p.reference or "path"
    spp = "equal time" if p.equal_time else f"{p.spp} spp"
    partial = tables.partial_methods(summary_rows)
    fewer = "".join(f" {m} rendered {n} of them; its mean is over those and not compared." for m, (n, _) in partial.items())
    return (f"Each method against a {ref} reference at {p.ref_spp} spp ({spp}); mean over {built} scene(s).{fewer} "
            f"Best value per column in bold{' among the methods that rendered every scene' if partial else ''}.")
