"""§1's why-red caption (compare/lecture/wavelength.py): the balls' positions it names are the image's."""

import numpy as np

from compare.lecture import wavelength, quality
from compare.lecture.context import Context


def test_the_caption_puts_the_red_ball_where_the_image_shows_it(tmp_path, store):
    """Independent of the code's positions: the reddest column band of an RGB render of why-red (R − G summed
    over rows, in thirds of the width) is where the caption says the red ball is."""
    ctx = Context(tmp_path, quality.get("draft"), store)
    spec = ctx.spec("why-red", resolution="96x48")
    order = wavelength.ball_order(ctx, spec)
    assert sorted(order) == ["grey", "red", "white"]
    image = store.render(spec, "local", 4, 0).image
    redness = (image[:, :, 0] - image[:, :, 1]).sum(axis=0)
    third = int(np.argmax([band.sum() for band in np.array_split(redness, 3)]))
    assert order.index("red") == third
    words = {0: "on the left", 1: "in the middle", 2: "on the right"}
    text = wavelength.ball_caption(order)
    assert f"the red ball is {words[third]}" in text
    assert text.startswith(f"Left to right: the {order[0]}, {order[1]} and {order[2]} balls")
