"""Studies built on the engine and the metrics: :mod:`.comparison` (``lightgap compare``: methods
against a reference, tables and maps), :mod:`.analysis` (noise, fits, bounce ladders, convergence),
:mod:`.spectral`, :mod:`.fog_fit`, :mod:`.radiosity_curve`, :mod:`.parameter_figures`.

Layer: above engine, image and metrics; below the pages that show them (lecture, research, sweep,
explore) and the command line.
"""

__all__: list = []
