"""The ``report`` (the lecture) and ``figure`` subcommands: arguments and bodies (``compare.cli.lightgap``
imports this module only when one of them runs). Research reports of your own scenes are
``lightgap research`` (:mod:`compare.cli.research`), a sweep's page ``lightgap sweep-page``."""

from __future__ import annotations

from pathlib import Path

import mitsuba_scenes
from mitsuba_scenes.registry import MAX_SIDE
from local_shading.errors import InputError

from ..engine.reference import check_ref_spp
from ..engine.render import MAX_SPP, check_spp
from ..engine.store import Store
from ..engine.util import check_output_dir
from ..image import display
from ..lecture import SECTIONS, build, export, quality, report
from ..studies import spectral
from .arguments import (RESEARCH_ONLY, add_cache_argument, add_executor_arguments, add_refused, refuse_given,
                        store_from)

__all__ = ["add_figure_parser", "add_report_parser", "PARSERS", "RUN", "run_figure", "run_report"]


def add_report_parser(sub, command) -> None:
    """Add ``report`` to the subparsers ``sub``; ``command`` is the CLI's subcommand helper."""
    p = command(sub, "report", None,
                ["lightgap report", "lightgap report --quality final --out slides/",
                 "lightgap report --quality draft --sections phong,light-sources --scenes cornell-box --out /tmp/r"],
                "Renders every topic of the lighting lecture (formula, figures, checked captions, commands) and the "
                "teaching scenes locally and globally, and writes reports/index.html (open it from the file system). "
                "Your own scenes against any methods: `lightgap research`.")
    p.add_argument("--quality", default=None, help="draft (tests), standard (default) or final (slides, 512 px)")
    p.add_argument("--sections", default=None, help=f"comma-separated lecture sections (default all: {', '.join(SECTIONS)}; 'none')")
    p.add_argument("--scenes", default=None, help="comma-separated scenes measured after the lecture (default: the "
                                                  "report's teaching scenes; 'none')")
    p.add_argument("--res", default=None, help=f"resolution N or WxH of the scene pages, each side 1..{MAX_SIDE} "
                                               "(default: from --quality)")
    p.add_argument("--spp", default=None, help=f"samples per pixel of the local methods, 1..{MAX_SPP} "
                                               "(default: from --quality)")
    p.add_argument("--ref-spp", default=None, help=f"samples per pixel of the reference, even, 2..{MAX_SPP} "
                                                   "(default: from --quality)")
    p.add_argument("--out", default=None, help="output folder (default reports/)")
    add_cache_argument(p)
    add_executor_arguments(p)
    _display_and_spectral(p)
    add_refused(p, RESEARCH_ONLY + ("sweep",))


def add_figure_parser(sub, command) -> None:
    """Add ``figure`` to the subparsers ``sub``."""
    p = command(sub, "figure", None,
                ["lightgap figure phong --out slides/", "lightgap figure cornell-box --out slides/ --quality final"])
    p.add_argument("name", help=f"a section ({', '.join(SECTIONS)}) or a scene (see `lightgap scenes`)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--quality", default="standard", help="draft, standard (default) or final")
    add_cache_argument(p)
    _display_and_spectral(p)


def _display_and_spectral(p) -> None:
    display.add_display_arguments(p)
    spectral.add_spectral_argument(p)


def _names(text, default, what: str):
    """The names of a comma-separated option; ``none`` for none; an empty list is refused (a typo)."""
    if text is None:
        return default
    if text.strip() == "none":
        return []
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise InputError(f"--{what} names no {what[:-1]}, got '{text}' (a comma-separated list, or 'none')")
    return names


def run_report(args, console) -> int:
    """``lightgap report``: the lecture's HTML report."""
    refuse_given(args, RESEARCH_ONLY + ("sweep",))
    xml = [s for s in _names(args.scenes, [], "scenes") if s.lower().endswith(".xml")]
    if xml:
        raise InputError(f"--scenes {xml[0]}: a scene file is for `lightgap research` (your scenes x methods "
                         f"against a reference); `lightgap report` measures the teaching scenes")
    args.out = args.out or "reports"
    args.quality = args.quality or "standard"
    quality.get(args.quality)
    scenes = _names(args.scenes, report.DEFAULT_SCENES, "scenes")
    sections = _names(args.sections, None, "sections")
    if args.res is not None:             # used only by the scene pages, after the lecture: checked now
        mitsuba_scenes.parse_resolution(args.res, "--res")
    spp = check_spp(args.spp) if args.spp else None
    ref_spp = check_ref_spp(args.ref_spp) if args.ref_spp else None
    path = report.write(scenes, args.out, resolution=args.res, spp=spp, ref_spp=ref_spp, store=store_from(args, console),
                        progress=console.info, quality=args.quality, sections=sections,
                        progress_bar=not args.quiet)
    print(path)
    return 0


def run_figure(args, console) -> int:
    """``lightgap figure``: a section's or a scene's figures for slides."""
    q = quality.get(args.quality)
    out = check_output_dir(args.out)
    store = Store(args.cache)
    if args.name in SECTIONS:
        data = out / "report-data"
        section = build(data, q, [args.name], store, progress=not args.quiet, say=console.info)[0][0]
        files = export.section_figures(section, data, out)
    elif args.name in mitsuba_scenes.names():
        files = export.scene_figure(args.name, out, q, store)
    else:
        raise InputError(f"'{args.name}' is neither a section ({', '.join(SECTIONS)}) nor a scene "
                         f"(see 'lightgap scenes')")
    for f in files:
        print(Path(f))
    return 0


PARSERS = {"report": add_report_parser, "figure": add_figure_parser}
RUN = {"report": run_report, "figure": run_figure}
