"""The subcommands that render or measure: ``doctor``, ``compare``, ``render``, ``diff``, ``converge``
and ``cache`` (their arguments and bodies). :mod:`.lightgap` imports this module only when one of them
runs or a full parser is asked for: it imports Mitsuba, the scenes and the metrics, which ``lightgap
--help`` and ``lightgap scenes`` never need.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import textwrap
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import local_shading
from local_shading.backend import cache_dir
from local_shading.errors import InputError
from local_shading import plugins

import drjit as dr  # noqa: E402  (after local_shading chose the backend)
import mitsuba as mi  # noqa: E402

from mitsuba_scenes.registry import MAX_SIDE  # noqa: E402

from ..studies import analysis, comparison, light_paths, spectral  # noqa: E402
from ..image import display  # noqa: E402
from ..metrics import maps  # noqa: E402
from .. import metrics as metrics_mod  # noqa: E402
from .arguments import add_cache_argument, add_executor_arguments, store_from  # noqa: E402
from ..image.io import read_image, write_png, write_render_exr  # noqa: E402
from ..engine.render import MAX_SEED, MAX_SPP, SceneSpec  # noqa: E402
from ..engine.store import Store  # noqa: E402
from ..engine.util import check_output_dir, check_output_file, json_safe  # noqa: E402
from ..engine.numbers import cell, format_table  # noqa: E402
from .lightgap import EXIT_FAILURE, UsageError  # noqa: E402

__all__ = ["cmd_cache", "cmd_compare", "cmd_converge", "cmd_diff", "cmd_doctor", "cmd_render", "comparison_table", "configured",
           "configure", "CONVERGE_RES", "SceneArgumentError", "DEFAULT_OUT", "DOCTOR_PACKAGES", "MAX_SEEDS", "PARSERS", "RUN"]

# each command that writes files has its own folder: reports/SCENE/ belongs to `lightgap report`

DEFAULT_OUT = {"compare": os.path.join("reports", "compare"), "converge": os.path.join("reports", "converge")}
MAX_SEEDS = 1000              # converge --seeds: renders per point; each is a full render of every method
CONVERGE_RES = "64"
DOCTOR_PACKAGES = ("mitsuba", "drjit", "numpy", "OpenEXR", "flip-evaluator", "colour-science", "scikit-image")


class SceneArgumentError(UsageError, InputError):
    """A bad ``--set``/``--res``: the CLI's usage error (one line, even with --debug) and the library's
    InputError (what a caller of :func:`_scene_params` catches), as the single UsageError was when it
    derived from InputError."""


def _epsilon(text) -> float:
    """--epsilon: a positive finite number (argparse turns the error into one usage line)."""
    try:
        return metrics_mod.check_epsilon(text, "--epsilon")
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_doctor(sub, command):
    p = command(sub, "doctor", "report the rendering backend and versions", [],
                "Variant, libLLVM and its probe, versions, threads, cache. "
                "Exit 0 when the fast LLVM backend works, 1 when degraded to scalar_rgb.")
    p.add_argument("--json", action="store_true", help="print JSON")


def _add_compare(sub, command):
    p = _rendering_command(sub, command, "compare", "render a scene locally and globally and measure the gap",
                           ["lightgap compare cornell-box",
                            "lightgap compare cornell-box --methods direct,depth:3 --res 64x48 --json"],
                           "samples per pixel of the methods")
    p.add_argument("--methods", default="local,path",
                   help="comma-separated methods to compare with the reference (default: local,path); "
                        "local[:shading=flat|gouraud,ambient=X,shadows=false], whitted, direct, path, "
                        "ptracer, depth:K")
    p.add_argument("--ref-spp", default="256", help=f"samples per pixel of the path-traced reference, even, "
                                                  f"2..{MAX_SPP} (default 256)")
    _reference_argument(p)
    p.add_argument("--classes", nargs="?", const="default", metavar="EXPRESSIONS",
                   help="split each method's missing light by light path class (default: the six classes of "
                        "lightpaths; or 'name=L[DG]E; ...', a partition of all light)")
    _metric_arguments(p)
    p.add_argument("--out", metavar="DIR", help="output folder (default: reports/compare/SCENE)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    add_executor_arguments(p)


def _add_render(sub, command):
    p = _rendering_command(sub, command, "render", "render one scene with one method to an EXR (and PNG) file",
                           ["lightgap render cornell-box --method local:shading=flat -o flat.exr",
                            "lightgap render my_scene.xml --method path --spp 256 -o ref.exr"],
                           "samples per pixel")
    p.add_argument("--method", default="local", help="method (default: local)")
    p.add_argument("-o", "--output", required=True, help="output .exr (a .png preview is written beside it)")
    add_executor_arguments(p)


def _add_diff(sub, command):
    p = command(sub, "diff", "compare two images you already have (EXR or PNG)",
                ["lightgap diff reference.exr test.exr",
                 "lightgap diff ref.exr test.exr --metrics all --map err.png --json"])
    p.add_argument("reference")
    p.add_argument("test")
    _metric_arguments(p)
    p.add_argument("--map", metavar="PNG", help="write error maps; PNG names the signed map, the others go beside it")
    p.add_argument("--json", action="store_true", help="print JSON")


def _add_converge(sub, command):
    p = command(sub, "converge", "error against spp and seconds, with log-log slopes",
                ["lightgap converge cornell-box",
                 "lightgap converge apple --methods path,local --spps 1,4,16,64 --out /tmp/c"])
    _scene_arguments(p, res=CONVERGE_RES)
    p.add_argument("--methods", default=None,
                   help=f"methods (default: {analysis.CONVERGENCE_METHODS}, less those the scene cannot use)")
    p.add_argument("--spps", default="1,2,4,8,16,32", help=f"comma-separated spp values, each 1..{MAX_SPP}, "
                                                          f"at least two (default 1,2,4,8,16,32)")
    p.add_argument("--seeds", default="3", help=f"independent renders per point, 1..{MAX_SEEDS} (default 3)")
    p.add_argument("--ref-spp", default="1024", help=f"spp of the path-traced reference, even, 2..{MAX_SPP} "
                                                   f"(default 1024)")
    p.add_argument("--metric", default="rmse", help="error metric (default rmse)")
    _reference_argument(p)
    p.add_argument("--out", metavar="DIR", help="output folder for convergence.png (default: reports/converge/SCENE)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _add_cache(sub, command):
    p = command(sub, "cache", "show or clear the render cache", ["lightgap cache info", "lightgap cache clear"])
    p.add_argument("action", choices=["info", "clear"])
    add_cache_argument(p)


def _scene_arguments(p, res=None):
    """The arguments every command that renders a scene shares."""
    p.add_argument("scene", help="scene name (see `lightgap scenes`) or a Mitsuba XML file")
    default = res or "the scene's own"
    p.add_argument("--res", default=None, help=f"resolution N or WxH, each side 1..{MAX_SIDE} (default: {default})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="scene parameter, repeatable (e.g. --set wall_albedo=0.8)")
    add_cache_argument(p)


def _rendering_command(sub, command, name: str, summary: str, examples: list, spp_help: str):
    """A subcommand that renders one scene: the scene's arguments, ``--spp`` (``spp_help`` says whose
    samples), ``--seed``, the display options and ``--spectral``."""
    p = command(sub, name, summary, examples)
    _scene_arguments(p)
    p.add_argument("--spp", default="16", help=f"{spp_help}, 1..{MAX_SPP} (default 16)")
    p.add_argument("--seed", default="0", help=f"random seed, 0..{MAX_SEED} (default 0)")
    display.add_display_arguments(p)
    spectral.add_spectral_argument(p)
    return p


def _reference_argument(p):
    p.add_argument("--reference", metavar="METHOD", help="method of the reference (default: path, volpath in a "
                   "medium); e.g. bdpt where path misses a caustic")


def _metric_arguments(p):
    p.add_argument("--metrics", default=",".join(metrics_mod.DEFAULT_METRICS), help="comma-separated metrics, or 'all'")
    p.add_argument("--epsilon", type=_epsilon, default=metrics_mod.RELMSE_EPSILON,
                   help=f"ε of relMSE and MAPE, a finite number > 0 (default {metrics_mod.RELMSE_EPSILON:g})")


# -- commands ---------------------------------------------------------------------

def cmd_doctor(args, console) -> int:
    b = local_shading.BACKEND
    info = {"variant": mi.variant(), "libllvm": b.libllvm_path, "llvm_version": b.llvm_version,
            "probe": b.probe, "degraded": b.degraded, "threads": dr.thread_count(),
            "cache": str(cache_dir()),
            "spectral": "on" if mi.is_spectral else f"off (--spectral or LIGHTGAP_VARIANT={plugins.spectral_variant()})"}
    for dist in DOCTOR_PACKAGES:
        try:
            info[dist] = version(dist)
        except PackageNotFoundError:
            info[dist] = "not installed"
    if args.json:
        print(json.dumps(info, indent=1))
    elif not args.quiet:
        width = max(map(len, info))
        for key, value in info.items():
            print(f"{key:<{width}}  {value}")
    if b.degraded:
        console.info("lightgap: doctor: degraded: running on the slow scalar backend")
    return EXIT_FAILURE if b.degraded else 0


def _scene_params(args, default_res=None) -> dict:
    """--set NAME=VALUE items and --res as scene parameters; the resolution may be given once."""
    params = {}
    for item in args.set:
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            raise SceneArgumentError(f"--set expects NAME=VALUE, got '{item}'")
        params[name.strip()] = value.strip()
    if args.res is not None:
        if "resolution" in params:
            raise SceneArgumentError(f"the resolution is given twice (--res {args.res} and --set "
                             f"resolution={params['resolution']}); give one")
        params["resolution"] = args.res
    elif default_res is not None:
        params.setdefault("resolution", default_res)
    return params


def _label(scene: str) -> str:
    """The folder name of a scene: its name, or an XML file's stem."""
    return Path(scene).stem if scene.endswith(".xml") else scene


def comparison_table(result) -> str:
    """The comparison as an aligned text table, with relMSE's ε stated and notes below."""
    names = list(result.rows[0].values)
    columns = ["method", "side", "spp", "seconds"] + [
        f"relmse(ε={result.epsilon:g})" if m == "relmse" else m for m in names]
    body = [[r.method, r.side, r.spp, f"{r.seconds:.3f}"]
            + ["undefined" if m in r.undefined else r.values[m] for m in names] for r in result.rows]
    noise = result.reference_noise
    lines = [f"scene {result.scene.label}; reference: {result.reference.provenance.get('method_label', 'path')}, {result.reference.spp} spp "
             f"(its own noise: mse {noise['mse']:.3g}, relmse {noise['relmse']:.3g})",
             format_table(columns, body)]
    for r in result.rows:
        if r.within_reference_noise:
            lines.append(f"note: {r.method}'s MSE is within {comparison.NOISE_FACTOR:g}x the reference's own MSE "
                         "(its two halves against each other): a difference this small is not measurable here")
        for metric, why in r.undefined.items():
            lines.append(f"note: {metric} is undefined for {r.method}: {why}")
    if result.ambient_fit:
        fit = result.ambient_fit
        rest = ", ".join(f"{m} {cell(fit[m])}" for m in names if m in fit and m not in fit.get("undefined", {}))
        lines.append(f"best ambient for local: I_a = {cell(fit['ambient'])} (least squares); then {rest}")
    if result.light_paths:
        lines += light_paths.text_lines(result.light_paths)
    return "\n".join(lines)


def cmd_compare(args, console) -> int:
    out = args.out or os.path.join(DEFAULT_OUT["compare"], _label(args.scene))
    result = comparison.run(args.scene, methods=args.methods, spp=args.spp, ref_spp=args.ref_spp,
                            seed=args.seed, metrics=args.metrics, epsilon=args.epsilon,
                            store=store_from(args, console), out_dir=out, progress=console.info,
                            ref_method=args.reference, classes=args.classes, **_scene_params(args))
    for note in result.notes:
        console.info(note)
    if args.json:
        print(json.dumps(json_safe(result.as_dict()), indent=1))
    else:
        print(comparison_table(result))
        console.info(f"wrote {len(result.files)} files to {out}/")
    return 0


def cmd_cache(args, console) -> int:
    store = Store(args.cache)
    if args.action == "info":
        info = store.info()
        print(f"{info['root']}: {info['renders']} renders, {info['bytes'] / 1e6:.1f} MB")
    else:
        print(f"removed {store.clear()} renders from {store.root}")
    return 0


def cmd_render(args, console) -> int:
    output = check_output_file(args.output, "-o", (".exr",))
    preview = check_output_file(output.with_suffix(".png"), "the PNG preview")
    result = store_from(args, console).render(args.scene, args.method, args.spp, args.seed, **_scene_params(args))
    # one EXR: the image as R, G, B and the method's AOVs (local:aovs=...) as named channels
    write_render_exr(output, result.image, result.aovs, {"spp": int(result.spp), "seed": str(result.seed)})
    write_png(preview, result.image)
    console.info(f"wrote {output} and {preview} "
                 f"({result.resolution[0]}x{result.resolution[1]}, {result.spp} spp, {result.seconds:.2f} s)")
    return 0


def cmd_diff(args, console) -> int:
    if args.map:
        maps.check_diff_maps(args.map)
    reference, test = read_image(args.reference), read_image(args.test)
    values, undefined, _ = comparison.measure_metrics(reference, test, args.metrics, args.epsilon)
    if args.map:
        written = maps.write_diff_maps(args.map, reference, test, args.epsilon)
        console.info(f"wrote {len(written)} map files beside {args.map}")
    if args.json:
        result = {"reference": args.reference, "test": args.test, "relmse_epsilon": args.epsilon, **values}
        if undefined:
            result["undefined"] = undefined
        print(json.dumps(json_safe(result), indent=1))
        return 0
    for name, value in values.items():
        label = f"relmse(ε={args.epsilon:g})" if name == "relmse" else name
        shown = f"undefined: {undefined[name]}" if name in undefined else cell(value)
        print(f"{label:<16} {shown}")
    return 0


def cmd_converge(args, console) -> int:
    params = _scene_params(args, default_res=CONVERGE_RES)
    out = check_output_dir(args.out or os.path.join(DEFAULT_OUT["converge"], _label(args.scene)))
    spps = [v for v in args.spps.split(",") if v.strip()]
    if not 1 <= analysis.check_count(args.seeds, "--seeds") <= MAX_SEEDS:
        raise InputError(f"--seeds must lie in 1..{MAX_SEEDS}, got {args.seeds}")
    results = analysis.convergence_study(SceneSpec.of(args.scene, **params), args.methods, spps,
                                         args.seeds, args.ref_spp, args.metric, Store(args.cache),
                                         plot=out / "convergence.png", progress=console.info,
                                         ref_method=args.reference)
    if args.json:
        print(json.dumps(json_safe(results), indent=1))
        return 0
    for r in results:
        last = r["rows"][-1]
        print(f"{r['method']:<24} slope vs spp {r['slope_spp']:+.3f}   vs seconds {r['slope_seconds']:+.3f}   "
              f"{r['metric']} at {last['spp']} spp {cell(last['error'])}")
    console.info(f"wrote {out / 'convergence.png'}")
    return 0



def configure(args) -> None:
    """The display (tone mapping) and the Mitsuba variant (--spectral) a rendering command asked for."""
    if hasattr(args, "tonemap"):
        display.configure(args)
    spectral.configure(args)


@contextlib.contextmanager
def configured(args):
    """:func:`configure` for the command's run, and the variant it found back afterwards: ``main()``
    called from Python (a notebook, the tests) leaves the process in the variant it was in."""
    previous = mi.variant()
    configure(args)
    try:
        yield
    finally:
        if mi.variant() != previous:
            spectral.plugins.use_variant(previous)


PARSERS = {"doctor": _add_doctor, "compare": _add_compare, "render": _add_render, "diff": _add_diff,
           "converge": _add_converge, "cache": _add_cache}
RUN = {"converge": cmd_converge, "doctor": cmd_doctor, "compare": cmd_compare, "render": cmd_render,
       "diff": cmd_diff, "cache": cmd_cache}
