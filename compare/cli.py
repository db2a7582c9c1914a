"""The ``lightgap`` command: a thin layer over functions a notebook can call.

Conventions every subcommand follows:
exit code 0 on success, 1 on a failure (or a degraded ``doctor``), 2 on bad
usage or input; an expected failure prints exactly one line
``lightgap: error: ...`` on stderr, never a traceback (``--debug`` shows it).
``--quiet`` prints only results, ``--verbose`` adds detail.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import textwrap

EPILOG = textwrap.dedent("""\
    examples:
      lightgap doctor                              check the rendering backend
      lightgap scenes                              list the teaching scenes
      lightgap compare cornell-box                 local vs global, table + images in reports/cornell-box/
      lightgap compare cornell-box --res 64 --spp 4 --ref-spp 64 --json
      lightgap render cornell-box --method local:shading=flat -o flat.exr
      lightgap diff reports/cornell-box/reference.exr flat.exr --map err.png
      lightgap converge cornell-box                error against spp and seconds for path, ptracer, local
      lightgap sweep examples/sweep-exponents.json --plot sweep.png
      lightgap report                              the HTML report, reports/index.html (what `make report` runs)
""")


class UsageError(Exception):
    """Bad command-line usage (exit code 2)."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, instead of argparse's usage dump
        raise UsageError(f"{message} (see '{self.prog} --help')")


class Console:
    def __init__(self, quiet=False, verbose=False):
        self.quiet, self.verbose = quiet, verbose

    def info(self, message):
        if not self.quiet:
            print(message, file=sys.stderr)

    def detail(self, message):
        if self.verbose:
            print(message, file=sys.stderr)


def _common(parser):
    parser.add_argument("-q", "--quiet", action="store_true", help="print only results")
    parser.add_argument("-v", "--verbose", action="store_true", help="print more detail")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="lightgap", description="How far local illumination is from global "
                    "illumination, rendered with Mitsuba 3 and measured with image metrics.",
                    epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    p = _command(sub, "doctor", "report the rendering backend and versions", [],
                 "Variant, libLLVM and its probe, versions, threads, cache. "
                 "Exit 0 when the fast LLVM backend works, 1 when degraded to scalar_rgb.")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = _command(sub, "compare", "render a scene locally and globally and measure the gap",
                 ["lightgap compare cornell-box",
                  "lightgap compare cornell-box --methods direct,depth:3 --res 64x48 --json"])
    _scene_arguments(p)
    p.add_argument("--methods", default="local,path",
                   help="comma-separated methods to compare with the reference (default: local,path); "
                        "local[:shading=flat|gouraud,ambient=X,shadows=false], whitted, direct, path, "
                        "ptracer, depth:K")
    p.add_argument("--spp", default="16", help="samples per pixel of the methods (default 16)")
    p.add_argument("--ref-spp", default="256", help="samples per pixel of the path-traced reference (default 256)")
    p.add_argument("--seed", default="0", help="random seed (default 0)")
    _metric_arguments(p)
    p.add_argument("--out", metavar="DIR", help="output folder (default: reports/SCENE)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")

    from .lecture import commands as lecture_commands   # report and figure live with the lecture
    lecture_commands.add_parsers(sub, _command)

    p = _command(sub, "scenes", "list the scenes, or describe one", ["lightgap scenes", "lightgap scenes cornell-box"])
    p.add_argument("name", nargs="?", help="scene to describe")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = _command(sub, "render", "render one scene with one method to an EXR (and PNG) file",
                 ["lightgap render cornell-box --method local:shading=flat -o flat.exr",
                  "lightgap render my_scene.xml --method path --spp 256 -o ref.exr"])
    _scene_arguments(p)
    p.add_argument("--method", default="local", help="method (default: local)")
    p.add_argument("--spp", default="16", help="samples per pixel (default 16)")
    p.add_argument("--seed", default="0", help="random seed (default 0)")
    p.add_argument("-o", "--output", required=True, help="output .exr (a .png preview is written beside it)")

    p = _command(sub, "diff", "compare two images you already have (EXR or PNG)",
                 ["lightgap diff reference.exr test.exr",
                  "lightgap diff ref.exr test.exr --metrics all --map err.png --json"])
    p.add_argument("reference")
    p.add_argument("test")
    _metric_arguments(p)
    p.add_argument("--map", metavar="PNG", help="write error maps; PNG names the signed map, the others go beside it")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = _command(sub, "converge", "error against spp and seconds, with log-log slopes",
                 ["lightgap converge cornell-box",
                  "lightgap converge apple --methods path,local --spps 1,4,16,64 --out /tmp/c"])
    _scene_arguments(p, res="64")
    p.add_argument("--methods", default="path,ptracer,local", help="methods (default: path,ptracer,local)")
    p.add_argument("--spps", default="1,2,4,8,16,32", help="comma-separated spp values")
    p.add_argument("--seeds", default="3", help="independent renders per point (default 3)")
    p.add_argument("--ref-spp", default="1024", help="spp of the path-traced reference (default 1024)")
    p.add_argument("--metric", default="rmse", help="error metric (default rmse)")
    p.add_argument("--out", metavar="DIR", help="output folder for convergence.png (default: reports/SCENE)")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = _command(sub, "sweep", "a grid of scene parameters, each point compared with the reference",
                 ["lightgap sweep exponents.json --out table.csv",
                  "lightgap sweep exponents.json --executor process --workers 2",
                  "lightgap sweep exponents.json --executor dask --scheduler tcp://10.0.0.5:8786"],
                 "Runs a sweep file (JSON; see compare/sweep.py for the format).")
    p.add_argument("file", help="sweep file (JSON)")
    p.add_argument("--executor", default="inprocess", help="inprocess (default), process or dask")
    p.add_argument("--workers", default="2", help="worker processes for process and dask (default 2)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--out", help="write the table to this .csv or .json file")
    p.add_argument("--plot", metavar="PNG", help="plot each metric against the first grid parameter")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")

    p = _command(sub, "cache", "show or clear the render cache", ["lightgap cache info", "lightgap cache clear"])
    p.add_argument("action", choices=["info", "clear"])
    _cache_argument(p)
    return parser


def _command(sub, name: str, summary: str, examples: list, description: str | None = None):
    """A subcommand with the common options and an examples section in its --help."""
    epilog = "examples:\n" + "".join(f"  {e}\n" for e in examples) if examples else None
    p = sub.add_parser(name, help=summary, description=description or summary, epilog=epilog,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(p)
    return p


def _cache_argument(p):
    p.add_argument("--cache", metavar="DIR", help="render cache folder (default: the user's cache)")


def _scene_arguments(p, res=None):
    """The arguments every command that renders a scene shares."""
    p.add_argument("scene", help="scene name (see `lightgap scenes`) or a Mitsuba XML file")
    default = res or "the scene's own"
    p.add_argument("--res", default=res, help=f"resolution N or WxH (default: {default})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="scene parameter, repeatable (e.g. --set wall_albedo=0.8)")
    _cache_argument(p)


def _metric_arguments(p):
    p.add_argument("--metrics", default=",".join(_default_metrics()), help="comma-separated metrics, or 'all'")
    p.add_argument("--epsilon", type=float, default=0.01, help="ε of relMSE and MAPE (default 0.01)")


def _default_metrics():
    from .metrics import DEFAULT_METRICS
    return DEFAULT_METRICS


# -- commands ---------------------------------------------------------------------

def cmd_doctor(args, console) -> int:
    import local_shading
    import drjit as dr
    import mitsuba as mi
    from importlib.metadata import version
    from local_shading.backend import cache_dir

    b = local_shading.BACKEND
    info = {"variant": mi.variant(), "libllvm": b.libllvm_path, "llvm_version": b.llvm_version,
            "probe": b.probe, "degraded": b.degraded, "threads": dr.thread_count(),
            "cache": str(cache_dir())}
    for dist in ("mitsuba", "drjit", "numpy", "OpenEXR", "flip-evaluator", "colour-science",
                 "scikit-image"):
        try:
            info[dist] = version(dist)
        except Exception:
            info[dist] = "not installed"
    if args.json:
        print(json.dumps(info, indent=1))
    elif not args.quiet:
        width = max(map(len, info))
        for key, value in info.items():
            print(f"{key:<{width}}  {value}")
    if b.degraded:
        console.info("lightgap: doctor: degraded: running on the slow scalar backend")
    return 1 if b.degraded else 0


def _scene_params(items) -> dict:
    params = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or not name:
            raise UsageError(f"--set expects NAME=VALUE, got '{item}'")
        params[name.strip()] = value.strip()
    return params


def cmd_compare(args, console) -> int:
    from . import comparison
    from .store import Store

    scene = args.scene
    params = _scene_params(args.set)
    if args.res is not None:
        params["resolution"] = args.res
    label = os.path.splitext(os.path.basename(scene))[0]
    out = args.out or os.path.join("reports", label)
    import mitsuba_scenes
    from mitsuba_scenes.registry import parse_bool
    if scene.endswith(".xml") and parse_bool(params.get("phongify", False), "--set phongify"):
        converted = mitsuba_scenes.phongify(scene)
        for line in converted.converted:
            console.info(f"phongify: {line}")
        for line in converted.kept:
            console.info(f"phongify: kept {line}")
    result = comparison.run(scene, methods=args.methods, spp=args.spp, ref_spp=args.ref_spp,
                            seed=args.seed, metrics=args.metrics, epsilon=args.epsilon,
                            store=Store(args.cache), out_dir=out, progress=console.info, **params)
    if args.json:
        print(json.dumps(comparison.json_safe(result.as_dict()), indent=1))
    else:
        print(format_table(result))
        console.info(f"wrote {len(result.files)} files to {out}/")
    return 0


def format_table(result) -> str:
    """The comparison as an aligned text table, with relMSE's ε stated."""
    from .metrics import METRICS
    rows = result.rows
    metric_names = [k for k in rows[0] if k in METRICS]
    header = ["method", "side", "spp", "seconds"] + [
        f"relmse(ε={result.epsilon:g})" if m == "relmse" else m for m in metric_names]
    body = [[r["method"], r["side"], str(r["spp"]), f"{r['seconds']:.3f}"]
            + [_number(r[m]) for m in metric_names] for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(header)]
    noise = result.reference_noise
    lines = [f"scene {result.scene.label}; reference: path, {result.reference.spp} spp "
             f"(its own noise: mse {noise['mse']:.3g}, relmse {noise['relmse']:.3g})"]
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    for r in rows:
        if r.get("within_reference_noise"):
            lines.append(f"note: {r['method']} differs from the reference by less than the reference's own noise")
    if result.ambient_fit:
        fit = result.ambient_fit
        rest = ", ".join(f"{m} {_number(fit[m])}" for m in metric_names if m in fit)
        lines.append(f"best ambient for local: I_a = {fit['ambient']:.4g} (least squares); then {rest}")
    return "\n".join(lines)


def _number(value) -> str:
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        return f"{value:.4g}"
    return str(value)


def cmd_scenes(args, console) -> int:
    import mitsuba_scenes
    if args.name is None:
        entries = [mitsuba_scenes.describe(n) for n in mitsuba_scenes.names()]
        if args.json:
            print(json.dumps(entries, indent=1))
        else:
            width = max(len(e["name"]) for e in entries)
            for e in entries:
                print(f"{e['name']:<{width}}  {e['title']}")
        return 0
    d = mitsuba_scenes.describe(args.name)
    if args.json:
        print(json.dumps(d, indent=1))
        return 0
    print(f"{d['name']}: {d['title']}\n")
    print(textwrap.fill(d["look"], 88) + "\n")
    print("concepts: " + ", ".join(d["concepts"]) + "\n\nparameters:")
    for p in mitsuba_scenes.get(args.name).parameters:
        print("  " + p.describe())
    return 0


def cmd_cache(args, console) -> int:
    from .store import Store
    store = Store(args.cache)
    if args.action == "info":
        info = store.info()
        print(f"{info['root']}: {info['renders']} renders, {info['bytes'] / 1e6:.1f} MB")
    else:
        print(f"removed {store.clear()} renders from {store.root}")
    return 0


def cmd_render(args, console) -> int:
    from pathlib import Path
    from .comparison import check_output_dir
    from .images import write_exr, write_png
    from .store import Store
    output = Path(args.output)
    if output.suffix.lower() != ".exr":
        raise UsageError(f"-o must name an .exr file, got '{output}'")
    check_output_dir(output.parent if str(output.parent) else ".")
    params = _scene_params(args.set)
    if args.res is not None:
        params["resolution"] = args.res
    result = Store(args.cache).render(args.scene, args.method, args.spp, args.seed, **params)
    write_exr(output, result.image)
    write_png(output.with_suffix(".png"), result.image)
    console.info(f"wrote {output} and {output.with_suffix('.png')} "
                 f"({result.resolution[0]}x{result.resolution[1]}, {result.spp} spp, {result.seconds:.2f} s)")
    return 0


def cmd_diff(args, console) -> int:
    from pathlib import Path
    from . import maps, metrics
    from .comparison import json_safe
    from .images import read_image
    reference, test = read_image(args.reference), read_image(args.test)
    values = metrics.compute(reference, test, args.metrics, epsilon=args.epsilon)
    if args.map:
        target = Path(args.map)
        written = maps.write_maps(target.parent, reference, test, target.stem, args.epsilon)
        signed = target.parent / f"{target.stem}.signed.png"
        if target.suffix.lower() == ".png" and signed != target:
            os.replace(signed, target)
        console.info(f"wrote {len(written)} map files beside {target}")
    if args.json:
        print(json.dumps(json_safe({"reference": args.reference, "test": args.test,
                                    "relmse_epsilon": args.epsilon, **values}), indent=1))
    else:
        for name, value in values.items():
            label = f"relmse(ε={args.epsilon:g})" if name == "relmse" else name
            print(f"{label:<16} {_number(value)}")
    return 0


def cmd_converge(args, console) -> int:
    from . import analysis, comparison, metrics, report
    from .methods import parse_list
    from .render import SceneSpec, check_spp
    from .store import Store
    params = _scene_params(args.set)
    params["resolution"] = args.res
    spec = SceneSpec.of(args.scene, **params)
    methods = parse_list(args.methods)
    try:
        spps = [check_spp(v.strip()) for v in args.spps.split(",") if v.strip()]
        seeds = range(int(args.seeds))
    except ValueError:
        raise UsageError(f"--seeds must be a whole number, got '{args.seeds}'") from None
    if len(spps) < 2 or len(seeds) < 1:
        raise UsageError("--spps needs at least two values and --seeds at least 1")
    metrics.parse_names([args.metric])
    out = comparison.check_output_dir(args.out or os.path.join("reports", spec.label))
    store = Store(args.cache)
    console.info(f"reference: path at {args.ref_spp} spp")
    reference = comparison.reference(store, spec, check_spp(args.ref_spp), 0)[0].image
    results = []
    for method in methods:
        console.info(f"{method.label}: {len(spps)} spp values x {len(seeds)} seeds")
        results.append(analysis.convergence(spec, method, reference, spps, seeds, args.metric))
    figure = report.convergence_png(out / "convergence.png", results, f"{spec.label}: convergence")
    if args.json:
        print(json.dumps(comparison.json_safe(results), indent=1))
    else:
        for r in results:
            print(f"{r['method']:<24} slope vs spp {r['slope_spp']:+.3f}   vs seconds {r['slope_seconds']:+.3f}   "
                  f"{args.metric} at {spps[-1]} spp {r['rows'][-1]['error']:.4g}")
        console.info(f"wrote {figure}")
    return 0


def cmd_sweep(args, console) -> int:
    from . import sweep
    from .comparison import json_safe
    plan = sweep.load(args.file)
    if not str(args.workers).isdigit() or int(args.workers) < 1:
        raise UsageError(f"--workers must be a positive whole number, got '{args.workers}'")
    if args.out and not str(args.out).lower().endswith((".csv", ".json")):
        raise UsageError(f"--out must name a .csv or .json file, got '{args.out}'")
    if args.plot and not str(args.plot).lower().endswith(".png"):
        raise UsageError(f"--plot must name a .png file, got '{args.plot}'")
    sweep.check_keys(plan)
    console.info(f"sweep: {len(plan.points())} grid points x {len(plan.methods)} methods on {args.executor}")
    rows = sweep.run(plan, args.executor, int(args.workers), args.scheduler, progress=not args.quiet)
    if args.out:
        console.info(f"wrote {sweep.write_table(rows, args.out)}")
    if args.plot:
        from . import report
        figure = report.sweep_png(args.plot, rows, list(plan.grid), list(plan.metrics),
                                  f"{plan.scene}: sweep against the path-traced reference")
        console.info(f"wrote {figure}")
    if args.json:
        print(json.dumps(json_safe(rows), indent=1))
    else:
        columns = list(rows[0])
        cells = [[_number(r[c]) if not isinstance(r[c], list) else ",".join(f"{x:g}" for x in r[c])
                  for c in columns] for r in rows]
        widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
        print("  ".join(c.ljust(w) for c, w in zip(columns, widths)))
        for row in cells:
            print("  ".join(x.ljust(w) for x, w in zip(row, widths)))
    return 0


def _lecture(name):
    def run(args, console):
        from .lecture import commands
        return getattr(commands, name)(args, console)
    return run


COMMANDS = {"report": _lecture("run_report"), "figure": _lecture("run_figure"), "converge": cmd_converge, "sweep": cmd_sweep, "doctor": cmd_doctor, "compare": cmd_compare,
            "scenes": cmd_scenes, "render": cmd_render, "diff": cmd_diff, "cache": cmd_cache}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise UsageError("no command given; one of " + ", ".join(COMMANDS) + " (see 'lightgap --help')")
        console = Console(args.quiet, args.verbose)
        import warnings
        warnings.showwarning = lambda message, *a, **k: console.info(f"lightgap: warning: {message}")
        return COMMANDS[args.command](args, console)
    except UsageError as exc:
        print(f"lightgap: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lightgap: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        from local_shading.errors import InputError
        if debug:
            raise
        if isinstance(exc, InputError):
            print(f"lightgap: error: {exc}", file=sys.stderr)
            return 2
        print(f"lightgap: error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
