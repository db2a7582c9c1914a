"""``lightgap report`` in research mode: its options, when it applies, and its run.

Research mode is chosen when ``--methods``, ``--reference``, ``--equal-time``, ``--inset`` or
``--repeats`` is given, or a ``--scenes`` entry is an XML file; otherwise ``report`` builds the
lecture (:mod:`compare.cli.report`). Exit 0 when every scene and method was built, 1
with a one-line summary when some failed (the page is written all the same), 2 on bad input.
"""

from __future__ import annotations

import sys

from local_shading.errors import InputError

from ..engine.render import MAX_SEED
from ..engine.store import Store
from ..metrics import DEFAULT_METRICS
from ..research import build, plan

__all__ = ["add_arguments", "DEFAULT_OUT", "LECTURE_ONLY", "refuse_mixed", "RESEARCH_ONLY", "run",
           "TRIGGERS", "wanted"]

TRIGGERS = ("methods", "reference", "equal_time", "inset", "repeats")
RESEARCH_ONLY = ("set", "seed", "metrics", "epsilon", "classes")
LECTURE_ONLY = ("quality", "sections", "sweep")
DEFAULT_OUT = "reports/research"


def add_arguments(p) -> None:
    """The research options of ``report`` (each defaults to None: given or not is what routes)."""
    g = p.add_argument_group("research reports (your scenes × any methods against one reference)")
    g.add_argument("--methods", help="comma-separated methods (the method-list syntax of compare), e.g. "
                                     "local,whitted,radiosity,bdpt,depth:3")
    g.add_argument("--reference", metavar="METHOD", help="method of the reference (default path; volpath in a medium)")
    g.add_argument("--equal-time", metavar="SECONDS", help="give each method the spp that fills SECONDS "
                                                           "(measured by a short calibration render)")
    g.add_argument("--inset", metavar="X,Y,W,H", help="zoom inset in pixels (default: where the error is largest)")
    g.add_argument("--repeats", metavar="N", help=f"renders per method with seeds seed..seed+N-1 (± over repeats), "
                                                                         f"1..{plan.MAX_REPEATS}")
    g.add_argument("--seed", default=None, help=f"random seed, 0..{MAX_SEED} (default 0)")
    g.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="scene parameter, repeatable; applied to the scenes that have it (e.g. phongify=true)")
    g.add_argument("--metrics", default=None, help="comma-separated metrics, or 'all' (default: compare's)")
    g.add_argument("--epsilon", default=None, help="ε of relMSE and MAPE, a finite number > 0 (default 0.01)")
    g.add_argument("--classes", nargs="?", const="default", default=None, metavar="EXPRESSIONS",
                   help="a column per light path class: the reference's shares (share_CLASS) and each method's "
                        "missing light by class (missing_CLASS); default the six classes of lightpaths")


def _entries(text) -> list[str]:
    return [s.strip() for s in (text or "").split(",") if s.strip()]


def wanted(args) -> bool:
    """Research mode (see the module doc)?"""
    return any(getattr(args, name) is not None for name in TRIGGERS) or \
        any(s.endswith(".xml") for s in _entries(args.scenes))


def refuse_mixed(args, research: bool) -> None:
    """One line for an option of the other mode."""
    if research:
        given = [n for n in LECTURE_ONLY if getattr(args, n) is not None]
        if given:
            raise InputError(f"--{given[0]} is for the lecture report; a research report (--methods, --reference, "
                             f"--equal-time, --inset, --repeats or an .xml scene) does not take it")
    else:
        given = [n for n in RESEARCH_ONLY if getattr(args, n) is not None]
        if given:
            raise InputError(f"--{given[0]} is for research reports: add --methods (or another research option, "
                             f"or an .xml scene) to --scenes")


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
    return extra


def run(args, console) -> int:

    if args.scenes is None:
        raise InputError("a research report needs --scenes (your .xml files and/or scene names)")
    report = build.write(args.scenes, args.out or DEFAULT_OUT, methods=args.methods or plan.DEFAULT_METHODS,
                         reference=args.reference, spp=args.spp or 16, ref_spp=args.ref_spp or 256,
                         seed=args.seed or 0, repeats=args.repeats or 1, equal_time=args.equal_time,
                         inset=args.inset, metrics=args.metrics or DEFAULT_METRICS, epsilon=args.epsilon,
                         params=_params(args), store=Store(args.cache), progress=console.info,
                         command_extra=_display_options(args), classes=args.classes)
    print(report.path)
    if report.failures:
        print(f"lightgap: report: {report.summary_line()}", file=sys.stderr)
        return 1
    return 0
