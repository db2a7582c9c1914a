"""The one exception type for bad input, shared by every lightgap layer.

A plugin, a scene builder or a metric raises :class:`InputError` when what it
was given is wrong (a negative exponent, an unknown scene, images of different
sizes). The CLI prints it as one line and exits with code 2; a notebook sees an
ordinary ``ValueError``.
"""


class InputError(ValueError):
    """Bad input from the user: printed as one line, exit code 2."""
