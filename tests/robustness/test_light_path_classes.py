"""`--classes` (compare, research report) under bad input: one line, exit 2, before any render."""

import re

from compare.cli import main

MITSUBA_LOG = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d (WARN|INFO|DEBUG) ")
TINY = ["--res", "8", "--spp", "1", "--ref-spp", "2"]


def one_error(capsys, *fragments):
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip() and not MITSUBA_LOG.match(line)]
    assert len(lines) == 1 and lines[0].startswith("lightgap: error: "), lines
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_compare_classes_that_overlap_are_refused(tmp_path, capsys):
    """`compare --classes "LE; L.*E"` (LE in two classes) -> one line naming the path in 2 classes; nothing written."""
    out = tmp_path / "out"
    assert main(["compare", "lit-plane", *TINY, "--classes", "LE; L.*E", "--out", str(out)]) == 2
    one_error(capsys, "must partition all light", "LE is in 2")
    assert not out.exists() or not any(out.iterdir())


def test_compare_classes_that_leave_light_out_are_refused(tmp_path, capsys):
    """`compare --classes "LE; L[DG]E"` (no class for LDDE) -> one line naming a path in 0 classes."""
    assert main(["compare", "lit-plane", *TINY, "--classes", "LE; L[DG]E", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "must partition all light", "is in 0 of them")


def test_compare_malformed_class_expression_is_refused(tmp_path, capsys):
    """`compare --classes "L[DG"` -> one line naming the position of the unclosed set."""
    assert main(["compare", "lit-plane", *TINY, "--classes", "L[DG", "--out", str(tmp_path / "o")]) == 2
    one_error(capsys, "position")


def test_classes_in_a_lecture_report_are_refused(tmp_path, capsys):
    """`report --classes` (the lecture) -> one line: --classes is an option of `lightgap research`."""
    assert main(["report", "--scenes", "cornell-box", "--classes", "--out", str(tmp_path / "r")]) == 2
    one_error(capsys, "--classes is an option of `lightgap research`")
