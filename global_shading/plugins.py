"""Registration of the global-side plugins with Mitsuba, for the active variant.

Each entry of :data:`MODULES` is a module of this package with a ``register()``
function; Mitsuba keeps one plugin registry per variant, so a program that
switches variant calls :func:`register_all` again.
"""

import importlib

import mitsuba as mi

MODULES: tuple[str, ...] = ("radiosity", "bdpt")
_registered: set[str] = set()


def register_all() -> None:
    """Register every module of :data:`MODULES` for ``mi.variant()`` (idempotent)."""
    variant = mi.variant()
    if variant in _registered:
        return
    for name in MODULES:
        importlib.import_module(f"{__package__}.{name}").register()
    _registered.add(variant)
