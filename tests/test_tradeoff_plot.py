"""§2's trade-off plot (compare/lecture/global_local.py): the legend never covers a point (the caption's note on
the guide's t⁻¹ is checked on the built page, tests/test_report.py)."""

import numpy as np

from compare.lecture import global_local


def _series():
    t = np.array([0.05, 0.2, 0.8, 3.2])
    return [("local", t, np.full(4, 0.1)), ("path", t, 0.05 / t),
            ("radiosity (one point per mesh)", [0.3, 1.1, 2.5], [0.016, 0.003, 0.0018], "s")]


def test_the_legend_sits_beside_the_axes_and_covers_no_point():
    series = _series()
    t = series[1][1]
    fig = global_local.draw_tradeoff(series, ("∝ t⁻¹", t, 0.05 / t), "test")
    try:
        fig.canvas.draw()
        ax = fig.axes[0]
        legend = ax.get_legend().get_window_extent()
        assert not legend.overlaps(ax.get_window_extent())
        for _, xs, ys, *_ in series:
            for x, y in ax.transData.transform(np.column_stack([xs, ys])):
                assert not legend.contains(x, y)
                assert ax.get_window_extent().contains(x, y)
        # radiosity's meshes are points, drawn above the lines, opaque
        squares = [line for line in ax.get_lines() if line.get_label().startswith("radiosity")]
        assert squares and squares[0].get_linestyle() == "None" and squares[0].get_alpha() in (None, 1.0)
        assert squares[0].get_zorder() > max(line.get_zorder() for line in ax.get_lines() if line is not squares[0])
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)
