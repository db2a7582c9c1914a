"""Light path expressions: a path tracer whose light is sorted into classes by its events.

One concept per module: :mod:`.expressions` (the regular language over a path's events,
Heckbert's L (D|G|S)* E, compiled to minimal DFAs), :mod:`.classes` (named expressions, the
default partition into six classes, and a render's shares), :mod:`.tables` (the DFAs as one
UInt32 table for look-ups in a kernel) and :mod:`.integrator` (the Mitsuba integrator
``lightpaths``).
"""

__all__ = []          # the API is in the submodules named above
