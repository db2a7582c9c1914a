"""The ColorChecker names come from a table in the repo (checked here against colour-science), and
importing the scene library and the plugins, or listing and validating the scenes, imports no heavy
library: colour-science, matplotlib and scipy are imported by the code that needs them, when it does."""

import json
import os
import subprocess
import sys

from mitsuba_scenes import colorchecker, spectra

HEAVY = ("colour", "matplotlib", "scipy")


def test_the_table_is_colour_sciences_chart_key_for_key_in_its_order():
    import colour
    keys = list(colour.SDS_COLOURCHECKERS[colorchecker.CHECKER])
    assert list(colorchecker.PATCHES.values()) == keys
    # lightgap's name: the key without its bracketed density, spaces as hyphens, no dots
    assert list(colorchecker.PATCHES) == [k.split(" (")[0].replace(" ", "-").replace(".", "") for k in keys]
    assert spectra.surfaces() == ("apple", *colorchecker.PATCHES)


def test_a_patch_name_gives_colour_sciences_spectrum_of_that_patch():
    import colour
    import numpy as np
    measured = colour.SDS_COLOURCHECKERS[colorchecker.CHECKER]["neutral 6.5 (.44 D)"]
    ours = spectra.reflectance("neutral-65")
    assert np.allclose(ours[[450.0, 550.0, 650.0]], measured[[450.0, 550.0, 650.0]])


def test_importing_listing_and_validating_the_scenes_imports_no_heavy_library():
    code = ("import json, sys\nimport mitsuba_scenes, local_shading\n"
            "for name in mitsuba_scenes.names():\n    mitsuba_scenes.describe(name)\n"
            "mitsuba_scenes.validate('why-red', {'surface': 'neutral-65', 'illuminant': 'A'})\n"
            f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_an_unknown_surface_is_refused_by_name_without_colour():
    code = ("import sys, mitsuba_scenes\nfrom local_shading.errors import InputError\n"
            "try:\n    mitsuba_scenes.validate('why-red', {'surface': 'banana'})\nexcept InputError as e:\n"
            "    print('colour' in sys.modules, 'neutral-65' in str(e))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "True"]
