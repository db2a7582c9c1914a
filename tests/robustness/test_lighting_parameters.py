"""Bad input to the lecture's other lighting parameters: spectra, media and fog, the display transform.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from compare.image import display
from compare.studies import fog_fit
from local_shading.errors import InputError


def test_unknown_illuminant(run_cli, tmp_path):
    """`render why-red --set illuminant=D93` (not one of colour's lamps) -> one error line listing the lamps, exit 2"""
    code, _, err = run_cli("render", "why-red", "--set", "illuminant=D93", "-o", tmp_path / "x.exr")
    assert code == 2 and "illuminant" in err and "LPS" in err
    assert not (tmp_path / "x.exr").exists()


def test_unknown_surface():
    """`why-red` with surface=mauve -> InputError naming the parameter and the valid surfaces"""
    with pytest.raises(InputError, match="surface.*apple"):
        mitsuba_scenes.build("why-red", surface="mauve")


@pytest.mark.parametrize("args", [["--exposure", "nan"], ["--exposure", "1e9"], ["--exposure", "bright"],
                                  ["--tonemap", "gamma"]])
def test_bad_display_options(run_cli, tmp_path, args):
    """`--exposure nan|1e9|bright` or `--tonemap gamma` -> one error line before any render, exit 2, no file"""
    code, out, err = run_cli("render", "furnace", "--res", "4", "--spp", "1", "-o", tmp_path / "x.exr", *args)
    assert code == 2 and "lightgap: error:" in err and "Traceback" not in err
    assert not (tmp_path / "x.exr").exists()


def test_display_of_nan_radiance_is_refused(tmp_path):
    """a PNG of an image holding NaN -> InputError (as every image boundary), no file written"""
    from compare.image.io import write_png
    image = np.zeros((4, 4, 3), np.float32)
    image[1, 1, 0] = np.nan
    with pytest.raises(InputError):
        write_png(tmp_path / "x.png", image)
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("options, message", [({"fog": "smoke"}, "unknown fog"),
                                              ({"fog": "linear", "fog_end": -1}, "fog_end"),
                                              ({"fog": "exp", "fog_colour": "1,2"}, "fog_colour")])
def test_bad_fog_options(options, message):
    """local with fog=smoke, fog_end <= 0 or a two-value fog_colour -> one error naming the option"""
    with pytest.raises(Exception, match=message):
        mi.load_dict({"type": "local", **options})


def test_fog_fit_without_a_medium():
    """fitting a fog colour where the fog term is zero everywhere (no medium) -> InputError saying why"""
    image = np.full((4, 4, 3), 0.3, np.float32)
    with pytest.raises(InputError, match="no|zero"):
        fog_fit.fit_fog_colour(image, image, image)


def test_unknown_variant_switch():
    """use_variant('llvm_ad_rgbx') -> InputError listing Mitsuba's variants; the current variant is kept"""
    from local_shading import plugins
    before = mi.variant()
    with pytest.raises(InputError, match="llvm_ad_spectral"):
        plugins.use_variant("llvm_ad_rgbx")
    assert mi.variant() == before


@pytest.mark.parametrize("value", ["banana", "2", ""])
def test_bad_area_lights(value):
    """local with area_lights=banana (not a boolean word) -> one error line naming area_lights (InputError as a method option)"""
    with pytest.raises(Exception, match="area_lights must be true or false"):
        mi.load_dict({"type": "local", "area_lights": value})
    from compare.engine import methods
    with pytest.raises(InputError, match="area_lights"):
        methods.parse(f"local:area_lights={value or 'x'}")
