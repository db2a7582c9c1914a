"""The lecture's sections: one dry-run mechanism, and the row of finishes (§4), its caption checked against
the numbers of the images it describes (draft size)."""

import ast
import html
import json
from pathlib import Path

import numpy as np
import pytest

import mitsuba_scenes
from compare import lecture
from compare.image.io import read_exr
from compare.lecture import quality, reflectance, report
from compare.lecture.context import Context
from local_shading.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ["reflectance"]
# sections still testing ctx.dry themselves: being rewritten by another engineer (radiosity, issue 23)
DRY_ALLOWED = {"context.py", "radiosity_method.py", "patch_mesh.py"}


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("sections")
    path = report.write([], out, quality="draft", sections=SECTIONS, store=store)
    data = json.loads((out / "sections.json").read_text())
    return out, html.unescape(path.read_text()), {s["id"]: s for s in data["sections"]}


def _figure(section, figure_id):
    return next(f for f in section["figures"] if f["id"] == figure_id)


def _claim(section, start):
    return next(c for c in section["claims"] if c["text"].startswith(start))


def test_no_section_tests_the_dry_pass_itself():
    """Every section goes through Context.measured; only the context (and the sections named) read ctx.dry."""
    found = []
    for path in sorted((ROOT / "compare" / "lecture").glob("*.py")):
        if path.name in DRY_ALLOWED:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr == "dry":
                found.append(f"{path.name}:{node.lineno}")
    assert not found, "sections reading ctx.dry (use ctx.measured): " + ", ".join(found)


def test_measured_runs_only_on_the_real_pass(tmp_path, store):
    calls = []
    dry = Context(tmp_path, quality.get("draft"), store, dry=True)
    assert dry.measured(lambda: calls.append(1) or 5, dry=-1) == -1 and calls == []
    real = Context(tmp_path, quality.get("draft"), store)
    assert real.measured(lambda: calls.append(1) or 5, dry=-1) == 5 and calls == [1]


@pytest.mark.parametrize("section", ["light-meets-matter", "global-vs-local", "ray-casting", "reflectance", "phong",
                                     "light-sources", "global-illumination", "transport", "path-by-path"])
def test_the_dry_pass_plans_every_section_without_an_error(tmp_path, store, section):
    """The build swallows a planning error (best effort), so a section that breaks only on black images
    would lose its progress-bar plan silently: the dry pass of each section runs through."""
    ctx = Context(tmp_path, quality.get("draft"), store, dry=True)
    ctx.section = section
    built = lecture.module(section).build(ctx)
    assert ctx.planned and built.figures
    assert not any(tmp_path.iterdir())        # the dry pass writes nothing


def test_the_apple_scenes_finish_is_a_choice_and_its_default_is_the_apple():
    default = mitsuba_scenes.build("apple")["apple"]["bsdf"]
    assert default["specular_reflectance"]["value"] == [0.05] * 3            # the apple as before
    assert mitsuba_scenes.build("apple", finish="mirror")["apple"]["bsdf"]["type"] == "conductor"
    glossy = mitsuba_scenes.build("apple", finish="glossy")["apple"]["bsdf"]
    kd, ks = glossy["diffuse_reflectance"]["value"], glossy["specular_reflectance"]["value"]
    assert max(a + b for a, b in zip(kd, ks)) <= 1.0                        # k_d + k_s ≤ 1: energy conserving
    with pytest.raises(InputError, match="finish"):
        mitsuba_scenes.build("apple", finish="banana")


def test_mirror_diffuse_and_glossy_side_by_side_are_what_the_caption_says(written, store):
    out, page, sections = written
    s = sections["reflectance"]
    fig = _figure(s, "finishes")
    assert [p["label"].split(" ")[0] for p in fig["panels"]] == list(reflectance.FINISHES)
    images = {f: read_exr(out / p["src"].replace(".png", ".exr")) for f, p in zip(reflectance.FINISHES, fig["panels"])}
    assert len({i.shape for i in images.values()}) == 1                     # one row: the same view three times
    ctx = Context(out, quality.get("draft"), store)
    p, n = ctx.positions("apple")
    v = {f: reflectance.finish_numbers(i, p, n) for f, i in images.items()}
    for f in reflectance.FINISHES:                                          # the numbers stored are the images'
        assert v[f] == pytest.approx(s["values"]["finishes"][f], rel=1e-9)
    # the mirror shows the lamp itself: its brightest pixel is the lamp's radiance (30 / 1.44) times
    # silver's reflectance (above 0.85 in the visible), which no diffuse or glossy ball reaches
    lamp = 30 / 1.44
    assert 0.85 * lamp < v["mirror"]["peak"] <= 1.001 * lamp
    assert v["diffuse"]["peak"] < v["glossy"]["peak"] < v["mirror"]["peak"]
    caption = fig["caption"]
    assert f"correlation {v['diffuse']['cos correlation']:.2f}" in caption
    assert f"{v['glossy']['peak'] / v['diffuse']['peak']:.1f}× the diffuse ball's peak" in caption
    assert f"{v['mirror']['peak'] / v['glossy']['peak']:.1f}× the glossy peak" in caption
    assert f"{v['glossy']['highlight angle']:.0f}° off" in caption and caption in page
    assert _claim(s, "Diffuse follows the lamp's angle")["holds"]
