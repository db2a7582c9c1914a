"""The camera response (compare.image.display): tone curves in closed form, exposure, the sRGB
encoding, and that only what is shown changes (the EXR data never does)."""

import math

import numpy as np
import pytest

from compare.image import display
from compare.image.io import read_exr, read_image, srgb, write_png
from compare.metrics import flip_after_display
from local_shading.errors import InputError


def test_tone_curves_closed_forms():
    x = np.array([0.0, 0.5, 1.0, 3.0, 100.0])
    assert np.allclose(display.CURVES["clip"](x), [0, 0.5, 1, 1, 1])
    assert np.allclose(display.CURVES["reinhard"](x), x / (1 + x))
    # Narkowicz's ACES fit at 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14)
    assert display.CURVES["aces"](np.array([1.0]))[0] == pytest.approx(2.54 / 3.16)
    # Hable's filmic curve reaches white at half its white point (exposure bias 2)
    assert display.CURVES["filmic"](np.array([display._HABLE_WHITE / 2]))[0] == pytest.approx(1.0)
    ramp = np.linspace(0, 20, 400)
    for name, curve in display.CURVES.items():
        y = curve(ramp)
        assert y[0] == pytest.approx(0.0, abs=1e-9), name
        assert np.all(np.diff(y) >= -1e-12) and y.max() <= 1.0, name


def test_srgb_encoding_and_exposure():
    # IEC 61966-2-1: 1.055 x^(1/2.4) - 0.055 above 0.0031308, 12.92 x below
    img = np.array([[[0.5, 0.001, 1.0]]], dtype=np.float32)
    expected = [1.055 * 0.5 ** (1 / 2.4) - 0.055, 12.92 * 0.001, 1.0]
    assert np.allclose(display.encode(img, display.Display()), expected, atol=1e-6)
    # one stop up is twice the radiance, under every curve
    for curve in display.TONEMAPS:
        assert np.allclose(display.encode(img * 0.5, display.Display(1.0, curve)),
                           display.encode(img, display.Display(0.0, curve)), atol=1e-6)
    # the metrics' fixed display is clip at 0 EV, whatever the process's display is
    previous = display.set_current(display.Display(3.0, "aces"))
    try:
        assert np.allclose(srgb(img), expected, atol=1e-6)
    finally:
        display.set_current(previous)


def test_bad_display_values_are_input_errors():
    for bad in (float("nan"), float("inf"), 1000.0, "bright"):
        with pytest.raises(InputError, match="exposure"):
            display.Display(bad)
    with pytest.raises(InputError, match="unknown tonemap"):
        display.Display(0.0, "gamma")


def test_png_follows_the_process_display(tmp_path):
    img = np.full((4, 4, 3), 2.0, dtype=np.float32)
    keep = img.copy()
    write_png(tmp_path / "clip.png", img)
    previous = display.set_current(display.Display(-2.0, "reinhard"))
    try:
        write_png(tmp_path / "dim.png", img)
    finally:
        display.set_current(previous)
    assert np.array_equal(img, keep)                       # the radiance is not touched
    shown = read_image(tmp_path / "dim.png")               # decoded back to display-linear
    assert np.allclose(shown, 0.5 / 1.5, atol=4e-3)        # 2 · 2^-2 = 0.5 → 0.5 / (1 + 0.5)
    assert np.allclose(read_image(tmp_path / "clip.png"), 1.0)


def test_auto_exposure_shows_a_bright_image():
    bright = np.full((8, 8, 3), 4.0, dtype=np.float32)
    ev = display.auto_exposure(bright)
    assert ev == pytest.approx(math.floor(math.log2(0.9 / 4.0) * 3) / 3)
    assert display.encode(bright, display.Display(ev)).max() < 1.0          # no longer white
    assert display.auto_exposure(np.zeros((4, 4, 3), np.float32)) == 0.0


def test_photographs_and_flip_after_display():
    rng = np.random.default_rng(1)
    hdr = (rng.random((16, 16, 3)) * 4.0).astype(np.float32)
    shots = display.photographs(hdr, exposures=(-2, 0, 2), tonemaps=("clip", "aces"))
    assert [(s["tonemap"], s["exposure"]) for s in shots] == [
        (c, e) for c in ("clip", "aces") for e in (-2.0, 0.0, 2.0)]
    means = [s["image"].mean() for s in shots[:3]]
    assert means[0] < means[1] < means[2]
    # both images above 1 everywhere: clipping shows them identical, a tone curve does not
    bright = hdr + 2.0
    rows = flip_after_display(bright, bright * 0.8)
    assert [r["tonemap"] for r in rows[:-1]] == list(display.TONEMAPS)
    assert rows[-1]["display"] == "HDR-FLIP" and rows[-1]["flip_hdr"] > 0
    by_curve = {r["tonemap"]: r["flip_ldr"] for r in rows[:-1]}
    assert by_curve["clip"] == 0.0 and by_curve["reinhard"] > 0.01
    assert flip_after_display(hdr, hdr)[0]["flip_ldr"] == 0.0


def test_cli_exposure_changes_the_png_not_the_exr(run_cli, tmp_path):
    outs = {}
    for name, extra in (("plain", []), ("shown", ["--exposure", "-3", "--tonemap", "aces"])):
        code, _, err = run_cli("render", "furnace", "--res", "8", "--spp", "1", "--method", "local",
                               "-o", tmp_path / f"{name}.exr", "--cache", tmp_path / "cache", *extra)
        assert code == 0, err
        outs[name] = (read_exr(tmp_path / f"{name}.exr"), read_image(tmp_path / f"{name}.png"))
    assert np.array_equal(outs["plain"][0], outs["shown"][0])
    assert not np.array_equal(outs["plain"][1], outs["shown"][1])
    code, _, err = run_cli("render", "furnace", "--tonemap", "gamma", "-o", tmp_path / "x.exr")
    assert code == 2 and "lightgap: error:" in err


def test_furnace_photographs_and_the_perceived_gap(tmp_path, store):
    """The furnace: clipped at 0 EV local and global are both white (FLIP-LDR 0) though the global
    image holds 4/3 of the light (local: L_e + ρ L_e, path: L_e / (1 − ρ), ρ = 0.5); HDR-FLIP sees it."""
    from compare.studies import parameter_figures
    out = parameter_figures.camera_response(tmp_path, store=store, resolution=16, spp=4, ref_spp=64)
    rows = {r["display"]: r for r in out["rows"]}
    assert rows["clip, +0 EV"]["flip_ldr"] == 0.0
    assert rows["HDR-FLIP"]["flip_hdr"] > 0.05
    assert out["auto_exposure"] < -0.9                      # path's radiance 2 placed below 1
    assert all(r["flip_ldr"] > 0.05 for r in out["rows"][:-1] if r["exposure"] == out["auto_exposure"])
    import re
    assert "FLIP-LDR 0.000" in out["sentence"]
    ratio = float(re.search(r"holds ([0-9.]+)× the light", out["sentence"]).group(1))
    assert abs(ratio - 4.0 / 3.0) < 0.03
    assert (tmp_path / "furnace_photographs.png").is_file()
