"""Method ``raster``: OpenGL (Mesa llvmpipe, headless EGL, in a child process) against ray casting.

Without shadow rays, ``local`` evaluates the same lighting model at the same kind of points, so the
two images agree closely but not exactly: the rasterizer draws analytic spheres as 96 × 48 UV
spheres (positions on the chords, silhouettes a fraction of a pixel off) and samples each pixel
on a regular k × k grid where ``local`` samples at random. Stated tolerance: image means within
2 %, and on the pixels away from silhouettes the median per-pixel relative difference under 2 % and
90 % of them within 10 %."""

import numpy as np
import pytest

from compare import metrics
from local_shading.errors import InputError

NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json", "EGL_PLATFORM": "surfaceless"}


@pytest.fixture(scope="module")
def gl(store):
    try:
        store.render("phong-grid", "raster", 1, 0, resolution="16x12")
    except InputError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    return store


def close(raster, local):
    """(|mean ratio − 1|, median and 90th percentile of the per-pixel relative difference) over the
    pixels whose 3 × 3 neighbourhood is all geometry in both images (silhouettes left out)."""
    from compare.lecture.common import erode
    y_r, y_l = metrics.luminance(raster), metrics.luminance(local)
    seen = erode((y_l > 1e-3) & (y_r > 1e-3), 1)
    relative = np.abs(y_r - y_l)[seen] / y_l[seen]
    return abs(y_r.mean() / y_l.mean() - 1), float(np.median(relative)), float(np.percentile(relative, 90))


@pytest.mark.parametrize("scene", ["phong-grid", "cornell-box-point"])
def test_raster_phong_matches_ray_casting_without_shadows(gl, scene):
    raster = gl.render(scene, "raster", 16, 0, resolution=96).image
    local = gl.render(scene, "local:shadows=false", 16, 0, resolution=96).image
    mean, median, p90 = close(raster, local)
    assert mean < 0.02 and median < 0.02 and p90 < 0.10, (mean, median, p90)


def test_raster_gouraud_matches_local_gouraud_on_meshes(gl):
    raster = gl.render("shading-modes", "raster:shading=gouraud", 16, 0, resolution="64x48").image
    local = gl.render("shading-modes", "local:shading=gouraud,shadows=false", 16, 0, resolution="64x48").image
    mean, median, p90 = close(raster, local)
    assert mean < 0.02 and median < 0.02 and p90 < 0.10, (mean, median, p90)


def test_raster_has_no_shadows_and_is_deterministic(gl):
    from compare.engine.render import render
    a = render("cornell-box-point", "raster", 4, 0, resolution=32).image
    b = render("cornell-box-point", "raster", 4, 5, resolution=32).image
    assert np.array_equal(a, b)
    local = gl.render("cornell-box-point", "local", 4, 0, resolution=32).image
    assert a.mean() > local.mean()          # the shadowed pixels are lit


def test_without_opengl_one_clear_error(monkeypatch, gl):
    """no EGL vendor -> InputError naming OpenGL, no traceback"""
    from compare.engine.render import render
    for key, value in NO_EGL.items():
        monkeypatch.setenv(key, value)
    with pytest.raises(InputError, match="raster: no OpenGL context"):
        render("phong-grid", "raster", 1, 0, resolution="16x12")


def test_report_says_so_without_opengl(monkeypatch, tmp_path, gl):
    from compare.lecture import report
    from compare.engine.store import Store
    for key, value in NO_EGL.items():
        monkeypatch.setenv(key, value)
    path = report.write([], tmp_path / "r", quality="draft", sections=["ray-casting"], store=Store(tmp_path / "cache"))
    text = path.read_text()
    assert "Rasterized vs ray traced is not shown: raster: no OpenGL context" in text


def test_bad_shading_option_is_refused():
    from compare.engine.render import render
    with pytest.raises(InputError, match="unknown shading 'flat'"):
        render("phong-grid", "raster:shading=flat", 1, 0, resolution="16x12")


def test_raster_draws_a_scene_with_an_area_light(gl):
    """cornell-box (an area light: drawn with its radiance, lighting nothing) -> an image, the lamp at L_e"""
    image = gl.render("cornell-box", "raster", 1, 0, resolution=32).image
    assert image.max() == pytest.approx(18.387, rel=1e-3)      # the lamp seen directly
