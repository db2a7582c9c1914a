"""The ``lightgap`` command: a thin layer over functions a notebook can call.

Conventions every subcommand follows:
exit code 0 on success, 1 on a failure (or a degraded ``doctor``), 2 on bad
usage or input; an expected failure prints exactly one line
``lightgap: error: ...`` on stderr, never a traceback (``--debug`` shows it).
``--quiet`` prints only results, ``--verbose`` adds detail.

This module is what every command imports: the parser's skeleton, the exit codes, the signal
handling. Each subcommand's arguments and body live in a module of :data:`ELSEWHERE`, imported
only when that subcommand runs, so that ``lightgap --help`` and ``lightgap scenes`` import neither
Mitsuba nor numpy (issue 29).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import textwrap
import threading
import warnings

__all__ = ["build_parser", "COMMANDS", "command_in", "Console", "ELSEWHERE", "EPILOG", "EXIT_FAILURE",
           "EXIT_INTERRUPTED", "EXIT_TERMINATED", "EXIT_USAGE", "main", "ORDER", "Parser", "subcommand_module",
           "Terminated", "UsageError"]

EPILOG = textwrap.dedent("""\
    examples:
      lightgap doctor                              check the rendering backend
      lightgap scenes                              list the teaching scenes
      lightgap compare cornell-box                 local vs global, table + images in reports/compare/cornell-box/
      lightgap compare cornell-box --res 64 --spp 4 --ref-spp 64 --json
      lightgap render cornell-box --method local:shading=flat -o flat.exr
      lightgap diff reports/compare/cornell-box/reference.exr flat.exr --map err.png
      lightgap converge cornell-box                error against spp and seconds for path, ptracer, local
      lightgap sweep cornell-box --param wall_albedo=0.1:0.9:5 --methods local,path
      lightgap sweep-page reports/sweep-cornell-box-1a2b3c   the sweep's HTML page
      lightgap report                              the lecture's HTML report, reports/index.html (`make report`)
      lightgap research --scenes my.xml,cornell-box --methods local,whitted,bdpt   your scenes x methods
""")
# Every subcommand's arguments and body live in a module of its own (compare/cli/MODULE.py): name ->
# (module, summary). Only the module of the command being run is imported: rendering imports Mitsuba,
# the lecture, the research reports, sweeps and the web app each import much that `lightgap scenes`
# or `--help` never needs.
ELSEWHERE = {
    "doctor": ("commands", "report the rendering backend and versions"),
    "compare": ("commands", "render a scene locally and globally and measure the gap"),
    "report": ("report", "the main job: an HTML report of the lecture, local vs global, on the teaching scenes"),
    "figure": ("report", "export a lecture section's or a scene's figures for slides (PNG, PDF, SVG + caption)"),
    "research": ("research", "your scenes (XML or by name) x any methods against one reference: an HTML report"),
    "scenes": ("scenes", "list the scenes, or describe one"),
    "render": ("commands", "render one scene with one method to an EXR (and PNG) file"),
    "diff": ("commands", "compare two images you already have (EXR or PNG)"),
    "converge": ("commands", "error against spp and seconds, with log-log slopes"),
    "sweep": ("sweep", "sweep scene and method parameters; each point compared with the reference"),
    "sweep-page": ("sweep", "write the HTML page of a finished sweep's folder"),
    "explore": ("explore", "a live web page: move a slider, see local and global illumination change"),
    "cache": ("commands", "show or clear the render cache"),
    "methods": ("methods", "every method and its options (name, range, default) as Markdown tables"),
}

ORDER = ("doctor", "compare", "report", "figure", "research", "scenes", "render", "diff", "converge", "sweep",
         "sweep-page", "explore", "cache", "methods")      # as `lightgap --help` lists them
EXIT_USAGE, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_TERMINATED = 2, 1, 130, 128 + signal.SIGTERM


class UsageError(ValueError):
    """Bad command-line usage (exit code 2). Like :class:`local_shading.errors.InputError` (bad input
    from the library: exit code 2 too) but not derived from it: that module is imported with its
    package, which imports Mitsuba, and the parser must not need Mitsuba."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (kill, timeout, docker stop): unwinds like Ctrl-C, so temporary files are removed."""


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


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``lightgap`` parser. With ``command`` (a name, or "" for none), the subcommands of
    :data:`ELSEWHERE` other than it are declared by name and summary only, so that only its module
    is imported; without, every subcommand is declared in full."""
    parser = Parser(prog="lightgap", description="How far local illumination is from global "
                    "illumination, rendered with Mitsuba 3 and measured with image metrics.",
                    epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in ORDER:
        if command is None or command == name:
            subcommand_module(name).PARSERS[name](sub, _command)
        else:
            sub.add_parser(name, help=ELSEWHERE[name][1], add_help=False)
    return parser


def subcommand_module(name: str):
    """The module of compare.cli that holds subcommand ``name`` (of :data:`ELSEWHERE`), imported now:
    the one allowed import below the top of a module, so that a command imports only its own."""
    return importlib.import_module(f"{__package__}.{ELSEWHERE[name][0]}")


def command_in(argv) -> str:
    """The subcommand named in ``argv`` ("" when none): the first word that is not an option (the
    options before it, -q, -v, --debug and -h, take no value)."""
    return next((a for a in argv if not a.startswith("-")), "")


def _command(sub, name: str, summary: str | None, examples: list, description: str | None = None):
    """A subcommand with the common options and an examples section in its --help (``summary`` None:
    the one in :data:`ELSEWHERE`)."""
    summary = summary or ELSEWHERE[name][1]
    epilog = None
    if examples:
        epilog = "examples:\n" + "".join(f"  {e}\n" for e in examples)
    p = sub.add_parser(name, help=summary, description=description or summary, epilog=epilog,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(p)
    return p


class _Signals:
    """SIGINT and SIGTERM unwind the work as exceptions, so atomic writes remove their
    temporary files; which signal arrived is remembered, because a render wraps whatever
    is raised inside it in an error of its own."""

    def __init__(self):
        self.received = None
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc_info):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _handle(self, signum, frame):
        self.received = signum
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _parse(argv) -> argparse.Namespace:
    """The parsed arguments, with the modules the command runs imported: this runs before
    :class:`_Signals` turns signals into exceptions, because an exception raised inside a native
    module's import (Mitsuba's, drjit's) aborts the process; until then a signal ends it as
    ``compare/__init__.py``'s early handlers do (one line, the CLI's exit code)."""
    args = build_parser(command_in(argv)).parse_args(argv)
    if args.command is None:
        raise UsageError("no command given; one of " + ", ".join(ORDER) + " (see 'lightgap --help')")
    if hasattr(args, "tonemap") or hasattr(args, "spectral"):     # a command that renders: Mitsuba's variant
        subcommand_module("render")
    return args


def _run(args, console_hook) -> int:
    console = Console(args.quiet, args.verbose)
    console_hook(console)
    run = subcommand_module(args.command).RUN[args.command]
    with contextlib.ExitStack() as scope:
        if hasattr(args, "tonemap") or hasattr(args, "spectral"):
            scope.enter_context(subcommand_module("render").configured(args))
        if hasattr(args, "executor"):
            from .arguments import executors_closed   # it imports the render store (Mitsuba): commands that render only
            scope.enter_context(executors_closed())    # the pools and Dask clients the command's store opened
        return run(args, console)


def _is_input_error(exc: BaseException) -> bool:
    """Whether ``exc`` is the library's :class:`InputError`: only raised once its module is loaded."""
    errors = sys.modules.get("local_shading.errors")
    return errors is not None and isinstance(exc, errors.InputError)


def _exit_code(exc: BaseException, received, debug: bool) -> int:
    """The one line and exit code for an exception that ended a command."""
    if received is not None or isinstance(exc, KeyboardInterrupt):
        if received == signal.SIGTERM or isinstance(exc, Terminated):
            print("lightgap: terminated", file=sys.stderr)
            return EXIT_TERMINATED
        print("lightgap: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if isinstance(exc, UsageError) or (_is_input_error(exc) and not debug):
        print(f"lightgap: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if debug or not isinstance(exc, Exception):      # --debug, or SystemExit from --help
        raise exc
    print(f"lightgap: error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
          file=sys.stderr)
    return EXIT_FAILURE


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        args = _parse(argv)
    except BaseException as exc:
        return _exit_code(exc, None, debug)
    with _Signals() as signals, warnings.catch_warnings():
        def show_warnings_on(console):
            warnings.showwarning = lambda message, *a, **k: console.info(f"lightgap: warning: {message}")
        try:
            return _run(args, show_warnings_on)
        except BaseException as exc:
            return _exit_code(exc, signals.received, debug)


# the rendering commands' names, where they were before they moved to .commands (tests, notebooks)
_MOVED = {"cmd_cache", "cmd_compare", "cmd_converge", "cmd_diff", "cmd_doctor", "cmd_render", "comparison_table",
          "CONVERGE_RES", "DEFAULT_OUT", "DOCTOR_PACKAGES", "MAX_SEEDS", "_scene_params", "_label"}


def __getattr__(name: str):
    """PEP 562: :mod:`.commands`' names, imported when first asked for (that module imports Mitsuba)."""
    if name == "COMMANDS":
        return subcommand_module("render").RUN
    if name in _MOVED:
        return getattr(subcommand_module("render"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if __name__ == "__main__":
    sys.exit(main())
