"""Robustness of the radiosity method: bad options and too-large solves, through the CLI in-process."""

import pytest

from compare.cli import main


def run(capsys, *args):
    code = main([str(a) for a in args])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def render(capsys, tmp_path, method):
    out = tmp_path / "x.exr"
    code, err = run(capsys, "render", "cornell-box", "--method", method, "--res", "16", "--spp", "1", "-o", out)
    assert not out.exists()
    return code, err


def test_patch_size_zero(capsys, tmp_path):
    """radiosity:patch_size=0 -> one line naming patch_size and its range, exit 2, no file"""
    assert render(capsys, tmp_path, "radiosity:patch_size=0") == (
        2, ["lightgap: error: method 'radiosity': option 'patch_size' = 0.0 is outside its range [1e-06, 1e+06]"])


def test_rays_below_one(capsys, tmp_path):
    """radiosity:rays=0 -> one line naming rays and its range [1, ...], exit 2"""
    code, err = render(capsys, tmp_path, "radiosity:rays=0")
    assert code == 2 and len(err) == 1 and "option 'rays' = 0 is outside its range [1, " in err[0]


def test_unknown_solver(capsys, tmp_path):
    """radiosity:solver=newton -> one line naming the valid solvers, exit 2"""
    code, err = render(capsys, tmp_path, "radiosity:solver=newton")
    assert code == 2 and err == ["lightgap: error: radiosity: unknown solver 'newton' "
                                 "(valid: jacobi, gauss-seidel, shooting)"]


def test_patch_count_too_large_for_memory(capsys, tmp_path):
    """radiosity:patch_size=1e-4 (billions of patches) -> refused with the count and the GiB it needs, before any allocation."""
    code, err = render(capsys, tmp_path, "radiosity:patch_size=0.0001")
    assert code == 2 and len(err) == 1
    assert "patches × 4 rays per pair needs" in err[0] and "GiB" in err[0] and "more than the" in err[0]


@pytest.mark.parametrize("value", ["nan", "inf", "abc"])
def test_patch_size_not_a_number(capsys, tmp_path, value):
    """radiosity:patch_size=nan|inf|abc -> one line, exit 2"""
    code, err = render(capsys, tmp_path, f"radiosity:patch_size={value}")
    assert code == 2 and len(err) == 1 and "patch_size" in err[0]


def test_negative_iterations(capsys, tmp_path):
    """radiosity:iterations=-3 -> one line naming iterations and its range [0, 10000], exit 2"""
    code, err = render(capsys, tmp_path, "radiosity:iterations=-3")
    assert code == 2 and err == ["lightgap: error: method 'radiosity': option 'iterations' = -3 is outside its range [0, 10000]"]


def test_patches_zero(capsys, tmp_path):
    """radiosity:patches=0 -> one line naming patches and its range [1, ...], exit 2"""
    code, err = render(capsys, tmp_path, "radiosity:patches=0")
    assert code == 2 and len(err) == 1 and "option 'patches' = 0 is outside its range [1, " in err[0]


def test_unknown_display(capsys, tmp_path):
    """radiosity:display=banana -> one line naming the valid displays, exit 2"""
    assert render(capsys, tmp_path, "radiosity:display=banana") == (
        2, ["lightgap: error: radiosity: unknown display 'banana' (valid: gouraud, flat)"])


def test_analytic_rays_not_a_power_of_four(capsys, tmp_path):
    """radiosity:rays=8 -> one line: analytic form factors take 1, 4, 16 or 64 shadow rays per pair"""
    code, err = render(capsys, tmp_path, "radiosity:rays=8")
    assert code == 2 and len(err) == 1 and "must be one of 1, 4, 16, 64" in err[0]


def test_adaptive_ceiling_too_large_for_memory(capsys, tmp_path):
    """radiosity:max_patches=60000000 (a dense F of 1.4e16 bytes) -> refused with the GiB it needs, before any mesh is built"""
    code, err = render(capsys, tmp_path, "radiosity:max_patches=60000000")
    assert code == 2 and len(err) == 1
    assert "60,000,000 patches × 4 rays per pair needs" in err[0] and "more than the" in err[0]


@pytest.mark.parametrize("value", ["banana", "2"])
def test_specular_not_a_boolean(capsys, tmp_path, value):
    """radiosity:specular=banana|2 -> one line 'must be true or false', exit 2"""
    code, err = render(capsys, tmp_path, f"radiosity:specular={value}")
    assert code == 2 and len(err) == 1 and "must be true or false" in err[0]
