"""§7's fog figure is a 2 × 2 grid, each panel wide enough to read (≥ 300 px), from a small stand-in image."""

import numpy as np

from compare.lecture import fog_figure


def test_fog_panels_are_two_by_two_and_at_least_300_px_wide(tmp_path):
    import matplotlib.image
    h, w = 24, 32
    rng = np.random.default_rng(0)
    images = {name: rng.random((h, w, 3)).astype(np.float32) for name in ("a", "b", "c")}
    png = tmp_path / "fog.png"
    fog_figure._draw(png, images, rng.random((h, w, 3)))
    out = matplotlib.image.imread(str(png))
    height, width = out.shape[:2]
    # two columns of panels: each at least 300 px wide; two rows: taller than one panel's height ×2 of w:h
    assert width >= 2 * 340 + 60          # two panels (≥ 300 px with a margin) and the colour bar
    assert height > 2 * 300 * h / w
