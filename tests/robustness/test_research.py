"""Bad input and faults of `lightgap research` (issue 18) and the options `lightgap report` refuses: one line, exit 2, nothing
written; a scene that cannot load is a failure of that scene only (exit 1, the page still written)."""

import pytest
from tests.robustness.test_cli import files_in, one_error

from compare.cli import main

TINY = ["--res", "8", "--spp", "1", "--ref-spp", "2", "--metrics", "mse", "-q"]


@pytest.fixture(scope="module")
def scene_xml(tmp_path_factory):
    from tests.test_research import SCENE_XML
    path = tmp_path_factory.mktemp("xml") / "sphere.xml"
    path.write_text(SCENE_XML.format(shape="sphere", size='<float name="radius" value="1"/>').replace(
        'value="24"', 'value="8"'))
    return path


@pytest.mark.parametrize("option, value, fragment", [
    ("--inset", "1,2,3", "--inset expects x,y,w,h"),
    ("--inset", "1,2,0,4", "at least 1 pixel"),
    ("--inset", "-1,2,3,4", "--inset expects x,y,w,h"),
    ("--equal-time", "-1", "--equal-time must be"),
    ("--equal-time", "nan", "--equal-time"),
    ("--repeats", "0", "--repeats must be"),
    ("--methods", "local,nosuch", "nosuch"),
    ("--reference", "nosuch", "nosuch"),
    ("--seed", "-3", "seed must"),
    ("--methods", "local,path,local", "names local twice"),
    ("--set", "phongify=maybe", "phongify must be true or false"),
])
def test_bad_values(tmp_path, capsys, option, value, fragment):
    """--inset 1,2,3 / 1,2,0,4 / -1,2,3,4, --equal-time -1 / nan, --repeats 0, an unknown method or reference, --seed -3, a method twice, --set phongify=maybe -> one line naming it, exit 2, no output folder."""
    argv = ["research", "--scenes", "cornell-box", "--methods", "local", *TINY, f"{option}={value}",
            "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    one_error(capsys, fragment)
    assert not (tmp_path / "out").exists()


def test_an_inset_outside_a_scene(tmp_path, capsys, scene_xml):
    """--inset 4,4,8,8 on an 8x8 scene -> one line: does not fit scene 'sphere' (8x8), exit 2, nothing written."""
    assert main(["research", "--scenes", str(scene_xml), *TINY, "--inset", "4,4,8,8", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "does not fit scene 'sphere'", "8x8")
    assert not (tmp_path / "o").exists()


def test_an_unknown_named_scene(tmp_path, capsys, scene_xml):
    """--scenes my.xml,cornel-box (a typo) -> one line: unknown scene 'cornel-box', exit 2."""
    assert main(["research", "--scenes", f"{scene_xml},cornel-box", *TINY, "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "unknown scene 'cornel-box'")


def test_a_parameter_no_scene_has(tmp_path, capsys, scene_xml):
    """--set nosuch=1 on an XML scene and cornell-box -> one line: no scene of the report has such a parameter."""
    assert main(["research", "--scenes", f"{scene_xml},cornell-box", *TINY, "--set", "nosuch=1",
                 "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "--set nosuch", "no scene of the report")


def test_lecture_options_in_research(tmp_path, capsys, scene_xml):
    """research --scenes my.xml --sections phong -> one line: --sections is an option of `lightgap report`, exit 2."""
    assert main(["research", "--scenes", str(scene_xml), "--sections", "phong", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "--sections is an option of `lightgap report`")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("option", ["--methods", "--reference", "--equal-time", "--inset", "--repeats", "--seed",
                                    "--set", "--metrics", "--epsilon"])
def test_research_options_in_report(tmp_path, capsys, option):
    """report --scenes cornell-box --seed 3 (or any research-only option) -> one line naming `lightgap research`, exit 2."""
    assert main(["report", "--scenes", "cornell-box", option, "3", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, f"{option} is an option of `lightgap research`")
    assert not (tmp_path / "o").exists()


def test_scene_file_in_report(tmp_path, capsys, scene_xml):
    """report --scenes my.xml -> one line: a scene file is for `lightgap research`, exit 2."""
    assert main(["report", "--scenes", f"cornell-box,{scene_xml}", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "a scene file is for `lightgap research`")


def test_sweep_option_in_report(tmp_path, capsys):
    """report --sweep DIR -> one line naming `lightgap sweep-page DIR`, exit 2."""
    assert main(["report", "--sweep", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, f"`lightgap sweep-page {tmp_path}`")


def test_research_without_scenes(tmp_path, capsys):
    """research --methods local (no --scenes) -> one line: needs --scenes, exit 2."""
    assert main(["research", "--methods", "local", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "needs --scenes")


def test_every_scene_fails_to_load(tmp_path, capsys):
    """--scenes missing.xml,broken.xml -> exit 1, one summary line naming both, the page and an empty table still written."""
    broken = tmp_path / "broken.xml"
    broken.write_text("<scene version='3.0.0'><shape type='nosuchshape'/></scene>")
    out = tmp_path / "out"
    code = main(["research", "--scenes", f"{tmp_path / 'missing.xml'},{broken}", *TINY, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    lines = [line for line in err.splitlines() if line.startswith("lightgap:")]
    assert len(lines) == 1 and "built 0 scene(s); 2 failure(s)" in lines[0]
    assert "missing" in lines[0] and "no such scene file" in lines[0] and "broken" in lines[0]
    page = (out / "index.html").read_text()
    assert "No scene was built" in page and "no such scene file" in page
    assert (out / "tables.csv").read_text().strip() == "scene,method,metric,value,plus_minus,spp,seconds,note"
    assert not (out / "table.tex").exists()
    assert not [f for f in files_in(out) if f.name.startswith(".")]     # no temporaries left


def test_a_method_a_scene_cannot_render(tmp_path, capsys):
    """--scenes lit-plane --methods local,ptracer (orthographic camera) -> exit 1, local built, ptracer named on the page and in the summary."""
    out = tmp_path / "out"
    code = main(["research", "--scenes", "lit-plane", "--methods", "local,ptracer", *TINY, "--out", str(out)])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("lightgap:")]
    assert code == 1 and len(lines) == 1 and "lit-plane (ptracer): ptracer cannot render" in lines[0]
    assert {line.split(",")[1] for line in (out / "tables.csv").read_text().splitlines()[1:]} == {"local"}
    assert "orthographic camera" in (out / "index.html").read_text()


def test_compare_with_an_unknown_reference(tmp_path, capsys):
    """compare cornell-box --reference nosuch -> one line naming nosuch, exit 2, nothing written."""
    assert main(["compare", "cornell-box", *TINY, "--reference", "nosuch", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "nosuch")
    assert files_in(tmp_path / "o") == []


# -- issue 24, item 13: a tampered memo.json ----------------------------------------------------------

def _calibration_costs(mi_scene, spec, method, spp, seed):
    """Made-up calibration timings (0.01 s + 1 ms per spp): the equal-time spp is the same in every run."""
    import types
    return types.SimpleNamespace(seconds=0.01 + 0.001 * spp)


def _tamper(entries: dict, how: str) -> dict:
    out = {}
    for k, v in entries.items():
        if how == "strings":
            out[k] = "not an entry"
        elif how == "missing field":
            out[k] = {f: x for f, x in v.items() if f not in ("spp", "seconds")} if isinstance(v, dict) else v
        elif isinstance(v, dict) and "seconds_per_spp" in v:
            out[k] = {**v, "spp": {"many": "many", "huge": 2 ** 40, "negative": -7}[how]}
        else:
            out[k] = v
    return out


@pytest.mark.parametrize("how", ["strings", "many", "huge", "negative", "missing field"])
def test_a_tampered_memo_is_ignored_and_recomputed(scene_xml, tmp_path, monkeypatch, how):
    """memo.json with entries as strings, calibration spp 'many' / 2^40 / -7, or a missing field -> exit 0, the same tables.csv as the first run, and the page says the memo was ignored."""
    import json
    from compare.research import calibrate, memo
    monkeypatch.setattr(calibrate, "render_loaded", _calibration_costs)
    argv = ["research", "--scenes", str(scene_xml), "--methods", "local", "--res", "8", "--ref-spp", "2",
            "--metrics", "mse", "--equal-time", "0.05", "-q", "--out", str(tmp_path / "out"),
            "--cache", str(tmp_path / "cache")]
    assert main(argv) == 0
    before = (tmp_path / "out" / "tables.csv").read_text()
    path = tmp_path / "out" / memo.NAME
    data = json.loads(path.read_text())
    path.write_text(json.dumps({**data, "entries": _tamper(data["entries"], how)}))
    assert main(argv) == 0
    assert (tmp_path / "out" / "tables.csv").read_text() == before
    page = (tmp_path / "out" / "index.html").read_text()
    assert "memo.json, what a re-run into this folder reuses, was not all usable" in page


def test_scene_labels_are_unique_and_one_safe_path_component(scene_xml, tmp_path):
    """--scenes d1/a.xml,d2/a.xml,a-2.xml,dots/...xml -> four distinct labels (a, a-3, a-2, scene), four scene folders inside the report, a mean over four scenes."""
    import csv
    entries = []
    for name in ("d1/a.xml", "d2/a.xml", "a-2.xml", "dots/...xml"):
        path = tmp_path / "in" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(scene_xml.read_text())
        entries.append(str(path))
    out = tmp_path / "out"
    assert main(["research", "--scenes", ",".join(entries), "--methods", "local", *TINY, "--out", str(out)]) == 0
    with open(out / "tables.csv", newline="") as f:
        labels = list(dict.fromkeys(r["scene"] for r in csv.DictReader(f)))
    assert labels == ["a", "a-3", "a-2", "scene"]
    assert sorted(p.name for p in (out / "scenes").iterdir()) == sorted(labels)
    assert not (out / "reference.png").exists() and not (tmp_path / "reference.png").exists()


def test_a_second_report_into_a_folder_being_written_is_refused(scene_xml, tmp_path, capsys):
    """a research report into an --out another lightgap process is writing (a child holding its lock) -> one line naming that process, exit 2, the folder untouched."""
    import subprocess
    import sys
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom compare.engine import folder_lock\n"
                               f"with folder_lock.hold({str(out)!r}, 'test'):\n    print('held', flush=True)\n"
                               "    time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(["research", "--scenes", str(scene_xml), "--methods", "local", *TINY, "--out", str(out)]) == 2
        one_error(capsys, f"{out} is being written by pid {holder.pid}")
        assert [p.name for p in out.iterdir()] == [".lightgap.lock"]       # the holder's, nothing of ours
    finally:
        holder.kill()
        holder.wait()
    assert main(["research", "--scenes", str(scene_xml), "--methods", "local", *TINY, "--out", str(out)]) == 0
