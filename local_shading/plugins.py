"""Registration of lightgap's plugins with Mitsuba, for the active variant.

Mitsuba keeps one plugin registry per variant, so a program that switches
variant after importing lightgap calls :func:`register_all` again.
"""

import mitsuba as mi

_registered: set[str] = set()


def register_all() -> None:
    """Register ``phong``, ``cosine_spot`` and ``local`` for ``mi.variant()`` (idempotent)."""
    variant = mi.variant()
    if variant in _registered:
        return
    from . import lights, local, phong
    phong.register()
    lights.register()
    local.register()
    _registered.add(variant)
