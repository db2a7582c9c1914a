"""The layout's rules (docs/DESIGN.md, "Layout"), checked by walking every import with ``ast``.

An edge ``a -> b`` is any ``import``/``from ... import`` in module ``a`` (at module level or inside a
function: both run some day) that names module ``b`` of this repository, or a name defined in ``b``.
Each failure names the offending file pair.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("compare", "local_shading", "global_shading", "mitsuba_scenes")
PLUGINS = ("local_shading", "global_shading")
CORE = ("compare.engine", "compare.image", "compare.metrics")
ABOVE_CORE = ("compare.sweep", "compare.lecture", "compare.research", "compare.explore", "compare.pages",
              "compare.cli")
CLI_MAY_BE_IMPORTED_BY = ("compare.__main__",)
# the packages whose every module states its public names in __all__ (radiosity and bdpt: being rewritten)
PUBLIC = ("compare", "local_shading", "mitsuba_scenes", "global_shading.lightpaths")
# what `import compare.cli` (and so `lightgap --help`) must not load (issue 29); scipy.sparse comes with
# global_shading, which compare imports when one of its methods is first asked for
HEAVY = ("matplotlib", "colour", "starlette", "dask", "moderngl", "flip_evaluator", "skimage", "scipy.sparse",
         "global_shading")
# what `import compare`, `import compare.cli`, `lightgap --help` and `lightgap scenes` must not load either: the
# renderer (about half a second with its variant) and numpy; a command that renders imports them (issue 29)
RENDERER = ("mitsuba", "drjit", "numpy", "local_shading", "mitsuba_scenes")
# the subcommands with a module of their own: `lightgap scenes` or `--help` imports none of their packages
SUBCOMMAND_PACKAGES = ("compare.lecture", "compare.research", "compare.sweep", "compare.explore", "compare.pages")


def _module_name(path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    package = parts[-1] == "__init__"
    return ".".join(parts[:-1] if package else parts), package


def _modules() -> dict:
    found = {}
    for top in PACKAGES:
        for path in sorted((ROOT / top).rglob("*.py")):
            name, package = _module_name(path)
            found[name] = (path, package)
    return found


MODULES = _modules()


def _base(module: str, package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    parts = module.split(".") if package else module.split(".")[:-1]
    parts = parts[:len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def _targets(module: str, package: bool, node) -> set:
    """The repository's modules that ``node`` imports (``from pkg import sub`` names ``pkg.sub``)."""
    if isinstance(node, ast.Import):
        names = {alias.name for alias in node.names}
    else:
        base = _base(module, package, node)
        names = {base} | {f"{base}.{alias.name}" for alias in node.names}
    out = set()
    for name in names:
        while name and name not in MODULES:        # `import a.b.c` of a name inside a module: its module
            name = name.rpartition(".")[0]
        if name and name != module:
            out.add(name)
    return out


def _edges() -> dict:
    """``{module: {imported module: line}}`` over every import of every module."""
    edges = {}
    for module, (path, package) in MODULES.items():
        out = edges.setdefault(module, {})
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _targets(module, package, node):
                    out.setdefault(target, node.lineno)
    return edges


EDGES = _edges()


def _file(module: str) -> str:
    return str(MODULES[module][0].relative_to(ROOT))


def _within(module: str, packages) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)


def _pair(a: str, b: str) -> str:
    return f"{_file(a)}:{EDGES[a][b]} imports {_file(b)}"


def _parents(module: str) -> set:
    """A module's packages, which Python imports first: never a cycle of their own making."""
    parts = module.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def test_there_is_no_import_cycle():
    # Tarjan's strongly connected components; an import of one's own package is not an edge
    # (the package's __init__ runs first, whatever the child imports)
    graph = {m: {t for t in ts if t not in _parents(m)} for m, ts in EDGES.items()}
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph)))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    messages = []
    for component in cycles:
        inside = set(component)
        messages.append("; ".join(_pair(a, b) for a in component for b in sorted(graph[a] & inside)))
    assert not messages, "import cycles:\n" + "\n".join(messages)


def test_engine_image_and_metrics_import_nothing_built_on_them():
    bad = [_pair(a, b) for a, targets in EDGES.items() if _within(a, CORE)
           for b in targets if _within(b, ABOVE_CORE)]
    assert not bad, "\n".join(bad)


def test_the_command_line_is_imported_by_nothing():
    bad = [_pair(a, b) for a, targets in EDGES.items()
           if not _within(a, ("compare.cli",)) and a not in CLI_MAY_BE_IMPORTED_BY
           for b in targets if _within(b, ("compare.cli",))]
    assert not bad, "\n".join(bad)


def test_the_plugins_import_neither_compare_nor_the_scenes():
    bad = [_pair(a, b) for a, targets in EDGES.items() if _within(a, PLUGINS)
           for b in targets if _within(b, ("compare", "mitsuba_scenes"))]
    assert not bad, "\n".join(bad)


def test_the_rules_see_the_imports_they_check():
    # the walk itself: `from pkg import module` names the module, and an import inside a function body
    # is an edge (engine/live_scene.py imports local_shading only in the function a fresh process runs)
    assert "compare.studies.comparison" in EDGES["compare.cli.commands"]
    assert "compare.cli.lightgap" in EDGES["compare.cli"]
    assert "local_shading.raster.scene_data" in EDGES["local_shading.raster.integrator"]
    source = MODULES["compare.engine.live_scene"][0].read_text(encoding="utf-8")
    assert "\nimport local_shading" not in source and "    import local_shading" in source
    assert "local_shading" in EDGES["compare.engine.live_scene"]


@pytest.mark.parametrize("module", ["compare", "compare.cli"])
def test_the_command_line_loads_no_heavy_dependency(module):
    code = f"import sys, {module}; print(' '.join(m for m in {HEAVY + RENDERER!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [], f"`import {module}` loads {out.stdout.strip()}"


@pytest.mark.parametrize("argv", [["scenes"], ["--help"], ["scenes", "why-red"]])
def test_a_light_command_imports_no_other_subcommand(argv):
    """`lightgap scenes` (and --help) runs without importing the lecture, research, sweep or explore packages, nor
    Mitsuba or numpy (the scenes are described from mitsuba_scenes/data/scenes.json)."""
    code = (f"import sys, contextlib, io\nfrom compare.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()):\n    try:\n        code = main({argv!r})\n"
            f"    except SystemExit as exc:\n        code = exc.code\n"
            f"print(code, ' '.join(m for m in {HEAVY + RENDERER + SUBCOMMAND_PACKAGES!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    code, *loaded = out.stdout.split()
    assert code == "0" and loaded == [], f"`lightgap {' '.join(argv)}` loads {' '.join(loaded)}"


def test_every_public_module_states_its_names():
    import importlib
    missing, unknown = [], []
    for module in sorted(MODULES):
        if not _within(module, PUBLIC) or module.endswith("__main__"):
            continue
        loaded = importlib.import_module(module)
        names = getattr(loaded, "__all__", None)
        if names is None:
            missing.append(_file(module))
            continue
        unknown += [f"{_file(module)}: {name}" for name in names if not hasattr(loaded, name)]
    assert not missing, "no __all__: " + ", ".join(missing)
    assert not unknown, "__all__ names what the module does not define: " + "; ".join(unknown)
