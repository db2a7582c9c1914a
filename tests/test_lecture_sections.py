"""The lecture's sections: one dry-run mechanism (Context.measured), which every section's dry pass runs through."""

import ast
from pathlib import Path

import pytest

from compare import lecture
from compare.lecture import quality
from compare.lecture.context import Context

ROOT = Path(__file__).resolve().parents[1]
# sections still testing ctx.dry themselves: being rewritten by another engineer (radiosity, issue 23)
DRY_ALLOWED = {"context.py", "radiosity_method.py", "patch_mesh.py"}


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
