"""What differs between Mitsuba's variants, in one place, for the plugins.

In JIT variants (``llvm_*``, ``cuda_*``) a value is an array of lanes: masks are
arrays, a hit's shape or emitter is an array of pointers (null lanes are masked
off by the calls themselves), and Python ``if`` cannot branch on a lane. In scalar
variants (``scalar_*``) a value is one sample: masks are plain ``bool``\\ s, a
missing emitter is ``None``, and an early ``return`` is the only way not to call
through a missing object. Plugins ask this module instead of testing the variant
themselves.

The variant can change inside one process (``mi.set_variant``; the plugin modules are
then re-imported, :mod:`local_shading.plugins`). So nothing here is fixed at import:
``from .variant import JIT`` reads the active variant each time a module imports it,
and the helpers ask at each call.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

__all__ = ["as_mesh", "is_jit", "logical_not", "no_emitter"]


def is_jit() -> bool:
    """True if the active variant is a JIT one; False in scalar variants, where objects are plain pointers."""
    return dr.is_jit_v(mi.Float)


def __getattr__(name):
    # ``JIT``: the active variant's answer, computed when a plugin module imports it
    if name == "JIT":
        return is_jit()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def logical_not(mask):
    """Negation of a mask; ``~`` on a scalar variant's plain bool would be integer negation (``~True == -2``)."""
    return mask ^ True


def no_emitter(emitter) -> bool:
    """True when a scalar variant's hit has no emitter (``None``); never in JIT variants,
    where a null lane is simply masked off by ``emitter.eval``."""
    return not is_jit() and emitter is None


def as_mesh(shape):
    """``shape`` as a mesh, to reach its faces and vertices: a ``MeshPtr`` array in JIT
    variants, the shape object itself in scalar ones."""
    return mi.MeshPtr(shape) if is_jit() else shape
