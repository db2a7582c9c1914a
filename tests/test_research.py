"""The research report (issue 18): two users' XML scenes, one named scene and one that fails to
load, three methods, at 24x24 — built once for the module, then checked number by number
against `compare`, the LaTeX table against the CSV, the insets against the full images."""

import contextlib
import csv
import io
import json
import math
import re
import shlex

import matplotlib.image
import numpy as np
import pytest

from compare import comparison, metrics
from compare.cli import main
from compare.engine.store import Store
from compare.research import insets

SCENE_XML = """<scene version="3.0.0">
  <default name="albedo" value="0.6"/>
  <sensor type="perspective">
    <float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/></film>
  </sensor>
  <shape type="{shape}">{size}<bsdf type="diffuse"><rgb name="reflectance" value="$albedo"/></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="5"/><translate z="-1.5"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
  <emitter type="point"><point name="position" x="2" y="2" z="3"/><rgb name="intensity" value="20"/></emitter>
</scene>
"""
METHODS = "local,whitted,path"
INSET = (3, 5, 8, 6)
SPP, REF_SPP = 4, 16


def run_main(argv):
    """``lightgap ARGV`` in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("research")
    sphere, cube = folder / "sphere.xml", folder / "cube.xml"
    sphere.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>'))
    cube.write_text(SCENE_XML.format(shape="cube", size='<transform name="to_world"><rotate y="1" angle="30"/>'
                                                        '<scale value="0.8"/></transform>'))
    broken = folder / "broken.xml"
    broken.write_text("<scene version='3.0.0'><shape type='sphere'>")     # malformed: never closed
    scenes = f"{sphere},{cube},cornell-box,{broken}"
    out, cache = folder / "out", folder / "cache"
    code, stdout, stderr = run_main(["research", "--scenes", scenes, "--methods", METHODS, "--res", "24",
                                     "--spp", str(SPP), "--ref-spp", str(REF_SPP), "--set", "albedo=0.7",
                                     "--inset", ",".join(map(str, INSET)), "--out", str(out),
                                     "--cache", str(cache)])
    return {"code": code, "stdout": stdout, "stderr": stderr, "out": out, "cache": cache,
            "entries": {"sphere": str(sphere), "cube": str(cube), "cornell-box": "cornell-box"},
            "rows": read_csv(out / "tables.csv")}


def test_a_scene_that_fails_to_load_is_reported_and_the_others_are_built(built):
    assert built["code"] == 1
    summary = [line for line in built["stderr"].splitlines() if line.startswith("lightgap: research:")]
    assert len(summary) == 1 and "built 3 scene(s); 1 failure(s): broken:" in summary[0]
    page = (built["out"] / "index.html").read_text()
    assert "Not built" in page and "broken" in page and "broken.xml" in page
    assert {r["scene"] for r in built["rows"]} == {"sphere", "cube", "cornell-box"}
    assert built["stdout"].strip().endswith("index.html")


def test_every_number_of_the_table_is_compares(built):
    """Each csv row equals what comparison.run (lightgap compare's engine) gives for that scene and method."""
    rows = {(r["scene"], r["method"], r["metric"]): r for r in built["rows"]}
    assert len(rows) == 3 * 3 * len(metrics.DEFAULT_METRICS)
    store = Store(built["cache"])
    for scene, entry in built["entries"].items():
        params = {"resolution": "24"} if scene == "cornell-box" else {"albedo": "0.7"}
        result = comparison.run(entry, methods=METHODS, spp=SPP, ref_spp=REF_SPP, seed=0, store=store,
                                fit_ambient=False, metrics=metrics.DEFAULT_METRICS, **params)
        for row in result.rows:
            for metric, value in row.values.items():
                mine = rows[(scene, row.method, metric)]
                assert float(mine["value"]) == pytest.approx(value, rel=0, abs=0, nan_ok=True), (scene, row.method, metric)
                assert float(mine["plus_minus"]) == pytest.approx(row.uncertainty.get(metric, math.nan), rel=0,
                                                                  abs=0, nan_ok=True)
                assert int(mine["spp"]) == row.spp == SPP and float(mine["seconds"]) == row.seconds


def _latex_rows(tex):
    body = tex.split("\\midrule")[1].split("\\bottomrule")[0]
    return [[c.strip() for c in line.rstrip("\\ ").split(" & ")] for line in body.strip().splitlines()]


def _csv_best(built, column):
    """The method whose mean over the csv's scenes is best in ``column`` (lowest; highest for a
    higher-is-better metric; missing energy: closest to 0), and every method's mean."""
    means = {}
    for method in METHODS.split(","):
        key = "seconds" if column == "seconds" else "value"
        own = {r["scene"]: float(r[key]) for r in built["rows"]
               if r["method"] == method and (column == "seconds" or r["metric"] == column)}
        means[method] = sum(own.values()) / len(own)
    if column == "missing_energy":
        return min(means, key=lambda m: abs(means[m])), means
    if column != "seconds" and metrics.METRICS[column].better == "higher":
        return max(means, key=means.get), means
    return min(means, key=means.get), means


def test_table_tex_is_balanced_one_row_per_method_and_bolds_the_best_mean(built):
    tex = (built["out"] / "table.tex").read_text()
    for env in ("table", "tabular"):
        assert tex.count(f"\\begin{{{env}}}") == tex.count(f"\\end{{{env}}}") == 1
    assert tex.count("{") == tex.count("}")
    assert tex.index("\\toprule") < tex.index("\\midrule") < tex.index("\\bottomrule")
    lines = _latex_rows(tex)
    assert [line[0] for line in lines] == METHODS.split(",")
    header = tex.split("\\toprule")[1].split("\\midrule")[0]
    columns = [c.split(" $")[0].replace("\\_", "_").strip() for c in header.strip().rstrip("\\ ").split(" & ")][1:]
    assert columns == list(metrics.DEFAULT_METRICS) + ["seconds"]
    for j, column in enumerate(columns, start=1):
        best, means = _csv_best(built, column)
        bolded = [line[0] for line in lines if line[j].startswith("\\textbf{")]
        assert best in bolded, (column, means, bolded)
        assert float(re.sub(r"\\textbf\{(.*)\}", r"\1", lines[METHODS.split(",").index(best)][j])) == \
            pytest.approx(means[best], rel=1e-3)


def test_insets_are_the_requested_pixels_magnified(built):
    x, y, w, h = INSET
    folder = built["out"] / "scenes" / "sphere"
    for stem in ("reference", "local", "path"):
        full = matplotlib.image.imread(folder / f"{stem}.png")
        inset = matplotlib.image.imread(folder / f"{stem}.inset.png")
        k = inset.shape[0] // h
        assert k == insets.factor(INSET) > 1 and inset.shape[:2] == (h * k, w * k)
        assert np.array_equal(inset[::k, ::k], full[y:y + h, x:x + w])
        assert np.array_equal(inset, insets.magnify(full[y:y + h, x:x + w], k))     # every pixel a k x k block
    page = (built["out"] / "index.html").read_text()
    assert f"{w}×{h} pixels at ({x}, {y}), given (--inset)" in page


def test_the_grid_is_the_scenes_own_pngs_never_resampled(built):
    """grid.png holds the mosaic of the scene's PNGs (full images, insets, |error| maps) with every
    pixel a k x k block of the same 8-bit level, equal everywhere but under the inset rectangles."""
    from compare.research import figures
    folder = built["out"] / "scenes" / "sphere"

    def read(stem):
        return matplotlib.image.imread(folder / f"{stem}.png")[..., :3]
    stems = ["reference"] + METHODS.split(",")
    panels = [(stem, read(stem), None if stem == "reference" else read(f"{stem}.error")) for stem in stems]
    picture, columns = figures.mosaic(panels, INSET)
    k = math.ceil(figures.MIN_GRID_PX / picture.shape[1])
    assert k > 1                                     # 24 px renders: magnified, so blocks are checked
    expected = np.round(insets.magnify(picture, k) * 255)
    top, left = figures.MARGIN_PX["top"], figures.MARGIN_PX["left"]
    grid = matplotlib.image.imread(folder / "grid.png")[..., :3]
    shown = np.round(grid[top:top + expected.shape[0], left:left + expected.shape[1]] * 255)
    away = np.ones(expected.shape[:2], dtype=bool)   # 2 px off every rectangle's edge
    x, y, w, h = INSET
    for _, x0 in columns:
        x1, y1, x2, y2 = (x0 + x) * k, y * k, (x0 + x + w) * k, (y + h) * k
        for edge in ((slice(y1 - 3, y1 + 3), slice(x1 - 3, x2 + 3)), (slice(y2 - 3, y2 + 3), slice(x1 - 3, x2 + 3)),
                     (slice(y1 - 3, y2 + 3), slice(x1 - 3, x1 + 3)), (slice(y1 - 3, y2 + 3), slice(x2 - 3, x2 + 3))):
            away[edge] = False
    assert away.mean() > 0.9 and np.array_equal(shown[away], expected[away])
    assert not np.array_equal(shown[~away], expected[~away])     # the rectangles are drawn


def test_the_flip_maps_on_the_page_are_the_maps_the_table_averages(built):
    """Each method's FLIP map (.flip.exr, shown as .flip.png) is FLIP of the page's own EXRs, its
    mean is the table's flip and its PNG is that map in magma on [0, 1]; the reference has none."""
    from compare.image.io import read_exr
    page = (built["out"] / "index.html").read_text()
    values = {(r["scene"], r["method"], r["metric"]): float(r["value"]) for r in built["rows"]}
    for scene in ("sphere", "cube", "cornell-box"):
        folder = built["out"] / "scenes" / scene
        reference = read_exr(folder / "reference.exr")
        assert not (folder / "reference.flip.png").exists()
        for method in METHODS.split(","):
            shown = read_exr(folder / f"{method}.flip.exr")[:, :, 0]
            assert np.array_equal(shown, metrics.flip_map(reference, read_exr(folder / f"{method}.exr")))
            assert float(np.mean(shown, dtype=np.float64)) == pytest.approx(values[(scene, method, "flip")], rel=1e-9)
            png = np.round(matplotlib.image.imread(folder / f"{method}.flip.png")[..., :3] * 255)
            assert np.array_equal(png, np.round(matplotlib.colormaps["magma"](np.clip(shown, 0, 1))[..., :3] * 255))
            assert f'src="scenes/{scene}/{method}.flip.png"' in page


def test_figures_tables_and_provenance_are_written(built):
    out = built["out"]
    for scene in ("sphere", "cube", "cornell-box"):
        grid = out / "scenes" / scene / "grid.pdf"
        assert grid.read_bytes().startswith(b"%PDF") and (out / "scenes" / scene / "grid.png").stat().st_size > 0
    data = json.loads((out / "tables.json").read_text())
    assert data["columns"] == ["scene", "method", "metric", "value", "plus_minus", "spp", "seconds", "note"]
    assert len(data["rows"]) == len(built["rows"]) and data["failures"][0]["scene"] == "broken"
    prov = json.loads((out / "provenance.json").read_text())
    sphere = next(s for s in prov["scenes"] if s["scene"] == "sphere")
    import hashlib
    assert sphere["files"][0]["sha256"] == hashlib.sha256(open(built["entries"]["sphere"], "rb").read()).hexdigest()
    assert sphere["params"] == {"albedo": "0.7"}
    assert "albedo" not in next(s for s in prov["scenes"] if s["scene"] == "cornell-box")["params"]
    assert prov["command"] in (out / "index.html").read_text().replace("&#39;", "'").replace("&amp;", "&")


def test_the_summary_is_the_mean_and_worst_over_scenes(built):
    summary = {(r["method"], r["metric"]): r for r in json.loads((built["out"] / "tables.json").read_text())["summary"]}
    for method in METHODS.split(","):
        mse = {r["scene"]: float(r["value"]) for r in built["rows"] if r["method"] == method and r["metric"] == "mse"}
        ssim = {r["scene"]: float(r["value"]) for r in built["rows"] if r["method"] == method and r["metric"] == "ssim"}
        assert summary[(method, "mse")]["mean"] == pytest.approx(sum(mse.values()) / 3, rel=1e-12)
        assert summary[(method, "mse")]["worst_scene"] == max(mse, key=mse.get)        # lower is better
        assert summary[(method, "ssim")]["worst"] == min(ssim.values())                  # higher is better
    page = (built["out"] / "index.html").read_text()
    assert "Summary across 3 scene(s): mean and worst" in page


def _summary_cells(page):
    """The page's summary table: [(method, [(text, bold?) per cell])], from its HTML."""
    from html.parser import HTMLParser

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.rows, self.inside, self.cell = [], False, None

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            if tag == "section":
                self.inside = attrs.get("id") == "summary"
            elif self.inside and tag == "tr":
                self.rows.append([])
            elif self.inside and tag == "td":
                self.cell = ["", "best" in (attrs.get("class") or "").split()]

        def handle_data(self, data):
            if self.cell is not None:
                self.cell[0] += data

        def handle_endtag(self, tag):
            if tag == "td" and self.cell is not None:
                self.rows[-1].append((self.cell[0].split()[0] if self.cell[0].split() else "", self.cell[1]))
                self.cell = None
            elif tag == "section":
                self.inside = False
    parser = Cells()
    parser.feed(page)
    return [(row[0][0], row[1:]) for row in parser.rows if row]


def test_the_summary_on_the_page_bolds_the_csvs_best_mean_per_column(built):
    """In the page's summary, each column's one bold mean is the method whose mean over the csv's
    scenes is best (lowest; highest for a higher-is-better metric; missing energy: closest to 0)."""
    rows = _summary_cells((built["out"] / "index.html").read_text())
    assert [method for method, _ in rows] == METHODS.split(",")
    for j, column in enumerate(list(metrics.DEFAULT_METRICS) + ["seconds"]):
        best, means = _csv_best(built, column)
        bold = [method for method, cells in rows if cells[2 * j][1]]
        assert bold == [best], (column, means, bold)
        assert not any(cells[2 * j + 1][1] for _, cells in rows)            # "worst" cells are never bold
        shown = float(dict(rows)[best][2 * j][0])
        assert shown == pytest.approx(means[best], rel=1e-3)


def test_the_printed_command_makes_the_same_table(built):
    """The provenance's one command, re-run as printed (its --cache included: the same renders), writes the same tables.csv."""
    command = json.loads((built["out"] / "provenance.json").read_text())["command"]
    assert command.startswith("lightgap research --scenes ") and f"--cache {built['cache']}" in command
    before = (built["out"] / "tables.csv").read_text()
    code, _, _ = run_main(shlex.split(command)[1:] + ["-q"])
    assert code == 1 and (built["out"] / "tables.csv").read_text() == before


def test_the_automatic_inset_is_where_the_error_is_largest():
    error = np.zeros((20, 30))
    error[12:16, 3:7] = 1.0
    error[0, 0] = 3.0
    assert insets.worst_window(error, 4) == (3, 12, 4, 4)
    assert insets.worst_window(error, 1) == (0, 0, 1, 1)


def test_the_page_in_a_browser_loads_every_image_and_wipes(built):
    """Headless Chromium (skipped without it, see tests/chromium.py): no console error, no broken
    image, and choosing another B image in a scene's wipe shows it."""
    from chromium import severe, started_or_skip
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select
    driver = started_or_skip()
    try:
        driver.get((built["out"] / "index.html").as_uri())
        broken = driver.execute_script("return [...document.images].filter(i => i.id !== 'zoom-img' && (!i.complete || i.naturalWidth === 0))"
                                       ".map(i => i.getAttribute('src'))")
        assert broken == [] and severe(driver) == []
        cmp = driver.find_elements(By.CSS_SELECTOR, ".cmp")[0]
        Select(cmp.find_element(By.CSS_SELECTOR, ".sel-b")).select_by_index(2)
        assert cmp.find_element(By.CSS_SELECTOR, ".cmp-b").get_attribute("src").endswith("scenes/sphere/whitted.png")
    finally:
        driver.quit()


def test_the_memo_keeps_only_what_a_run_used_and_ignores_a_torn_file(tmp_path):
    from compare.research import memo
    (tmp_path / memo.NAME).write_text('{"format": 1, "entries": {"old": 1, "kept": 2}}')
    m = memo.Memo(tmp_path)
    assert m.get("kept") == 2 and m.get(None) is None and m.get("missing") is None
    m.put("new", {"x": float("nan")})
    m.save()
    assert memo.Memo(tmp_path).entries == {"kept": 2, "new": {"x": "nan"}}
    (tmp_path / memo.NAME).write_text('{"format": 1, "entr')
    assert memo.Memo(tmp_path).entries == {}


def test_a_method_that_rendered_fewer_scenes_is_not_bolded_against_means_over_all():
    """bdpt refused on 2 of 3 scenes with the lowest mse on the one it rendered -> its mean is over
    that 1 scene, said so ("1 of 3 scenes"), and the bold best is path's, the best over all 3."""
    from compare.research import tables
    mse = {("path", "a"): 0.02, ("path", "b"): 0.04, ("path", "c"): 0.06,
           ("local", "a"): 0.3, ("local", "b"): 0.5, ("local", "c"): 0.4, ("bdpt", "a"): 0.001}
    rows = [{"scene": s, "method": m, "metric": "mse", "value": v, "plus_minus": 0.0, "spp": 4, "seconds": 1.0}
            for (m, s), v in mse.items()]
    summary = tables.summary(rows)
    by = {(r["method"], r["metric"]): r for r in summary}
    assert by[("bdpt", "mse")]["mean"] == 0.001 and by[("bdpt", "mse")]["rendered"] == 1
    assert by[("path", "mse")]["mean"] == pytest.approx(0.04) and by[("path", "mse")]["complete"]
    assert tables.best_complete(summary, "mse") == "path"
    assert tables.partial_methods(summary) == {"bdpt": (1, 3)}
    tex = tables.latex("c", *tables.summary_latex(summary))
    line = {row.split(" & ")[0]: row for row in tex.splitlines() if " & " in row}
    assert r"\textbf{0.04}" in line["path"] and r"\textbf" not in line["bdpt (1 of 3 scenes)"]


def test_the_page_lists_what_phongify_converted_with_its_numbers(tmp_path):
    """--set phongify=true on a user's XML -> the scene's section lists each material converted
    (roughplastic -> phong with its k_s and n) and each kept, as compare prints them."""
    scene = tmp_path / "p.xml"
    scene.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>').replace(
        '<bsdf type="diffuse"><rgb name="reflectance" value="$albedo"/></bsdf>',
        '<bsdf type="roughplastic"><float name="alpha" value="0.2"/></bsdf>'))
    code, _, stderr = run_main(["research", "--scenes", str(scene), "--methods", "local", "--res", "16", "--spp", "1",
                                "--ref-spp", "2", "--set", "phongify=true", "--out", str(tmp_path / "out"),
                                "--cache", str(tmp_path / "cache"), "-q"])
    assert code == 0, stderr
    page = (tmp_path / "out" / "index.html").read_text()
    assert "phongify: bsdf #1: roughplastic -&gt; phong(k_s=0.0387, n=48)" in page
    assert "phongify: bsdf #2: diffuse -&gt; phong(k_s=0, n=30)" in page
