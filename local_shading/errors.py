"""The one exception type for bad input, shared by every lightgap layer.

A plugin, a scene builder or a metric raises :class:`InputError` when what it
was given is wrong (a negative exponent, an unknown scene, images of different
sizes). The CLI prints it as one line and exits with code 2; a notebook sees an
ordinary ``ValueError``.
"""

__all__ = ["InputError", "plugin_error"]


class InputError(ValueError):
    """Bad input from the user: printed as one line, exit code 2."""


# Mitsuba re-raises an exception from a Python plugin's constructor as a RuntimeError whose
# text is the parser's location, a Python traceback and, on its last line, "InputError: <message>"
_PLUGIN_MARKERS = ("InputError: ", "local_shading.errors.InputError: ")


def plugin_error(exc: BaseException) -> "InputError | None":
    """The InputError a lightgap plugin raised while Mitsuba loaded a scene, or None.

    A plugin's message (``phong BSDF 'floor': exponent must be a positive number, got -1``)
    is one line; Mitsuba's loader wraps it in a RuntimeError with a traceback. This
    recovers the plugin's own message, for the CLI to show as it is.

    Examples
    --------
    >>> wrapped = RuntimeError('[parser.cpp:1718] At string (line 2, col 5): failed to '
    ...                        'instantiate bsdf plugin of type "phong": Traceback (most '
    ...                        'recent call last):\\n  File "phong.py", line 9\\n'
    ...                        "InputError: phong BSDF 'b': unknown lobe 'x'")
    >>> plugin_error(wrapped)
    InputError("phong BSDF 'b': unknown lobe 'x'")
    >>> plugin_error(RuntimeError("something else")) is None
    True
    """
    if isinstance(exc, InputError):
        return exc
    for line in reversed(str(exc).strip().splitlines()):
        line = line.strip()
        for marker in _PLUGIN_MARKERS:
            if line.startswith(marker):
                return InputError(line[len(marker):])
    return None
