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
# ``lightgap`` console script), Ctrl-C or SIGTERM during the second or two of imports below ends in
# the CLI's one line and exit code (130, 143), not a KeyboardInterrupt traceback: the CLI installs
# its own handlers once it runs. Imported as a library (a notebook), Python's defaults stay.
if _sys.argv[:1] == ["-m"] or _os.path.basename(_sys.argv[0] if _sys.argv else "") == "lightgap":
    def _stopped_while_starting(signum, frame):
        _sys.stderr.write("lightgap: terminated\n" if signum == _signal.SIGTERM else "lightgap: interrupted\n")
        _os._exit(143 if signum == _signal.SIGTERM else 130)    # nothing to clean up yet: no file is open
    for _signum in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(_signum, _stopped_while_starting)

import local_shading  # noqa: E402,F401  (backend first)

from . import metrics  # noqa: E402
from .engine.render import Render, SceneSpec, render  # noqa: E402
from .studies import comparison  # noqa: E402

__all__ = ["Render", "SceneSpec", "comparison", "metrics", "render"]
