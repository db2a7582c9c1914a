"""The ``lightgap`` command line: :mod:`.lightgap` (the parser, exit codes, dispatch) and one module
per subcommand that has its own (:mod:`.report`, :mod:`.research`, :mod:`.explore`).

Layer: the top; nothing imports it but ``compare/__main__.py`` and the ``lightgap`` script
(``pyproject.toml``: ``compare.cli:main``).
"""

from .lightgap import main

__all__ = ["main"]
