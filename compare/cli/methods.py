"""The ``methods`` subcommand: every method and option as Markdown tables (docs/METHODS.md is its output)."""

from __future__ import annotations

from ..engine import methods

__all__ = ["add_parser", "PARSERS", "run", "RUN"]


def add_parser(sub, command) -> None:
    """The ``methods`` subcommand's arguments (``command`` is cli's helper that adds the common ones)."""
    command(sub, "methods", "every method and its options (name, range, default) as Markdown tables",
            ["lightgap methods", "lightgap methods > docs/METHODS.md"])


def run(args, console) -> int:
    print(methods.markdown(), end="")
    return 0


# the tables a subcommand module of compare.cli offers its dispatcher: name -> declare, name -> run
PARSERS = {"methods": add_parser}
RUN = {"methods": run}
