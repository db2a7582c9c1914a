"""Two explorers saving into one folder (issue 24, item 1): every save gets a new folder of its own."""

import json
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from compare.engine import folder_lock
from compare.explore import session
from compare.image.io import read_exr

ROOT = Path(__file__).resolve().parents[2]
STAMP = "20260101-120000-000"


def a_run(value: float) -> session.ViewRun:
    """A view with both panes rendered (8x8 images of ``value``), without rendering anything."""
    view = session.parse_view({"scene": "lit-plane", "methods": ["local", "path"]})
    run = session.ViewRun(view, session.Slots())
    run.images = {"a": np.full((8, 8, 3), value, np.float32), "b": np.full((8, 8, 3), 2 * value, np.float32)}
    run.spp = {"a": 16, "b": 16}
    return run


def test_saves_in_one_millisecond_get_folders_of_their_own(tmp_path, monkeypatch):
    """eight saves at one time stamp (threads) and a folder of that name already there -> nine distinct folders, none overwritten"""
    monkeypatch.setattr(session.time, "strftime", lambda fmt, *a: STAMP[:15])
    monkeypatch.setattr(session.time, "time", lambda: 0.0)
    (tmp_path / STAMP).mkdir()
    (tmp_path / STAMP / "mine.txt").write_text("keep")
    runs = [a_run(0.1 * (i + 1)) for i in range(8)]
    folders = [None] * len(runs)

    def save(i):
        folders[i] = runs[i].save(tmp_path)
    threads = [threading.Thread(target=save, args=(i,)) for i in range(len(runs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(folders)) == 8 and tmp_path / STAMP not in folders
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([STAMP] + [f"{STAMP}-{n}" for n in range(2, 10)])
    assert (tmp_path / STAMP / "mine.txt").read_text() == "keep" and len(list((tmp_path / STAMP).iterdir())) == 1
    for i, folder in enumerate(folders):               # each folder holds the images of its own save
        assert json.loads((folder / "view.json").read_text())["scene"] == "lit-plane"
        assert np.allclose(read_exr(folder / "a.exr"), 0.1 * (i + 1))


def test_two_processes_creating_one_folder_name_get_two_folders(tmp_path):
    """two processes asking new_folder for one stem at once -> two distinct folders, each made by exactly one"""
    code = ("import sys\nfrom compare.engine import folder_lock\n"
            "print(folder_lock.new_folder(sys.argv[1], 'stamp'))")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], cwd=ROOT, stdout=subprocess.PIPE,
                              text=True) for _ in range(2)]
    made = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert sorted(made) == sorted([str(tmp_path / "stamp"), str(tmp_path / "stamp-2")])
    assert folder_lock.new_folder(tmp_path, "stamp") == tmp_path / "stamp-3"
