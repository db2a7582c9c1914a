"""A non-editable install ships every package and every data file the code reads at run time.

Checked on pyproject.toml's ``[tool.setuptools]`` table without building a wheel, by setuptools' own
rules: ``packages.find`` yields each directory whose chain of parents all hold an ``__init__.py`` and
whose dotted name matches an ``include`` pattern (``fnmatch``) and no ``exclude`` one; ``package-data``
globs are relative to their package's directory. A directory with Python files but no ``__init__.py``
would be left out of the wheel, and so would a template, a static file or a mesh that no glob names.
"""

from __future__ import annotations

import fnmatch
import glob
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:                                       # Python 3.10: the same parser, as a package
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("compare", "local_shading", "global_shading", "mitsuba_scenes")
SKIPPED = ("__pycache__",)                  # written by Python, never shipped


def _setuptools(config: dict) -> dict:
    return config.get("tool", {}).get("setuptools", {})


def _walk():
    """Every directory under the packages (caches left out), parents before children."""
    for top in PACKAGES:
        yield ROOT / top
        for path in sorted((ROOT / top).rglob("*")):
            if path.is_dir() and not any(part in SKIPPED for part in path.relative_to(ROOT).parts):
                yield path


def found_packages(config: dict) -> set:
    """The dotted names ``packages.find`` yields for ``config`` (a parsed pyproject)."""
    find = _setuptools(config).get("packages", {}).get("find", {})
    include, exclude = find.get("include", ["*"]), find.get("exclude", [])
    chained, found = set(), set()
    for path in _walk():
        name = ".".join(path.relative_to(ROOT).parts)
        parent = name.rpartition(".")[0]
        if (path / "__init__.py").is_file() and (not parent or parent in chained):
            chained.add(name)
            if any(fnmatch.fnmatchcase(name, p) for p in include) and \
                    not any(fnmatch.fnmatchcase(name, p) for p in exclude):
                found.add(name)
    return found


def shipped_data(config: dict, packages: set) -> set:
    """The data files (paths relative to the repository) that ``package-data`` puts in the wheel."""
    shipped = set()
    for package, patterns in _setuptools(config).get("package-data", {}).items():
        for name in packages if package == "*" else [package] if package in packages else []:
            folder = ROOT.joinpath(*name.split("."))
            for pattern in patterns:
                for hit in glob.glob(str(folder / pattern), recursive=True):
                    if Path(hit).is_file():
                        shipped.add(Path(hit).relative_to(ROOT).as_posix())
    return shipped


def unshipped(config: dict) -> list[str]:
    """What a wheel built from ``config`` would leave out: Python folders and data files, by path."""
    packages = found_packages(config)
    shipped = shipped_data(config, packages)
    missing = []
    for path in _walk():
        files = [f for f in path.iterdir() if f.is_file() and not f.name.endswith((".pyc", ".pyo"))]
        name = ".".join(path.relative_to(ROOT).parts)
        if any(f.suffix == ".py" for f in files) and name not in packages:
            missing.append(f"{path.relative_to(ROOT).as_posix()}/ (Python files, not a package found)")
        for f in files:
            rel = f.relative_to(ROOT).as_posix()
            if f.suffix != ".py" and rel not in shipped:
                missing.append(f"{rel} (no package-data glob names it)")
    return missing


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_the_wheel_ships_every_package_and_data_file():
    missing = unshipped(_pyproject())
    assert not missing, "left out of a non-editable install (fix pyproject's [tool.setuptools]):\n" + \
        "\n".join(missing)


def test_every_top_level_package_and_subpackage_is_found():
    packages = found_packages(_pyproject())
    assert set(PACKAGES) <= packages
    assert {"compare.engine", "compare.explore", "compare.pages", "global_shading.bdpt",
            "global_shading.radiosity", "local_shading.raster"} <= packages


def test_the_check_sees_what_a_config_leaves_out():
    # the guard itself: without package-data the templates, static files and meshes are named; with
    # an include that misses global_shading, its folders are
    config = _pyproject()
    config["tool"]["setuptools"].pop("package-data")
    missing = "\n".join(unshipped(config))
    for expected in ("compare/pages/templates/lecture.html", "compare/explore/static/index.html",
                     "mitsuba_scenes/data/uv_sphere_12.obj"):
        assert expected in missing
    config = _pyproject()
    config["tool"]["setuptools"]["packages"]["find"]["include"] = ["local_shading*", "compare*", "mitsuba_scenes*"]
    missing = unshipped(config)
    assert "global_shading/ (Python files, not a package found)" in missing
    assert "global_shading/bdpt/ (Python files, not a package found)" in missing
