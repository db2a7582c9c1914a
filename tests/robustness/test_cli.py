"""The lightgap command under bad input and faults: one line, exit 2, nothing half-written, nothing lost."""

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compare.cli import main
from compare.engine import store as store_mod
from compare.engine.render import SceneSpec, render
from compare.image import io as images

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--res", "8", "--spp", "1"]
# local_shading.atomic's temporary names: ".NAME." + mkstemp's random part + the suffix
MITSUBA_LOG = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d (WARN|INFO|DEBUG) ")   # Mitsuba's own log
TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}(\.\w+)?$")


def one_error(capsys, *fragments):
    """The single stderr line of a refused command, checked to hold every fragment."""
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip() and not MITSUBA_LOG.match(line)]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error: "), lines
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def files_in(folder: Path) -> list:
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


def black_and_lit(size=16):
    black = np.zeros((size, size, 3), np.float32)
    lit = np.full((size, size, 3), 0.25, np.float32)
    return black, lit


# -- refused up front: method x scene --------------------------------------------------------------

def test_ptracer_on_an_orthographic_scene_renders_nothing(tmp_path, capsys):
    """`render lit-plane --method ptracer` -> one line: ptracer cannot use the orthographic camera; no file written."""
    assert main(["render", "lit-plane", "--method", "ptracer", *TINY, "-o", str(tmp_path / "p.exr")]) == 2
    one_error(capsys, "ptracer cannot render scene 'lit-plane'", "orthographic camera")
    assert files_in(tmp_path) == []


def test_default_converge_on_a_shipped_scene_skips_what_it_cannot_render(tmp_path, capsys):
    """`converge lit-plane` with the default methods -> exit 0; ptracer skipped with a note, path and local measured."""
    assert main(["converge", "lit-plane", "--res", "8", "--spps", "1,2", "--seeds", "1", "--ref-spp", "4",
                 "--out", str(tmp_path), "--json"]) == 0
    captured = capsys.readouterr()
    assert [r["method"] for r in json.loads(captured.out)] == ["path", "local"]
    assert "skipped: ptracer cannot render" in captured.err and (tmp_path / "convergence.png").is_file()


def test_converge_with_ptracer_named_on_an_orthographic_scene(tmp_path, capsys):
    """`converge lit-plane --methods ptracer` -> refused before the reference is rendered."""
    assert main(["converge", "lit-plane", "--methods", "ptracer", "--out", str(tmp_path)]) == 2
    one_error(capsys, "orthographic camera")
    assert "reference" not in capsys.readouterr().err


def test_classic_phong_under_a_global_method(tmp_path, capsys):
    """`compare SCENE --set material=phong-classic` -> one line: albedo π·k_d diverges, use the normalized default."""
    assert main(["compare", "lit-plane", "--set", "material=phong-classic", *TINY, "--out", str(tmp_path)]) == 2
    one_error(capsys, "classic Phong", "π·k_d", "material=phong")
    assert files_in(tmp_path) == []


def test_classic_phong_refusal_survives_a_cached_render(tmp_path, capsys):
    """a cache entry for path on classic Phong (planted) -> `render` still refuses; the message never vanishes."""
    spec = SceneSpec.of("lit-plane", material="phong-classic", resolution=8)
    planted = render(SceneSpec.of("lit-plane", resolution=8), "path", 1, 0)
    cache = tmp_path / "cache"
    store = store_mod.Store(cache)
    store.put(store_mod.render_key(spec, "path", 1, 0), planted)
    assert main(["render", "lit-plane", "--set", "material=phong-classic", "--method", "path", *TINY,
                 "--cache", str(cache), "-o", str(tmp_path / "x.exr")]) == 2
    one_error(capsys, "classic Phong")
    assert not (tmp_path / "x.exr").exists()


def test_local_aovs_render(tmp_path, capsys):
    """`compare --methods local:aovs=diffuse,specular,path` -> exit 0, the AOV method compared beside path."""
    assert main(["compare", "cornell-box-point", "--methods", "local:aovs=diffuse,specular,path", *TINY,
                 "--ref-spp", "2", "--metrics", "mse", "--out", str(tmp_path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["method"] for r in rows] == ["local:aovs=diffuse,specular", "path"]


def test_render_writes_the_aovs_into_the_exr(tmp_path, capsys):
    """`render --method local:aovs=diffuse,specular -o x.exr` -> one EXR with R, G, B and the diffuse.* and specular.* channels."""
    output = tmp_path / "x.exr"
    assert main(["render", "cornell-box-point", "--method", "local:aovs=diffuse,specular", *TINY, "-o",
                 str(output)]) == 0
    image, aovs, _ = images.read_render_exr(output)
    assert set(aovs) == {f"{name}.{c}" for name in ("diffuse", "specular") for c in "RGB"}
    # the light splits into its diffuse and specular parts, and nothing else (the scene has no emitter in view)
    total = sum(np.stack([aovs[f"{n}.{c}"] for c in "RGB"], axis=2) for n in ("diffuse", "specular"))
    assert np.allclose(total, image, rtol=1e-4, atol=1e-6)


# -- output paths, checked before any work ---------------------------------------------------------

def test_compare_has_its_own_default_folder(tmp_path, monkeypatch, capsys):
    """`compare lit-plane` without --out -> writes reports/compare/lit-plane/, never the report's reports/lit-plane/."""
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "lit-plane", *TINY, "--ref-spp", "2", "--metrics", "mse", "-q"]) == 0
    assert (tmp_path / "reports" / "compare" / "lit-plane" / "metrics.json").is_file()
    assert not (tmp_path / "reports" / "lit-plane").exists()


def test_a_folder_given_as_the_render_output(tmp_path, capsys):
    """`render -o dir.exr` where dir.exr is a folder -> exit 2 before rendering; the folder left as it was."""
    folder = tmp_path / "dir.exr"
    folder.mkdir()
    assert main(["render", "lit-plane", *TINY, "-o", str(folder)]) == 2
    one_error(capsys, "is a folder")
    assert list(folder.iterdir()) == []


def test_render_output_must_be_exr(tmp_path, capsys):
    """`render -o out.png` -> exit 2: -o must name a .exr file."""
    assert main(["render", "lit-plane", *TINY, "-o", str(tmp_path / "out.png")]) == 2
    one_error(capsys, "must name a .exr file")


def test_a_name_too_long_once_the_temporary_suffix_is_added(tmp_path, capsys):
    """`-o` with a 250-character name (fine alone, too long as '.NAME.xxxxxxxx.exr') -> exit 2 before rendering."""
    name = "n" * 246 + ".exr"
    assert main(["render", "lit-plane", *TINY, "-o", str(tmp_path / name)]) == 2
    one_error(capsys, "cannot write", "File name too long")
    assert files_in(tmp_path) == []


def test_output_folder_below_a_file(tmp_path, capsys):
    """`converge --out FILE/sub` -> exit 2 'cannot write to output folder', before the reference is rendered."""
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    assert main(["converge", "lit-plane", "--out", str(blocker / "sub")]) == 2
    one_error(capsys, "cannot write to output folder")


def test_diff_map_onto_a_folder_writes_nothing(tmp_path, capsys):
    """`diff --map dir.png` where dir.png is a folder -> exit 2, and not one of the 8 map files written."""
    black, lit = black_and_lit()
    images.write_exr(tmp_path / "r.exr", lit)
    images.write_exr(tmp_path / "t.exr", lit * 0.5)
    (tmp_path / "dir.png").mkdir()
    before = files_in(tmp_path)
    assert main(["diff", str(tmp_path / "r.exr"), str(tmp_path / "t.exr"), "--map", str(tmp_path / "dir.png")]) == 2
    one_error(capsys, "is a folder")
    assert files_in(tmp_path) == before


def test_diff_map_must_be_png(tmp_path, capsys):
    """`diff --map err.txt` -> exit 2 'must name a .png file', no err.*.png written."""
    _, lit = black_and_lit()
    images.write_exr(tmp_path / "r.exr", lit)
    assert main(["diff", str(tmp_path / "r.exr"), str(tmp_path / "r.exr"), "--map", str(tmp_path / "err.txt")]) == 2
    one_error(capsys, "must name a .png file")
    assert files_in(tmp_path) == [Path("r.exr")]


def test_diff_map_names_each_file(tmp_path, capsys):
    """`diff --map err.png` -> the signed map is err.png and the others are err.KIND.png/.exr beside it."""
    _, lit = black_and_lit()
    images.write_exr(tmp_path / "r.exr", lit)
    images.write_exr(tmp_path / "t.exr", lit * 0.5)
    assert main(["diff", str(tmp_path / "r.exr"), str(tmp_path / "t.exr"), "--map", str(tmp_path / "err.png")]) == 0
    names = {p.name for p in tmp_path.iterdir()} - {"r.exr", "t.exr"}
    assert names == {"err.png", "err.signed.exr"} | {f"err.{k}.{e}" for k in ("abs", "rel", "flip")
                                                      for e in ("png", "exr")}


# -- every bad number is exit 2 --------------------------------------------------------------------

@pytest.mark.parametrize("args, fragments", [
    (["compare", "lit-plane", "--spp", "²"], ["spp must be a positive whole number", "'²'"]),
    (["render", "lit-plane", "--spp", "²", "-o", "x.exr"], ["spp must be a positive whole number"]),
    (["converge", "lit-plane", "--metric", "all"], ["one metric", "'all'"]),
    (["converge", "lit-plane", "--metric", "mse,flip"], ["one metric"]),
    (["converge", "lit-plane", "--methods", ""], ["no method named"]),
    (["converge", "lit-plane", "--methods", ",,"], ["no method named"]),
    (["converge", "lit-plane", "--spps", "0,1"], ["spp must lie in 1..", "got 0"]),
    (["converge", "lit-plane", "--spps", "4"], ["at least two spp values"]),
    (["converge", "lit-plane", "--seeds", "0"], ["seeds must be at least 1"]),
    (["converge", "lit-plane", "--seeds", "x"], ["seeds must be a whole number"]),
    (["compare", "lit-plane", "--ref-spp", "5"], ["must be even", "use 4 or 6"]),
    (["converge", "lit-plane", "--ref-spp", "1"], ["must be even"]),
    (["compare", "lit-plane", "--res", "16", "--set", "resolution=abc"], ["given twice"]),
    (["compare", "lit-plane", "--set", "resolution=abc"], ["expected N or WxH"]),
    (["compare", "lit-plane", "--epsilon", "inf"], ["--epsilon must be finite"]),
    (["compare", "lit-plane", "--epsilon", "nan"], ["--epsilon must be finite"]),
    (["diff", "a.exr", "b.exr", "--epsilon", "0"], ["--epsilon must be positive"]),
    (["diff", "a.exr", "b.exr", "--epsilon", "-1"], ["--epsilon must be positive"]),
    (["report", "--scenes", ",,", "--out", "/proc/lightgap-never"], ["--scenes names no scene"]),
    (["compare", "lit-plane", "--methods", "local:light_samples=1000000000"], ["outside its range [1, 256]"]),
    (["sweep", "examples/sweep-exponents.json", "--workers", "²"], ["--workers must be a positive whole number"]),
])
def test_bad_numbers_and_lists_are_one_line(args, fragments, capsys, tmp_path, monkeypatch):
    """--spp ², --metric all, --methods '', --spps 0,1, --ref-spp 5, --set resolution=abc with --res, --epsilon inf, --scenes ,, -> exit 2, one line."""
    monkeypatch.chdir(ROOT)
    assert main([*args, *(["--out", str(tmp_path / "out")] if args[0] in ("compare", "converge") else [])]) == 2
    one_error(capsys, *fragments)
    assert not (tmp_path / "out").exists() or files_in(tmp_path / "out") == []


def test_report_with_no_scene_writes_nothing(tmp_path, capsys):
    """`report --scenes ,, --out DIR` -> exit 2 and DIR is not created (no empty report)."""
    assert main(["report", "--scenes", ",,", "--out", str(tmp_path / "r")]) == 2
    assert not (tmp_path / "r").exists()


# -- a user's XML ----------------------------------------------------------------------------------

XML = """<scene version="3.0.0">
  <default name="radius" value="1"/>
  <default name="exponent" value="10"/>
  <sensor type="perspective">
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
  </sensor>
  <shape type="sphere"><float name="radius" value="$radius"/>
    <bsdf type="phong"><float name="exponent" value="$exponent"/></bsdf></shape>
  <emitter type="point"><point name="position" x="2" y="2" z="3"/><rgb name="intensity" value="10"/></emitter>
</scene>
"""


@pytest.fixture
def user_xml(tmp_path):
    path = tmp_path / "mine.xml"
    path.write_text(XML)
    return path


def test_a_plugin_error_in_a_users_xml_shows_the_plugins_message(user_xml, tmp_path, capsys):
    """a phong exponent of -1 in a user's XML -> 'FILE:LINE: phong ...: exponent must be a positive number', no traceback."""
    assert main(["render", str(user_xml), "--set", "exponent=-1", "-o", str(tmp_path / "x.exr")]) == 2
    line = one_error(capsys, f"{user_xml}:9:", "exponent must be a positive number, got -1")
    assert "Traceback" not in line and "File " not in line


def test_a_nan_radius_in_a_users_xml_is_named_not_a_flip_failure(user_xml, tmp_path, capsys):
    """`--set radius=nan` on a user's XML -> one line naming the NaN parameter, before rendering; not 'FLIP: the reference is black'."""
    assert main(["compare", str(user_xml), "--set", "radius=nan", "--spp", "1", "--ref-spp", "2",
                 "--metrics", "mse,flip", "--out", str(tmp_path / "out")]) == 2
    line = one_error(capsys, "NaN or infinite")
    assert "FLIP" not in line and files_in(tmp_path / "out") == []


@pytest.mark.parametrize("written", ['<float name="radius" value="nan"/>', '<float name="radius" value="1e999"/>',
                                     'INCLUDED'])
def test_a_nan_written_in_a_users_xml_is_refused_before_rendering(user_xml, tmp_path, capsys, written):
    """a NaN or infinite number written in a user's XML (or in a file it includes) -> one line naming it, exit 2, nothing written."""
    text = XML.replace('<float name="radius" value="$radius"/>', written)
    if written == "INCLUDED":
        (tmp_path / "light.xml").write_text('<scene version="3.0.0"><emitter type="point">'
                                            '<point name="position" x="nan" y="2" z="3"/></emitter></scene>')
        text = text.replace("</scene>", '<include filename="light.xml"/></scene>')
    user_xml.write_text(text)
    assert main(["render", str(user_xml), "--method", "local", "-o", str(tmp_path / "x.exr")]) == 2
    line = one_error(capsys, "NaN or infinite")
    assert ("light.xml" in line) == (written == "INCLUDED") and not (tmp_path / "x.exr").exists()


def test_a_zero_size_film_is_refused_before_rendering(tmp_path, capsys):
    """a user's XML with a 0x0 film -> exit 2 in one line, before any render."""
    path = tmp_path / "zero.xml"
    path.write_text(XML.replace('value="8"', 'value="0"'))
    assert main(["render", str(path), "--method", "local", "-o", str(tmp_path / "x.exr")]) == 2
    one_error(capsys, "zero", "0x0")          # the scene and the film's size
    assert not (tmp_path / "x.exr").exists()


# -- a black reference -----------------------------------------------------------------------------

def test_diff_against_a_black_reference_reports_the_other_metrics(tmp_path, capsys):
    """`diff black.exr lit.exr --metrics mse,flip,missing_energy` -> exit 0; mse reported, FLIP undefined with the reason."""
    black, lit = black_and_lit()
    images.write_exr(tmp_path / "black.exr", black)
    images.write_exr(tmp_path / "lit.exr", lit)
    assert main(["diff", str(tmp_path / "black.exr"), str(tmp_path / "lit.exr"), "--metrics",
                 "mse,flip,missing_energy", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["mse"] == pytest.approx(0.0625)
    assert result["flip"] == "nan" and "black" in result["undefined"]["flip"]
    assert "black" in result["undefined"]["missing_energy"]


def test_comparison_with_a_black_reference(tmp_path, capsys):
    """`compare lit-plane --set intensity=0` (every image black) -> exit 0, FLIP undefined with the reason, a note."""
    assert main(["compare", "lit-plane", "--set", "intensity=0", *TINY, "--ref-spp", "2", "--metrics",
                 "mse,flip", "--out", str(tmp_path), "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    for row in result["rows"]:
        assert row["mse"] == 0 and row["flip"] == "nan" and "reference is black" in row["undefined"]["flip"]
    assert any("reference is black" in note for note in result["notes"])
    assert result["ambient_fit"]["ambient"] == 0                # nothing to add to a black image


# -- faults ----------------------------------------------------------------------------------------

def test_sigterm_cleans_up_like_ctrl_c(tmp_path):
    """SIGTERM (kill, timeout, docker stop) during a compare -> 'lightgap: terminated', exit 143, no temporary files."""
    out, cache = tmp_path / "out", tmp_path / "cache"
    env = {**os.environ, "LIGHTGAP_CACHE_DIR": str(cache)}
    proc = subprocess.Popen([sys.executable, "-m", "compare", "compare", "cornell-box", "--res", "48",
                             "--spp", "64", "--ref-spp", "4096", "--out", str(out)],
                            cwd=ROOT, env=env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    lines = []
    while not lines or not lines[-1].startswith("reference:"):     # wait until the work has started
        line = proc.stderr.readline()
        assert line, lines
        lines.append(line)
    proc.send_signal(signal.SIGTERM)
    _, rest = proc.communicate(timeout=300)
    lines += rest.splitlines()
    assert proc.returncode == 128 + signal.SIGTERM, lines
    assert lines[-1].strip() == "lightgap: terminated", lines
    leftovers = [p for folder in (out, cache) if folder.exists() for p in folder.rglob("*")
                 if TEMPORARY.match(p.name)]
    assert leftovers == []
