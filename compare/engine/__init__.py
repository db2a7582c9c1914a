"""The comparison engine: a method (:mod:`.methods`), one render of a scene with it (:mod:`.render`,
:mod:`.scenefiles`), the render cache (:mod:`.store`), the path-traced reference (:mod:`.reference`),
and one scene kept loaded and moved in place (:mod:`.live_scene`: the sweep's and the explorer's worker).

Layer: the engine imports :mod:`compare.image`, :mod:`compare.metrics` and the plugins, never the
packages built on it (sweep, lecture, research, explore, pages, cli). This ``__init__`` imports nothing,
so that ``compare.engine.util`` costs no render machinery.
"""

__all__: list = []
