"""Images as arrays and files: :mod:`.io` (EXR and PNG in and out, ``as_image``, the sRGB transfer),
:mod:`.display` (exposure and tone curves: how radiance becomes a picture), :mod:`.plots` (matplotlib
figures written atomically: error maps, ladders, convergence plots).

Layer: the lowest of ``compare``; it imports only the plugins' helpers (``local_shading``).
"""

__all__: list = []
