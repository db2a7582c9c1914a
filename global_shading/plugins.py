"""Registration of the global-side plugins with Mitsuba, for the active variant.

Each entry of :data:`MODULES` is a module of this package with a ``register()``
function; Mitsuba keeps one plugin registry per variant, so a program that
switches variant calls :func:`register_all` again.
"""

from local_shading.plugins import register_modules

MODULES: tuple[str, ...] = ("radiosity.integrator", "bdpt.integrator", "lightpaths.integrator")


def register_all() -> None:
    """Register every module of :data:`MODULES` for ``mi.variant()`` (idempotent; after a
    variant switch the modules are re-imported under the new variant first)."""
    register_modules(__package__, MODULES)
