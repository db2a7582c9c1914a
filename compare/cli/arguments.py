"""The options several subcommands share, each declared once (``--cache`` on every command that renders)."""

from __future__ import annotations

__all__ = ["CACHE_HELP", "add_cache_argument"]

CACHE_HELP = "render cache folder (default: the user's cache)"


def add_cache_argument(p, more: str = "") -> None:
    """``--cache DIR``: the render store's folder (:class:`compare.engine.store.Store`); ``more``
    adds what the subcommand does with it."""
    p.add_argument("--cache", metavar="DIR", help=CACHE_HELP + more)
