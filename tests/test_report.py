"""The HTML report: every picture it shows exists, the numbers are the comparison's own."""

import json
from html.parser import HTMLParser

import pytest

from compare import report
from compare.cli import main


class Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.sections, self.cells = [], [], []
        self._in_td = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "section":
            self.sections.append(attrs.get("id"))
        self._in_td = tag == "td"

    def handle_data(self, data):
        if self._in_td and data.strip():
            self.cells.append(data.strip())


@pytest.fixture(scope="module")
def written(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("report")
    path = report.write(["cornell-box", "mirror-and-glass", "shading-modes"], out, resolution=24, spp=2, ref_spp=16,
                        ladder_spp=4, store=store)
    return out, path


def test_report_shows_existing_pictures_for_every_scene(written):
    out, path = written
    page = Collector()
    page.feed(path.read_text())
    assert page.sections == ["cornell-box", "mirror-and-glass", "shading-modes"]
    assert len(page.images) >= 3 * 6
    for src in page.images:
        assert not src.startswith(("http:", "https:", "/")), src      # self-contained, relative
        assert (out / src).is_file(), src
    assert "mirror-and-glass/whitted.png" in page.images            # recursion shown where it matters
    assert "shading-modes/local_shading_flat.png" in page.images     # and the shading modes


def test_report_numbers_are_the_comparisons(written):
    out, path = written
    saved = json.loads((out / "cornell-box" / "metrics.json").read_text())
    local = saved["rows"][0]
    text = path.read_text()
    assert f"{local['mse']:.4g}" in text
    assert f"misses {100 * local['missing_energy']:.0f} %" in text


def test_report_refuses_an_unknown_scene_before_rendering(tmp_path, capsys):
    assert main(["report", "--scenes", "cornell-box,nope", "--out", str(tmp_path)]) == 2
    assert "unknown scene 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "cornell-box").exists()
