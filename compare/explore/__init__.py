"""``lightgap explore``: a local web app that shows local and global illumination of one scene side by
side, live, while its parameters move (:mod:`.session` renders, :mod:`.app` serves, :mod:`.cli` starts)."""

__all__: list = []
