"""``lightgap sweep``: its arguments, the spec they make, the run with a progress bar, the summary table
(the sweep itself is :mod:`compare.sweep`); and ``lightgap sweep-page DIR``, a finished sweep's HTML page."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from tqdm import tqdm

import mitsuba_scenes
from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine.util import json_safe
from ..engine.numbers import cell, format_table
from ..studies import spectral
from ..sweep import default_out, page, run
from ..sweep.plan import check_raw_keys, parameter_kinds
from ..sweep.runner import check_executor, check_outputs
from ..sweep.spec import Spec, flatten_table, read_file, split_assignment, validate
from .arguments import add_cache_argument

__all__ = ["add_page_parser", "add_parser", "describe", "format_summary", "main", "PARSERS", "RUN", "run_page"]


def add_parser(sub, command) -> None:
    """The ``sweep`` subcommand's arguments (``command`` is cli's helper that adds the common ones)."""
    p = command(sub, "sweep", None,
                ["lightgap sweep cornell-box --param wall_albedo=0.1:0.9:9 --param box_exponent=1,10,100,1000",
                 "lightgap sweep cornell-box --param local.ambient=0:0.2:5 --methods local,path --repeats 3",
                 "lightgap sweep --spec examples/sweep-albedo.toml --executor process --workers 2",
                 "lightgap sweep --spec study.toml --executor dask --scheduler tcp://10.0.0.5:8786"],
                "Values: a:b:n (linear), a:b:n:log, or a list 1,10,100. Keys: a scene's parameters "
                "(`lightgap scenes NAME`), METHOD.OPTION (e.g. local.ambient), or raw mi.traverse keys. "
                "Writes results.csv, summary.csv, sweep.json and plots/ into --out; re-running the same "
                "command resumes what is missing.")
    p.add_argument("target", nargs="?", help="scene name(s), comma-separated, or a sweep file (.toml/.json)")
    p.add_argument("--spec", metavar="FILE", help="sweep file (TOML or JSON); the options below override it")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUES",
                   help="a swept parameter, repeatable: a:b:n, a:b:n:log or v1,v2,...")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a fixed scene parameter")
    p.add_argument("--res", help="resolution N or WxH (a fixed scene parameter)")
    p.add_argument("--methods", help="comma-separated methods (default: local)")
    p.add_argument("--metrics", help="comma-separated metrics (default: the default suite)")
    p.add_argument("--spp", help="samples per pixel of the methods (default 16)")
    p.add_argument("--ref-spp", help="samples per pixel of the reference (default 256)")
    p.add_argument("--seed", help="seed of the first repeat (default 0)")
    p.add_argument("--repeats", help="independent repeats per point, seeds SEED, SEED+1, ... (default 1)")
    p.add_argument("--epsilon", help="ε of relMSE (default 0.01)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: reports/sweep-SCENE-HASH)")
    p.add_argument("--executor", default="inprocess", help="inprocess (default), process or dask")
    p.add_argument("--workers", default="2", help="processes for process and dask (default 2)")
    p.add_argument("--scheduler", help="a running Dask scheduler, tcp://HOST:PORT (default: a local cluster)")
    add_cache_argument(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--describe", action="store_true",
                   help="list the scene's parameters: traversable (in place) or structural (rebuild)")
    spectral.add_spectral_argument(p)


def _data_from_args(args) -> dict:
    data = {}
    spec_file = args.spec
    target = args.target
    if target and target.lower().endswith((".toml", ".json")):
        if spec_file:
            raise InputError("give a sweep file either as the argument or with --spec, not both")
        spec_file, target = target, None
    if spec_file:
        data = read_file(spec_file)
    if target:
        data.pop("scene", None)
        data["scenes"] = [s.strip() for s in target.split(",") if s.strip()]
    params = _merged(data, "params", [split_assignment(item, "--set") for item in args.set], "--set", "given")
    if args.res is not None and isinstance(params, dict):
        params["resolution"] = args.res
    if params:
        data["params"] = params
    if args.param:
        data["grid"] = _merged(data, "grid", [split_assignment(item) for item in args.param], "--param", "swept")
    for field, value in (("methods", args.methods), ("metrics", args.metrics)):
        if value is not None:
            data[field] = value if field == "methods" else [m for m in value.split(",") if m.strip()]
    for field, value in (("spp", args.spp), ("ref_spp", args.ref_spp), ("seed", args.seed),
                         ("repeats", args.repeats)):
        if value is not None:
            data[field] = value
    if args.epsilon is not None:
        data["epsilon"] = metrics_mod.check_epsilon(args.epsilon, "--epsilon")
    if "scene" not in data and "scenes" not in data:
        raise InputError("name a scene (lightgap sweep SCENE --param ...) or a file (--spec FILE)")
    return data


def _merged(data: dict, field: str, items: list, flag: str, verb: str):
    """The file's ``field`` table with the command line's ``items`` (NAME, VALUE) over it; a name given
    twice on the command line is refused (it would silently keep the last). A ``field`` that is not a
    table is left as it is, for :func:`validate` to refuse."""
    table = data.get(field, {})
    if not isinstance(table, dict):
        return table
    table, named = flatten_table(table) if field == "grid" else dict(table), set()
    for name, value in items:
        if name in named:
            hint = f"give its values once: {flag} {name}=A,B,C" if flag == "--param" else "give it once"
            raise InputError(f"{flag} {name}: is {verb} twice ({hint})")
        named.add(name)
        table[name] = value
    return table


def main(args, console) -> int:
    """The body of ``lightgap sweep``."""
    check_executor(args.executor, args.workers, args.scheduler)
    if args.describe:
        return describe(args)
    spec = validate(_data_from_args(args), args.spec or args.target or "sweep")
    check_raw_keys(spec)
    out = Path(args.out) if args.out else default_out(spec)
    check_outputs(out, spec)                      # an unwritable --out fails before any render
    bar = _LazyBar(spec.task_count(), console.quiet)
    try:
        with bar:
            outcome = run(spec, out, args.executor, args.workers, args.scheduler, store=args.cache,
                          progress=bar.update, say=console.info)
    except KeyboardInterrupt:
        print(f"lightgap: sweep stopped; the finished tasks are in {out / 'results.csv'}: "
              "re-run the same command to resume", file=sys.stderr)      # even with --quiet
        raise
    info = outcome.info
    console.info(f"sweep: {info['tasks'] - info['done_before']} task(s) run, {info['done_before']} resumed; "
                 f"{info['kernels_compiled']} new kernel(s) ({info['kernels_llvm_compiled']} compiled, the rest "
                 "from drjit's disk cache), "
                 f"{info['rebuilds']} scene load(s); "
                 f"wrote {len(outcome.files)} files to {out}/")
    if args.json:
        print(json.dumps(json_safe(outcome.summary), indent=1))
    else:
        print(format_summary(outcome.summary, spec))
    return 0


def describe(args) -> int:
    """``lightgap sweep SCENE --describe``: each parameter, its domain and how a sweep changes it."""
    if not args.target or args.target.lower().endswith((".toml", ".json", ".xml")):
        raise InputError("--describe needs a named scene (lightgap sweep cornell-box --describe)")
    fixed = {}
    for item in args.set:
        name, value = split_assignment(item, "--set")
        fixed[name] = value
    mitsuba_scenes.validate(args.target, fixed)
    kinds = parameter_kinds(args.target, fixed)
    for p in mitsuba_scenes.get(args.target).parameters:
        print(f"  {kinds[p.name]:<11}  {p.describe()}")
    print("traversable: swept in place through mi.traverse (no rebuild, no new kernel); structural: the "
          "scene is rebuilt per value. Method options sweep as METHOD.OPTION (e.g. local.ambient).")
    return 0


class _LazyBar:
    """A tqdm progress bar that appears with the first finished task (so a refusal before any
    render stays one line)."""

    def __init__(self, total: int, quiet: bool):
        self.total, self.quiet, self.bar = total, quiet, None

    def update(self, n: int = 1) -> None:
        if self.bar is None:
            self.bar = tqdm(total=self.total, disable=self.quiet, unit="task", desc="sweep", leave=False)
        self.bar.update(n)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False


def format_summary(summary: list[dict], spec: Spec) -> str:
    """The summary as an aligned text table: one line per point and method, a column per metric."""
    keys = spec.keys
    lines = {}
    for r in summary:
        ident = (r["scene"], r["point"], r["method"])
        line = lines.setdefault(ident, {"scene": r["scene"], **{k: r[k] for k in keys}, "method": r["method"]})
        mean = r["mean"]
        text = cell(mean)
        if r["n"] > 1:
            text += f" ±{(r['ci95_high'] - r['ci95_low']) / 2:.2g}"
        line[r["metric"]] = text
    header = (["scene"] if len(spec.scenes) > 1 else []) + keys + ["method"] + list(spec.metrics)
    body = [[str(line.get(h, "")) for h in header] for line in lines.values()]
    out = [format_table(header, body)]
    if spec.repeats > 1:
        out.append(f"(± = half the 95 % interval over {spec.repeats} repeats)")
    return "\n".join(out)


def add_page_parser(sub, command) -> None:
    """The ``sweep-page`` subcommand's arguments."""
    p = command(sub, "sweep-page", None, ["lightgap sweep-page reports/sweep-cornell-box-1a2b3c",
                                          "lightgap sweep-page my-sweep/ --out slides/"],
                "Writes the page of the sweep in DIR (its summary table and plots) as sweep-DIRNAME.html into "
                "--out, beside the lecture's report (default reports/).")
    p.add_argument("folder", metavar="DIR", help="a finished sweep's folder (what `lightgap sweep --out` wrote)")
    p.add_argument("--out", default="reports", metavar="DIR", help="output folder (default reports/)")


def run_page(args, console) -> int:
    """``lightgap sweep-page``: print the page's path."""
    print(page.write(args.folder, args.out))
    return 0


PARSERS = {"sweep": add_parser, "sweep-page": add_page_parser}
RUN = {"sweep": main, "sweep-page": run_page}
