"""lightgap's Mitsuba plugins: the lecture's local illumination as Mitsuba 3 plugins.

Importing this package first picks the Mitsuba variant and a libLLVM that works
(:mod:`local_shading.backend`), then registers

- BSDF ``phong`` (:mod:`local_shading.phong`),
- emitter ``cosine_spot`` (:mod:`local_shading.lights`),
- integrator ``local`` (:mod:`local_shading.local`),

so that ``mi.load_dict({"type": "phong"})`` and ``<bsdf type="phong">`` work.
"""

import sys

from . import backend as _backend

BACKEND = _backend.choose()
if BACKEND.warning:
    print(BACKEND.warning, file=sys.stderr)

import mitsuba as mi  # noqa: E402  (only after the backend is chosen)

mi.set_variant(BACKEND.variant)


class _StderrAppender(mi.Appender):
    """Mitsuba's log to stderr, so that stdout carries only results (tables, JSON)."""

    def append(self, level, text):
        print(text, file=sys.stderr)

    def log_progress(self, progress, name, formatted, eta, ptr=None):
        pass


_logger = mi.logger()
if _logger is not None:
    _logger.clear_appenders()
    _logger.add_appender(_StderrAppender())

from .errors import InputError  # noqa: E402
from . import plugins as _plugins  # noqa: E402

_plugins.register_all()

__all__ = ["BACKEND", "InputError", "mi"]
__version__ = "0.1.0"
