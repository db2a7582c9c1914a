"""Registration of lightgap's plugins with Mitsuba, for the active variant.

Mitsuba keeps one plugin registry per variant, and a plugin module binds the
variant's types (``mi.Float``, ``mi.Spectrum``, ...) when it is imported. So,
like Mitsuba's own Python integrators (``mitsuba.ad.integrators``), registering
for a new variant re-imports the plugin modules (``importlib.reload``) under it
before registering their classes. This happens on every ``mi.set_variant``
(a Mitsuba variant callback); :func:`use_variant` also validates the name and
tells child processes (``LIGHTGAP_VARIANT``). The variants each lightgap process may use are every one Mitsuba
was built with (``mi.variants()``): RGB (``llvm_ad_rgb``, ``scalar_rgb``) and
spectral (``llvm_ad_spectral``, ``scalar_spectral``).
"""

import importlib
import os

import mitsuba as mi

from .errors import InputError

__all__ = ["is_plugin", "MODULES", "register_all", "register_modules", "spectral_variant", "usable_variants",
           "use_variant"]

# in import order: the helpers that bind the variant's types (variant.JIT, ...) come first, so that
# the plugins re-imported after them see the new variant's; each plugin module has a register()
MODULES = ("variant", "spectrum", "shading", "media", "direct", "phong", "lights", "local")
_imported_for: dict[str, str] = {}          # module -> the variant it was last imported under
_registered: set[tuple[str, str]] = set()   # (package, variant) pairs done


def register_modules(package: str, names) -> None:
    """Import ``package.name`` for each of ``names`` under ``mi.variant()`` and call its
    ``register()`` where it has one. A module last imported under another variant is re-imported first (its
    classes derive from that variant's ``mi.BSDF``, ...; the registry's factories look the
    class up in the module, so the old variant's entries are re-registered on the way back)."""
    variant = mi.variant()
    current = all(_imported_for.get(f"{package}.{n}") == variant for n in names)
    if current and (package, variant) in _registered:
        return
    for name in names:
        full = f"{package}.{name}"
        module = importlib.import_module(full)
        if _imported_for.get(full, variant) != variant:
            module = importlib.reload(module)
        _imported_for[full] = variant
        if hasattr(module, "register"):
            module.register()
    _registered.add((package, variant))


def is_plugin(obj, cls) -> bool:
    """Whether ``obj`` is an instance of the plugin class ``cls``, or of ``cls`` as an earlier import
    of its module defined it: switching variants re-imports the plugin modules, and a scene loaded
    (and kept loaded) before a switch and back holds instances of the earlier class object.

    Examples
    --------
    >>> from local_shading.phong import Phong
    >>> is_plugin(mi.load_dict({"type": "phong"}), Phong), is_plugin(mi.load_dict({"type": "diffuse"}), Phong)
    (True, False)
    """
    kind = type(obj)
    return isinstance(obj, cls) or (kind.__module__ == cls.__module__ and kind.__qualname__ == cls.__qualname__)


def register_all() -> None:
    """Register ``phong``, ``cosine_spot`` and ``local`` for ``mi.variant()`` (idempotent)."""
    register_modules(__package__, MODULES)


def usable_variants() -> list[str]:
    """The variants Mitsuba was built with that this machine can run: ``cuda_*`` only with a CUDA device."""
    import drjit as dr          # imported by mitsuba already; here for the backend query only
    cuda = bool(dr.has_backend(dr.JitBackend.CUDA))
    return [v for v in mi.variants() if cuda or not v.startswith("cuda")]


def use_variant(variant: str) -> str:
    """Switch Mitsuba to ``variant`` and register lightgap's plugins there; returns the previous one.

    Also sets ``LIGHTGAP_VARIANT``, so that worker processes (sweeps) start in the same variant."""
    if variant not in usable_variants():
        raise InputError(f"unknown Mitsuba variant '{variant}' (available here: {', '.join(usable_variants())})")
    previous = mi.variant()
    mi.set_variant(variant)          # the variant callback registers the plugins
    os.environ["LIGHTGAP_VARIANT"] = variant
    return previous


def spectral_variant() -> str:
    """The spectral variant matching the backend: ``llvm_ad_spectral``, or ``scalar_spectral``
    when lightgap runs on the scalar fallback."""
    return "llvm_ad_spectral" if (mi.variant() or "").startswith("llvm") else "scalar_spectral"


def _register_global() -> None:
    """global_shading's plugins too, when that package is in use."""
    import sys
    module = sys.modules.get("global_shading.plugins")
    if module is not None and hasattr(module, "register_all"):
        module.register_all()


def _on_variant_change(old, new) -> None:
    """``mi.set_variant`` calls this after a switch: the plugins follow the variant."""
    if new is not None:
        register_all()
        _register_global()


mi.detail.add_variant_callback(_on_variant_change)
