"""lightgap's plugins for the global side that Mitsuba 3 lacks.

Importing this package (after :mod:`local_shading`, which picks the backend)
registers, for the active variant, the integrators listed in
:mod:`global_shading.plugins` — radiosity and bidirectional path tracing as they
land — so that ``mi.load_dict({"type": "radiosity"})`` works.
"""

import local_shading  # noqa: F401  (backend and variant first)

from . import plugins as _plugins  # noqa: E402

_plugins.register_all()
