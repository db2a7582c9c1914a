"""§3's ray diagram (compare/lecture/diagrams.py): each shadow ray is aimed at the light from its hit point,
and the occluder blocks the second one on its way there (not a ray aimed at the occluder)."""

import numpy as np

from compare.lecture import diagrams


def _distance_to_segment(c, a, b):
    t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(c - (a + t * (b - a))))


def test_shadow_rays_point_at_the_light_and_the_occluder_blocks_only_the_second(tmp_path):
    g = diagrams.rays(tmp_path / "rays.png")
    assert (tmp_path / "rays.png").is_file()
    light = g["light"]
    centre, radius = g["occluder"]
    lit, shadowed = g["shadow_rays"]
    for ray in (lit, shadowed):
        d = ray["to"] - ray["from"]
        towards = (light - ray["from"]) / np.linalg.norm(light - ray["from"])
        assert np.dot(d / np.linalg.norm(d), towards) > 1 - 1e-9          # aimed at the light
        assert ray["from"][1] == 0.0                                      # from a hit on the floor
    assert not lit["blocked"] and np.allclose(lit["to"], light)
    assert _distance_to_segment(centre, lit["from"], light) > radius     # the lit point sees the light
    assert shadowed["blocked"] and _distance_to_segment(centre, shadowed["from"], light) < radius
    # the blocked ray ends on the occluder's surface, short of the light
    assert abs(np.linalg.norm(shadowed["to"] - centre) - radius) < 1e-9
    assert np.linalg.norm(shadowed["to"] - shadowed["from"]) < np.linalg.norm(light - shadowed["from"])


def test_the_vector_diagram_draws_both_angles_its_caption_names(tmp_path):
    """θ (N, L) and α (R, E) each get an arc labelled with the angle computed from the vectors."""
    import math
    n = np.array([0.0, 0.0, 1.0])
    g = diagrams.vectors(tmp_path / "v.png", np.zeros(3), n, (1.0, 0.0, 1.0), (-1.0, 0.3, 1.2), 16.0)
    theta = math.degrees(math.acos(1 / math.sqrt(2)))
    assert abs(g["theta"] - theta) < 1e-9
    r = 2 * n * (1 / math.sqrt(2)) - np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    e = np.array([-1.0, 0.3, 1.2]) / np.linalg.norm([-1.0, 0.3, 1.2])
    alpha = math.degrees(math.acos(np.dot(r, e)))
    assert g["arcs"] == [f"θ = {theta:.1f}°", f"α = {alpha:.1f}°"]
