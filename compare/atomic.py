"""Atomic file writes for the comparison engine: see :mod:`local_shading.atomic` (the one home).

- :func:`target`: a temporary path, for libraries that write by path (OpenEXR, matplotlib);
- :func:`open_text`: a text file object, for ``json.dump`` and ``write``.
"""

from local_shading.atomic import current_umask, open_text, target, temp_name  # noqa: F401

__all__ = ["current_umask", "open_text", "target", "temp_name"]
