"""lightgap's comparison engine: where local illumination meets global illumination.

A path-traced reference and direct lighting alone, on a tiny Cornell box (a doctest: it
runs with the test suite, so it is kept small; the README shows real sizes):

>>> from compare import render, metrics
>>> ref = render("cornell-box", "path", spp=16, resolution=16)
>>> test = render("cornell-box", "direct", spp=4, resolution=16)
>>> values = metrics.compute(ref.image, test.image, ["relmse", "missing_energy"])
>>> 0 < values["missing_energy"] < 1        # direct light misses what bounces
True
"""

import os as _os
import signal as _signal
import sys as _sys

# Run as the program (``python -m compare``: argv[0] is "-m" while the package is imported; the
# ``lightgap`` console script), Ctrl-C or SIGTERM during the imports that follow (the CLI's) ends in
# the CLI's one line and exit code (130, 143), not a KeyboardInterrupt traceback: the CLI installs
# its own handlers once it runs. Imported as a library (a notebook), Python's defaults stay.
if _sys.argv[:1] == ["-m"] or _os.path.basename(_sys.argv[0] if _sys.argv else "") == "lightgap":
    def _stopped_while_starting(signum, frame):
        _sys.stderr.write("lightgap: terminated\n" if signum == _signal.SIGTERM else "lightgap: interrupted\n")
        _os._exit(143 if signum == _signal.SIGTERM else 130)    # nothing to clean up yet: no file is open
    for _signum in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(_signum, _stopped_while_starting)

import importlib as _importlib  # noqa: E402

# PEP 562: the API's names are imported when first used, so that `import compare` (and the
# command line, which lives in compare.cli) does not import Mitsuba, numpy or the metrics' libraries
# before a command needs them. local_shading (the backend and the plugins) comes with each of them.
# name -> (module, attribute; None: the module itself)
_LAZY = {"Render": ("compare.engine.render", "Render"), "SceneSpec": ("compare.engine.render", "SceneSpec"),
         "render": ("compare.engine.render", "render"), "comparison": ("compare.studies.comparison", None),
         "metrics": ("compare.metrics", None)}

__all__ = ["Render", "SceneSpec", "comparison", "metrics", "render"]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module_name, attribute = _LAZY[name]
    module = _importlib.import_module(module_name)
    value = module if attribute is None else getattr(module, attribute)
    globals()[name] = value          # once: the next access is an ordinary attribute
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
