"""§9's "FLIP local vs path after clip, +0 EV = 0" says why: both displayed pictures are white
(compare/lecture/gi_phenomena.py)."""

import types

import numpy as np

from compare.lecture import gi_phenomena as gi


def test_a_zero_flip_between_white_pictures_says_they_are_white():
    path = types.SimpleNamespace(image=np.full((4, 4, 3), 2.0, np.float32))       # the furnace: radiance 2
    local = types.SimpleNamespace(image=np.full((4, 4, 3), 1.5, np.float32))
    assert gi.white_share(path.image, 0.0, "clip") == 1.0
    assert gi.white_share(path.image, -2.0, "clip") == 0.0                      # 0.5 shown: grey
    clipped = gi.flip_detail({"display": "clip, +0 EV", "exposure": 0.0, "tonemap": "clip", "flip_ldr": 0.0},
                             path, local)
    assert "path 100 %, local 100 %" in clipped and "both pictures are white" in clipped
    darker = gi.flip_detail({"display": "clip, -2 EV", "exposure": -2.0, "tonemap": "clip", "flip_ldr": 0.1},
                            path, local)
    assert "path 0 %, local 0 %" in darker and "both pictures are white" not in darker
