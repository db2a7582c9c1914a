"""The lab notebook (examples/lab-local-vs-global.ipynb) runs top to bottom at tiny sizes, and its
hidden checks catch a wrong answer (R = 2N(N·L) + L)."""

import os

import pytest

nbclient = pytest.importorskip("nbclient", reason="the lab extra (nbclient, ipykernel) is not installed")
nbformat = pytest.importorskip("nbformat", reason="the lab extra (nbformat) is not installed")
pytest.importorskip("ipykernel", reason="the lab extra (ipykernel) is not installed")

from conftest import ROOT  # noqa: E402

NOTEBOOK = ROOT / "examples" / "lab-local-vs-global.ipynb"
TINY = {"LAB_RES": "32", "LAB_SPP": "8"}


def run(notebook):
    old = {k: os.environ.get(k) for k in TINY}
    os.environ.update(TINY)
    try:
        client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                         resources={"metadata": {"path": str(ROOT)}})
        return client.execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def tagged(notebook, tag):
    return [c for c in notebook.cells if tag in c.metadata.get("tags", [])]


def test_the_lab_runs_top_to_bottom_with_the_reference_solutions():
    notebook = run(nbformat.read(NOTEBOOK, as_version=4))
    printed = "".join(o.get("text", "") for c in tagged(notebook, "check") for o in c.get("outputs", []))
    for n in range(1, 6):                         # every check ran to its last line
        assert f"{n}: " in printed, printed
    assert len(tagged(notebook, "solution")) == 5 and len(tagged(notebook, "check")) == 5


def test_a_wrong_reflection_fails_its_check():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    solution = tagged(notebook, "reflect")[0]
    solution.source = solution.source.replace("- L", "+ L")
    assert "+ L" in solution.source
    keep = notebook.cells.index(solution) + 1     # the setup, exercise 1 and exercise 2's check
    notebook.cells = notebook.cells[:keep + 1]
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="Mitsuba says"):
        run(notebook)
