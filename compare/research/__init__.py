"""Comparison reports on a researcher's own scenes: any scenes × any methods against one reference.

``lightgap research --scenes my.xml,cornell-box --methods local,whitted,bdpt --reference path`` (the
research page; the lecture's page is :mod:`compare.lecture.report`). One concept per module:

- :mod:`.plan`: every input checked, every scene loaded or its failure recorded;
- :mod:`.calibrate`: ``--equal-time S``: the spp that fills S seconds, measured;
- :mod:`.measure`: reference, each method, repeats — through :func:`compare.studies.comparison.measure`;
- :mod:`.insets`: the zoom crop (given or where the error is largest), nearest-neighbour magnified;
- :mod:`.figures`: images, insets, error maps, the PDF + PNG grid;
- :mod:`.tables`: tidy rows, summary across scenes, tables.csv / tables.json / table.tex;
- :mod:`.provenance`: scene hashes, methods, spp, seeds, machine, versions, the command;
- :mod:`.page`: ``index.html``; :mod:`.build`: all of it in order (:func:`write`).

The ``research`` subcommand is :mod:`compare.cli.research`.
"""

from .build import Report, write

__all__ = ["Report", "write"]
