"""``lightgap research``: your scenes (XML files or names) x any methods against one reference, an HTML
report with its provenance (the research itself is :mod:`compare.research`).

Exit 0 when every scene and method was built, 1 with a one-line summary when some failed (the page
is written all the same), 2 on bad input. The lecture is ``lightgap report`` (:mod:`compare.cli.report`).
"""

from __future__ import annotations

import sys

from local_shading.errors import InputError
from mitsuba_scenes.registry import MAX_SIDE

from ..engine.render import MAX_SEED, MAX_SPP
from ..engine.chunked import DEFAULT_CHUNK_SPP
from ..image import display
from ..metrics import DEFAULT_METRICS
from ..research import build, plan
from ..studies import spectral
from .arguments import (LECTURE_ONLY, add_cache_argument, add_executor_arguments, add_refused, refuse_given,
                        store_from)

__all__ = ["add_parser", "DEFAULT_OUT", "PARSERS", "RUN", "run"]

DEFAULT_OUT = "reports/research"


def add_parser(sub, command) -> None:
    """The ``research`` subcommand's arguments (``command`` is cli's helper that adds the common ones)."""
    p = command(sub, "research", None,
                ["lightgap research --scenes my.xml,cornell-box --methods local,whitted,bdpt --ref-spp 4096 --out paper/",
                 "lightgap research --scenes my.xml --methods local,path --equal-time 2 --repeats 3"],
                "Renders each scene with each method and one reference, measures every method against it, and "
                "writes an HTML page (tables, images, error maps, insets) with the one command that rebuilds it. "
                "The lecture's report is `lightgap report`.")
    p.add_argument("--scenes", help="comma-separated scenes: your .xml files and/or scene names (required)")
    p.add_argument("--methods", help="comma-separated methods (the method-list syntax of compare), e.g. "
                                     "local,whitted,radiosity,bdpt,depth:3 (default: "
                                     f"{plan.DEFAULT_METHODS})")
    p.add_argument("--reference", metavar="METHOD", help="method of the reference (default path; volpath in a medium)")
    p.add_argument("--res", default=None, help=f"resolution N or WxH of the named scenes, each side 1..{MAX_SIDE} "
                                               "(default: each scene's own; an XML keeps its film)")
    p.add_argument("--spp", default=None, help=f"samples per pixel of the methods, 1..{MAX_SPP} (default 16)")
    p.add_argument("--ref-spp", default=None, help=f"samples per pixel of the reference, even, 2..{MAX_SPP} "
                                                   "(default 256)")
    p.add_argument("--equal-time", metavar="SECONDS", help="give each method the spp that fills SECONDS "
                                                           "(measured by a short calibration render)")
    p.add_argument("--inset", metavar="X,Y,W,H", help="zoom inset in pixels (default: where the error is largest)")
    p.add_argument("--repeats", metavar="N", help=f"renders per method with seeds seed..seed+N-1 (± over repeats), "
                                                                         f"1..{plan.MAX_REPEATS}")
    p.add_argument("--seed", default=None, help=f"random seed, 0..{MAX_SEED} (default 0)")
    p.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="scene parameter, repeatable; applied to the scenes that have it (e.g. phongify=true)")
    p.add_argument("--metrics", default=None, help="comma-separated metrics, or 'all' (default: compare's)")
    p.add_argument("--epsilon", default=None, help="ε of relMSE and MAPE, a finite number > 0 (default 0.01)")
    p.add_argument("--classes", nargs="?", const="default", default=None, metavar="EXPRESSIONS",
                   help="a column per light path class: the reference's shares (share_CLASS) and each method's "
                        "missing light by class (missing_CLASS); default the six classes of lightpaths")
    p.add_argument("--out", default=None, help=f"output folder (default {DEFAULT_OUT}/)")
    add_cache_argument(p)
    add_executor_arguments(p)
    display.add_display_arguments(p)
    spectral.add_spectral_argument(p)
    add_refused(p, LECTURE_ONLY + ("sweep",))


def _params(args) -> dict:
    params = {}
    for item in args.set or []:
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            raise InputError(f"--set expects NAME=VALUE, got '{item}'")
        params[name.strip()] = value.strip()
    if args.res is not None:
        params["resolution"] = args.res
    return params


def _display_options(args) -> list[str]:
    """--exposure/--tonemap/--spectral/--cache as given, for the reproducing command."""
    extra = ["--spectral"] if getattr(args, "spectral", False) else []
    if str(args.exposure) not in ("0", "0.0"):
        extra += ["--exposure", str(args.exposure)]
    if args.tonemap != "clip":
        extra += ["--tonemap", args.tonemap]
    if getattr(args, "cache", None):
        extra += ["--cache", str(args.cache)]      # the same renders: the page rebuilds from them
    if str(getattr(args, "chunk_spp", DEFAULT_CHUNK_SPP)) != str(DEFAULT_CHUNK_SPP):
        extra += ["--chunk-spp", str(args.chunk_spp)]     # it changes the pixels of the renders above it
    return extra


def run(args, console) -> int:
    """``lightgap research``: build the report; exit 1 with one line when some scene or method failed."""
    refuse_given(args, LECTURE_ONLY + ("sweep",))
    if args.scenes is None:
        raise InputError("`lightgap research` needs --scenes (your .xml files and/or scene names)")
    report = build.write(args.scenes, args.out or DEFAULT_OUT, methods=args.methods or plan.DEFAULT_METHODS,
                         reference=args.reference, spp=args.spp or 16, ref_spp=args.ref_spp or 256,
                         seed=args.seed or 0, repeats=args.repeats or 1, equal_time=args.equal_time,
                         inset=args.inset, metrics=args.metrics or DEFAULT_METRICS, epsilon=args.epsilon,
                         params=_params(args), store=store_from(args, console), progress=console.info,
                         command_extra=_display_options(args), classes=args.classes)
    print(report.path)
    if report.failures:
        print(f"lightgap: research: {report.summary_line()}", file=sys.stderr)
        return 1
    return 0


PARSERS = {"research": add_parser}
RUN = {"research": run}
