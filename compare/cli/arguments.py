"""The options several subcommands share, each declared once (``--cache`` on every command that renders),
and the options one command refuses because another takes them (``report --methods``: one line naming
``lightgap research``)."""

from __future__ import annotations

import argparse

from local_shading.errors import InputError

__all__ = ["add_cache_argument", "add_refused", "CACHE_HELP", "LECTURE_ONLY", "OWNER", "refuse_given",
           "RESEARCH_ONLY"]

CACHE_HELP = "render cache folder (default: the user's cache)"
RESEARCH_ONLY = ("methods", "reference", "equal_time", "inset", "repeats", "set", "seed", "metrics", "epsilon", "classes")
LECTURE_ONLY = ("quality", "sections")
# the command that takes an option, and what it is for, as the one line of a command that does not says it
OWNER = {**{name: "`lightgap research` (your scenes x methods against a reference)" for name in RESEARCH_ONLY},
         **{name: "`lightgap report` (the lecture)" for name in LECTURE_ONLY}}


def add_cache_argument(p, more: str = "") -> None:
    """``--cache DIR``: the render store's folder (:class:`compare.engine.store.Store`); ``more``
    adds what the subcommand does with it."""
    p.add_argument("--cache", metavar="DIR", help=CACHE_HELP + more)


def add_refused(p, names) -> None:
    """Options of :data:`OWNER` that ``p`` accepts only to refuse them by name (hidden from --help)."""
    for name in names:
        # nargs="?": an option that takes no value where it belongs (research --classes) is refused alike
        p.add_argument("--" + name.replace("_", "-"), dest=name, default=None, nargs="?", const="",
                       help=argparse.SUPPRESS)


def refuse_given(args, names) -> None:
    """One line for the first of ``names`` given: which command takes it (``--sweep DIR``: ``sweep-page``)."""
    given = [n for n in names if getattr(args, n, None) is not None]
    if given[:1] == ["sweep"]:
        raise InputError(f"a finished sweep's page is a command of its own: `lightgap sweep-page {args.sweep}`, "
                         f"not `lightgap {args.command} --sweep`")
    if given:
        option = "--" + given[0].replace("_", "-")
        raise InputError(f"{option} is an option of {OWNER[given[0]]}, not of `lightgap {args.command}`")
