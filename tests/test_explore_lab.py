"""The lab: one source (examples/lab/lab-local-vs-global.py) makes the student notebook, whose exercise
cells are blank, and the solutions notebook (tools/make_lab.py). The solutions run top to bottom at tiny
sizes with every check passing and every figure drawn; the student's checks fail while the exercises are
blank and pass once the solutions are put in; a wrong answer (R = 2N(N·L) + L) fails its check."""

import copy
import os
import subprocess
import sys

import pytest

nbclient = pytest.importorskip("nbclient", reason="the lab extra (nbclient, ipykernel) is not installed")
nbformat = pytest.importorskip("nbformat", reason="the lab extra (nbformat) is not installed")
pytest.importorskip("ipykernel", reason="the lab extra (ipykernel) is not installed")

from conftest import ROOT  # noqa: E402

STUDENT = ROOT / "examples" / "lab-local-vs-global.ipynb"
SOLUTIONS = ROOT / "examples" / "lab-local-vs-global-solutions.ipynb"
TINY = {"LAB_RES": "32", "LAB_SPP": "8"}
EXERCISES = ("terms", "reflect", "furnace", "ambient", "blinn")


def run(notebook, allow_errors=False):
    old = {k: os.environ.get(k) for k in TINY}
    os.environ.update(TINY)
    try:
        client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3", allow_errors=allow_errors,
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


def printed(cell) -> str:
    return "".join(o.get("text", "") for o in cell.get("outputs", []))


def with_solutions(student):
    """The student notebook with each exercise cell's source replaced by the solutions notebook's."""
    solutions = nbformat.read(SOLUTIONS, as_version=4)
    filled = copy.deepcopy(student)
    for name in EXERCISES:
        tagged(filled, name)[0].source = tagged(solutions, name)[0].source
    return filled


def test_the_notebooks_are_written_from_their_one_source():
    done = subprocess.run([sys.executable, str(ROOT / "tools" / "make_lab.py"), "--check"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    student, solutions = (nbformat.read(p, as_version=4) for p in (STUDENT, SOLUTIONS))
    assert len(tagged(student, "exercise")) == len(tagged(solutions, "solution")) == len(EXERCISES)
    for name in EXERCISES:
        blank, answer = tagged(student, name)[0].source, tagged(solutions, name)[0].source
        assert "# your code here" in blank and "# your code here" not in answer
    # the student notebook gives nothing away: no solution's code is in it
    text = STUDENT.read_text()
    assert "2.0 * N * np.dot(N, L) - L" not in text and "np.sum(A * (R - L0)) / np.sum(A * A)" not in text


def test_the_students_checks_fail_while_blank_and_pass_with_the_solutions():
    blank = run(nbformat.read(STUDENT, as_version=4), allow_errors=True)
    checks = tagged(blank, "check")
    assert len(checks) == len(EXERCISES)
    for n, cell in enumerate(checks, start=1):
        errors = [o for o in cell.outputs if o.get("output_type") == "error"]
        assert errors and errors[0]["ename"] == "AssertionError", (n, cell.outputs)
        assert f"exercise {n} is not done yet" in errors[0]["evalue"]
    filled = with_solutions(nbformat.read(STUDENT, as_version=4))
    solutions = nbformat.read(SOLUTIONS, as_version=4)       # so running it is running the solutions notebook
    assert [c.source for c in filled.cells] == [c.source for c in solutions.cells]
    filled = run(filled)
    for n, cell in enumerate(tagged(filled, "check"), start=1):
        assert f"{n}: " in printed(cell), printed(cell)
        figures = [o for o in cell.outputs if "image/png" in o.get("data", {})]
        assert figures, f"exercise {n} draws no figure"


def test_a_wrong_reflection_fails_its_check():
    notebook = nbformat.read(SOLUTIONS, as_version=4)
    solution = tagged(notebook, "reflect")[0]
    solution.source = solution.source.replace("- L", "+ L")
    assert "+ L" in solution.source
    keep = notebook.cells.index(solution) + 1     # the setup, exercise 1 and exercise 2's check
    notebook.cells = notebook.cells[:keep + 1]
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="Mitsuba says"):
        run(notebook)
