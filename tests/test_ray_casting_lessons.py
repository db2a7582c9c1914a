"""§3's new lessons on the draft page: the recursion-depth claim (image change per extra Whitted level shrinks,
measured on mirror-and-glass renders at specular_depth 0…4 and 8), the z-buffer and the ladder's normalisation."""

import pytest

from lecture_pages import claim_of, write_draft


@pytest.fixture(scope="module")
def section(tmp_path_factory, store):
    return write_draft(tmp_path_factory, store, "ray-casting", ["ray-casting"])[2]["ray-casting"]


def test_each_extra_level_changes_the_image_less(section):
    c = claim_of(section, "Why the recursion needs a maximum depth")
    change = section["values"]["depth_change"]
    steps = list(change.values())
    assert c["holds"] and list(change) == ["0→1", "1→2", "2→3", "3→4", "4→8"]
    # independent of the claim's own predicate: the late levels add far less than the first two
    assert max(steps[2:]) < 0.2 * min(steps[:2]) and steps[-1] < steps[-2] < steps[-3]
    assert "2^d" in c["sentence"]


def test_the_depth_buffer_is_the_nearest_hit(section):
    """Mitsuba's depth integrator agrees with the distance to ray casting's first hits, and the range is the box's."""
    c = claim_of(section, "The depth buffer holds")
    v = section["values"]["depth_buffer"]
    assert c["holds"] and v["median disagreement"] < 0.01
    # cornell-box-point's camera stands about 3–5 units from the walls it sees
    assert 2.5 < v["nearest"] < v["farthest"] < 6.0
    assert any(f["id"] == "zbuffer" for f in section["figures"])


def test_the_mirror_balls_upper_part_is_black_and_says_why(section):
    c = claim_of(section, "The upper part of the mirror ball is black")
    v = c["values"]
    assert c["holds"] and v["whitted, top"] < 0.1 * v["whitted, bottom"] and v["path, top"] < 0.1 * v["path, bottom"]
    assert "behind the camera" in c["sentence"]


def test_each_bounce_ladder_names_what_it_divides_by(section):
    """REVIEW3 B3 #9: §3's shares are of the unbounded path tracer, the scene pages' of their last rung."""
    from compare.lecture.report import ladder_text
    ladder = next(f for f in section["figures"] if f["id"] == "ladder")
    assert all("unbounded path tracer's light" in p["detail"] for p in ladder["panels"][:-1])
    rows = [{"depth": 1, "energy": 1.0}, {"depth": 2, "energy": 7.0}, {"depth": 8, "energy": 10.0}]
    text = ladder_text(rows)
    assert "+ direct light: 70.0 %" in text and "last rung (max_depth 8)" in text and "unbounded" in text
