"""A sweep's output folder under concurrent runs and tampering (issue 24, items 1 and 12).

What each case does, as chosen: two runs into one folder -> the second is refused with one line
naming the first (the folder lock), the first's table complete. A tampered results.csv -> its bad
rows dropped (a line says how many and why) and their tasks rendered again, so the final table is
the untampered one. A tampered sweep.json (the record of what the folder holds) -> refused with its
first fault, since which sweep the rows belong to can then not be told."""

import csv
import json
import shutil
import subprocess
import sys

import pytest

from compare import sweep
from compare.cli import main
from compare.sweep.results import read_table
from local_shading.errors import InputError

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
SPEC = {"scene": "cornell-box", "params": {"resolution": 8}, "methods": ["local"], "metrics": ["mse", "relmse"],
        "spp": 1, "ref_spp": 2, "grid": {"wall_albedo": [0.2, 0.4, 0.6]}, "repeats": 2}
ROWS = 3 * 2 * 2                  # points x repeats x metrics


def numbers(rows):
    """The table without its timing column (the one thing that differs between runs)."""
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished sweep's folder and its render cache (copied by each test before tampering)."""
    root = tmp_path_factory.mktemp("finished")
    outcome = sweep.run(sweep.spec_from(SPEC), root / "out", store=root / "cache", plots=False)
    assert len(outcome.rows) == ROWS
    return root


@pytest.fixture
def folder(finished, tmp_path):
    shutil.copytree(finished / "out", tmp_path / "out")
    return tmp_path / "out"


def resume(folder, finished, said=None):
    return sweep.run(sweep.spec_from(SPEC), folder, store=finished / "cache", plots=False,
                     say=(said.append if said is not None else None))


def edit_rows(folder, change):
    """Rewrite results.csv with ``change(rows)`` applied to its rows (dicts of strings)."""
    rows = read_table(folder / "results.csv")
    rows = change(rows)
    with open(folder / "results.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def test_a_value_that_is_not_a_number_is_dropped_and_rendered_again(finished, folder):
    """results.csv with a value cell 'abc', then a resume -> that row dropped with a line, its task rendered again, the table exact"""
    before = read_table(folder / "results.csv")

    def tamper(rows):
        rows[5]["value"] = "abc"
        return rows
    edit_rows(folder, tamper)
    said = []
    outcome = resume(folder, finished, said)
    assert len(outcome.info["tasks_run"]) == 1 and outcome.info["done_before"] == 5
    assert any("dropped 1 row(s)" in s and "'abc' is not a number" in s for s in said), said
    assert numbers(read_table(folder / "results.csv")) == numbers(before)
    assert len(outcome.summary) == 3 * 2 and all(r["n"] == 2 for r in outcome.summary)


@pytest.mark.parametrize("change, why", [
    (lambda r: {**r, "point": "99"}, "point '99', repeat '0' is not a task"),
    (lambda r: {**r, "scene": "apple"}, "scene 'apple'"),
    (lambda r: {**r, "repeat": "7"}, "repeat '7' is not a task"),
    (lambda r: {**r, "point": "01"}, "point '01'"),
])
def test_rows_of_tasks_the_sweep_does_not_have_are_dropped(finished, folder, change, why):
    """results.csv with rows appended for point 99, another scene, repeat 7 or point '01' -> dropped: the final table has its 12 rows, not 16"""
    before = read_table(folder / "results.csv")
    edit_rows(folder, lambda rows: rows + [change(r) for r in rows[:4]])
    said = []
    outcome = resume(folder, finished, said)
    assert outcome.info["tasks_run"] == []                         # every task of the sweep is still whole
    assert any(f"dropped 4 row(s)" in s and why in s for s in said), said
    assert numbers(read_table(folder / "results.csv")) == numbers(before) and len(outcome.rows) == ROWS


@pytest.mark.parametrize("column, value", [("seed", "5"), ("wall_albedo", "0.9"), ("spp", "64")])
def test_a_row_that_contradicts_its_task_is_rendered_again(finished, folder, column, value):
    """results.csv whose row has another seed, swept value or spp than its task -> dropped, its task rendered again"""
    before = read_table(folder / "results.csv")

    def tamper(rows):
        rows[0][column] = value
        return rows
    edit_rows(folder, tamper)
    said = []
    outcome = resume(folder, finished, said)
    assert len(outcome.info["tasks_run"]) == 1, said
    assert numbers(read_table(folder / "results.csv")) == numbers(before)


def test_a_task_written_twice_counts_once(finished, folder):
    """results.csv holding every task twice (what two runs into one folder wrote) -> kept once, nothing rendered, 12 rows"""
    before = read_table(folder / "results.csv")
    edit_rows(folder, lambda rows: rows + rows)
    outcome = resume(folder, finished)
    assert outcome.info["tasks_run"] == []
    assert numbers(read_table(folder / "results.csv")) == numbers(before)


@pytest.mark.parametrize("record, fault", [
    ({"spec": None}, "its 'spec' is NoneType, not a table"),
    ({"spec": []}, "its 'spec' is list, not a table"),
    ([], "not a JSON object"),
    ("kinds", "its 'kinds' is not a table of texts"),
])
def test_a_tampered_sweep_record_is_refused(finished, folder, capsys, record, fault):
    """sweep.json with {"spec": null}, {"spec": []}, [] or "kinds": "abc" -> refused with its fault (InputError; CLI exit 2, one line)"""
    meta = folder / "sweep.json"
    if record == "kinds":
        record = {**json.loads(meta.read_text()), "kinds": "abc"}
    meta.write_text(json.dumps(record))
    with pytest.raises(InputError, match="is not a sweep's record"):
        resume(folder, finished)
    code = main(["sweep", "cornell-box", "--set", "resolution=8", "--param", "wall_albedo=0.2,0.4,0.6",
                 "--methods", "local", "--metrics", "mse,relmse", "--spp", "1", "--ref-spp", "2", "--repeats", "2",
                 "--out", str(folder), "--cache", str(finished / "cache"), "-q"])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and fault in lines[0], lines


def test_a_field_over_the_csv_limit_is_one_line(finished, folder):
    """results.csv overwritten with a field over csv's size limit -> InputError naming the file, not csv.Error"""
    text = (folder / "results.csv").read_text()
    (folder / "results.csv").write_text(text + '"' + "x" * 200_000 + '"\n')
    with pytest.raises(InputError, match="results.csv"):
        resume(folder, finished)


CONCURRENT = ["sweep", "cornell-box", "--param", "wall_albedo=0.1:0.9:16", "--methods", "local,path",
              "--metrics", "relmse,mse", "--res", "16", "--spp", "2", "--ref-spp", "8", "-q"]


def test_two_runs_of_one_sweep_into_one_folder_lose_no_row(tmp_path):
    """two `lightgap sweep ... --out D` started together (same arguments) -> one exit 0 with all 64 rows once, the other exit 2 in one line naming it"""
    args = [sys.executable, "-m", "compare", *CONCURRENT, "--out", str(tmp_path / "out"),
            "--cache", str(tmp_path / "cache")]
    procs = [subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    codes = [p.returncode for p in procs]
    assert sorted(codes) == [0, 2], (codes, [o[1][-2000:] for o in outs])
    refused = outs[codes.index(2)][1]
    lines = [line for line in refused.splitlines() if line.strip()]
    assert len(lines) == 1 and "is being written by pid" in lines[0] and "sweep" in lines[0], lines
    rows = read_table(tmp_path / "out" / "results.csv")
    assert len(rows) == 16 * 2 * 2
    tasks = [(r["point"], r["method"], r["metric"]) for r in rows]
    assert len(set(tasks)) == len(tasks)
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["status"] == "complete"
    assert not (tmp_path / "out" / ".lightgap.lock").exists()


def test_a_row_with_a_cell_missing_is_dropped_with_a_line(finished, folder):
    """results.csv whose third row lost its last cell (a hand edit) -> dropped with a line naming the cell count, its task rendered again"""
    before = read_table(folder / "results.csv")
    lines = (folder / "results.csv").read_text().splitlines(keepends=True)
    lines[3] = lines[3].rstrip("\n").rsplit(",", 1)[0] + "\n"
    (folder / "results.csv").write_text("".join(lines))
    said = []
    outcome = resume(folder, finished, said)
    assert len(outcome.info["tasks_run"]) == 1
    assert any("dropped 1 row(s)" in s and "cells, not" in s for s in said), said
    assert numbers(read_table(folder / "results.csv")) == numbers(before)


def test_a_tampered_lock_file_still_refuses_in_one_line(tmp_path):
    """the lock file of a held folder overwritten with binary and many lines -> the second sweep is refused in one line"""
    from compare.engine import folder_lock
    holder = subprocess.Popen([sys.executable, "-c", "import time\nfrom compare.engine import folder_lock\n"
                               f"with folder_lock.hold({str(tmp_path)!r}, 'sweep'):\n    print('held', flush=True)\n"
                               "    time.sleep(60)"], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with open(tmp_path / folder_lock.LOCK_NAME, "r+b") as f:          # the very file the holder locked
            f.write(b"\xff\xfe line one\nline two\n\x00\x80" * 50)
        with pytest.raises(InputError) as caught:
            with folder_lock.hold(tmp_path, "sweep"):
                pass
        assert "\n" not in str(caught.value) and "is being written by" in str(caught.value)
        assert len(str(caught.value)) < 400
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.parametrize("tamper, fault", [
    (lambda r: {**r, "spec": {**r["spec"], "axes": [1]}}, "'axes' is not a list of tables"),
    (lambda r: {**r, "spec": {**r["spec"], "repeats": "abc"}}, "'repeats' is not a whole number"),
    (lambda r: {**r, "spec": {k: v for k, v in r["spec"].items() if k != "metrics"}}, "'metrics' is not a list"),
    (lambda r: {**r, "kinds": ["x"]}, "'kinds' is not a table"),
    (lambda r: {**r, "status": "complete\nand more"}, None),
])
def test_the_page_of_a_tampered_sweep_is_one_line(finished, folder, tmp_path, capsys, tamper, fault):
    """sweep-page DIR whose sweep.json has axes [1], repeats 'abc', no metrics or kinds a list -> exit 2, one line with the fault"""
    meta = folder / "sweep.json"
    meta.write_text(json.dumps(tamper(json.loads(meta.read_text()))))
    code = main(["sweep-page", str(folder), "--out", str(tmp_path / "report")])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and (fault is None or fault in lines[0]), lines


def test_the_page_of_a_summary_without_its_columns_is_one_line(finished, folder, tmp_path, capsys):
    """sweep-page DIR whose summary.csv lost its wall_albedo column or a row's cells -> exit 2, one line"""
    summary = folder / "summary.csv"
    text = summary.read_text()
    summary.write_text(text.replace("wall_albedo", "other", 1))
    assert main(["sweep-page", str(folder), "--out", str(tmp_path / "report")]) == 2
    summary.write_text(text + "cornell-box,0\n")
    assert main(["sweep-page", str(folder), "--out", str(tmp_path / "report")]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 2 and "summary.csv lacks other" not in lines[0] and "wall_albedo" in lines[0], lines
    assert "too few cells" in lines[1]
