"""lightgap's Mitsuba plugins: the lecture's local illumination as Mitsuba 3 plugins.

Importing this package first picks the Mitsuba variant and a libLLVM that works
(:mod:`local_shading.backend`), then registers

- BSDF ``phong`` (:mod:`local_shading.phong`),
- emitter ``cosine_spot`` (:mod:`local_shading.lights`),
- integrator ``local`` (:mod:`local_shading.local`),

so that ``mi.load_dict({"type": "phong"})`` and ``<bsdf type="phong">`` work.
"""

import contextlib
import os
import sys

from . import backend as _backend
from .errors import InputError


def _one_line_at_exit(exc_type, exc, tb, _previous=sys.excepthook):
    """An :class:`InputError` that escapes while lightgap is being imported (a bad
    ``LIGHTGAP_VARIANT``, drjit imported first with a bad libLLVM) ends the program
    like the CLI does: one line, exit code 2. This runs before the CLI's own handler
    exists. Anything else goes to Python's usual handler."""
    if not isinstance(exc, InputError):
        return _previous(exc_type, exc, tb)
    print(f"lightgap: error: {exc}", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(2)


def _refuse_at_import(message: str):
    sys.excepthook = _one_line_at_exit
    raise InputError(message)


try:
    BACKEND = _backend.choose()
except InputError as _exc:
    _refuse_at_import(str(_exc))
if BACKEND.warning:
    print(BACKEND.warning, file=sys.stderr)

# On the fallback, drjit still tries the libLLVM it was pointed at and prints two lines
# about it; the warning above already said so, once.
_quiet = _backend.folded_output() if BACKEND.warning and "drjit" not in sys.modules else contextlib.nullcontext()
with _quiet:
    import mitsuba as mi  # noqa: E402  (only after the backend is chosen)

try:
    mi.set_variant(BACKEND.variant)
except (ImportError, AttributeError, ValueError):
    import drjit as _dr       # loaded by mitsuba: which of Mitsuba's variants can run here
    _usable = [v for v in mi.variants() if _dr.has_backend(_dr.JitBackend.CUDA) or not v.startswith("cuda")]
    _refuse_at_import(f"LIGHTGAP_VARIANT={BACKEND.variant!r} is not a Mitsuba variant on this machine; "
                      f"one of {', '.join(_usable)}")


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

from . import plugins as _plugins  # noqa: E402

_plugins.register_all()

__all__ = ["BACKEND", "InputError", "mi"]
__version__ = "0.2.0"
