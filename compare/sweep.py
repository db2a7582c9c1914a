"""Parameter sweeps: a grid of scene parameters → tasks → an executor → one table.

A sweep file (JSON) names a scene, the methods to compare with the path-traced
reference, and a grid of *scene parameters* as ``mi.traverse`` keys::

    {"scene": "cornell-box", "params": {"resolution": 64, "box_specular": 0.1},
     "methods": ["local", "depth:3"], "spp": 16, "ref_spp": 256, "seed": 0,
     "metrics": ["relmse", "flip", "missing_energy"],
     "grid": {"box.exponent": [10, 100, 1000], "white.diffuse_reflectance.value": [0.5, 0.8]}}

Every combination of grid values is one task. A worker loads the scene once and moves
from task to task by changing the values in place through ``mi.traverse`` — parameters
that lightgap's plugins keep opaque — so the render kernels are compiled once per
worker, not once per task. Executors: ``inprocess``, ``process`` (a pool of fresh
processes, which also side-steps Mitsuba's memory growth on repeated scene loads) and
``dask`` (a ``distributed`` cluster: a scheduler address, or a local cluster).
Every task renders with the same seed, so the table does not depend on the executor.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import json
from pathlib import Path

from local_shading.errors import InputError

from . import atomic
from . import metrics as metrics_mod
from . import methods as methods_mod
from .render import SceneSpec, check_seed, check_spp
from .util import json_safe

EXECUTORS = ("inprocess", "process", "dask")
FIELDS = ("scene", "params", "methods", "spp", "ref_spp", "seed", "metrics", "grid")
MAX_TASKS = 10_000


@dataclasses.dataclass(frozen=True)
class Sweep:
    scene: str
    params: dict
    methods: tuple
    spp: int
    ref_spp: int
    seed: int
    metrics: tuple
    grid: dict

    def points(self) -> list[dict]:
        """Every combination of grid values, in a fixed order."""
        keys = list(self.grid)
        return [dict(zip(keys, values)) for values in itertools.product(*(self.grid[k] for k in keys))]

    def as_dict(self) -> dict:
        return {"scene": self.scene, "params": self.params, "methods": list(self.methods), "spp": self.spp,
                "ref_spp": self.ref_spp, "seed": self.seed, "metrics": list(self.metrics), "grid": self.grid}


def parse(spec: dict, where: str = "sweep") -> Sweep:
    """A validated :class:`Sweep` from a dict (the JSON file's content)."""
    if not isinstance(spec, dict):
        raise InputError(f"{where}: expected a JSON object")
    unknown = [k for k in spec if k not in FIELDS]
    if unknown:
        raise InputError(f"{where}: unknown field {', '.join(unknown)} (valid: {', '.join(FIELDS)})")
    if "scene" not in spec or "grid" not in spec:
        raise InputError(f"{where}: needs at least 'scene' and 'grid'")
    params = spec.get("params", {})
    if not isinstance(params, dict):
        raise InputError(f"{where}: 'params' must be an object of scene parameters")
    SceneSpec.of(spec["scene"], **params)                     # validates scene and parameters
    methods = [m.label for m in methods_mod.parse_list(spec.get("methods", ["local"]))]
    grid = spec["grid"]
    if not isinstance(grid, dict) or not grid:
        raise InputError(f"{where}: 'grid' must be a non-empty object of parameter: [values]")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"{where}: grid '{key}' must be a non-empty list of values")
        for v in values:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) or (
                isinstance(v, list) and len(v) == 3 and all(isinstance(c, (int, float)) for c in v))
            if not ok:
                raise InputError(f"{where}: grid '{key}' holds {v!r}; values are numbers or [r, g, b]")
    count = 1
    for values in grid.values():
        count *= len(values)
    if count > MAX_TASKS:
        raise InputError(f"{where}: {count} grid points is more than {MAX_TASKS}")
    return Sweep(spec["scene"], params, tuple(methods), check_spp(spec.get("spp", 16)),
                 check_spp(spec.get("ref_spp", 256)), check_seed(spec.get("seed", 0)),
                 tuple(metrics_mod.parse_names(spec.get("metrics", list(metrics_mod.DEFAULT_METRICS)))),
                 {k: list(v) for k, v in grid.items()})


def load(path) -> Sweep:
    """Read and validate a sweep file."""
    path = Path(path)
    try:
        spec = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    return parse(spec, str(path))


def check_keys(sweep: Sweep) -> None:
    """Fail before any work starts if a grid key is not a parameter of the loaded scene."""
    import mitsuba as mi
    from .render import load_scene
    params = mi.traverse(load_scene(SceneSpec.of(sweep.scene, **sweep.params)))
    for key in sweep.grid:
        if key not in params:
            close = [k for k in params.keys() if k.split(".")[0] == key.split(".")[0]][:6]
            raise InputError(f"sweep: the scene has no parameter '{key}'"
                             + (f" (similar: {', '.join(close)})" if close else ""))


def _set(params, key, value):
    import mitsuba as mi
    current = params[key]
    kind = type(current)
    if isinstance(value, list):
        params[key] = kind(*value)
    elif "Color" in kind.__name__ or "Vector" in kind.__name__ or "Point" in kind.__name__:
        params[key] = kind(value, value, value)
    else:
        params[key] = kind(value) if kind is not mi.Float else mi.Float(value)


def run_points(sweep_dict: dict, indexed_points: list, progress=None) -> list[dict]:
    """Render and measure the given (index, point) tasks in this process; returns their rows.

    Loads the scene once, then changes it in place for each task."""
    import local_shading  # noqa: F401  (backend and plugins, also in a fresh worker process)
    import mitsuba as mi
    from .render import load_scene, render_loaded
    sweep = parse(sweep_dict)
    spec = SceneSpec.of(sweep.scene, **sweep.params)
    scene = load_scene(spec)
    params = mi.traverse(scene)
    original = {key: type(params[key])(params[key]) for key in sweep.grid if key in params}
    rows = []
    try:
        for index, point in indexed_points:
            for key, value in point.items():
                _set(params, key, value)
            params.update()
            reference = render_loaded(scene, spec, "path", sweep.ref_spp, sweep.seed + 1_000_003).image
            for label in sweep.methods:
                result = render_loaded(scene, spec, label, sweep.spp, sweep.seed)
                values = metrics_mod.compute(reference, result.image, sweep.metrics)
                rows.append({"task": index, **{k: point[k] for k in sweep.grid}, "method": label,
                             "spp": sweep.spp, "seconds": result.seconds,
                             **values})
            if progress:
                progress(1)
    finally:
        for key, value in original.items():      # the cached scene goes back as it was
            params[key] = value
        params.update()
    return rows


def _chunks(items, count):
    return [items[i::count] for i in range(count) if items[i::count]]


def run(sweep: Sweep, executor: str = "inprocess", workers: int = 2, scheduler: str | None = None,
        progress: bool = False) -> list[dict]:
    """Run every task of ``sweep`` on ``executor``; rows sorted by task then method."""
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor '{executor}' (valid: {', '.join(EXECUTORS)})")
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a positive whole number, got {workers!r}")
    check_keys(sweep)
    tasks = list(enumerate(sweep.points()))
    spec = sweep.as_dict()
    if executor == "inprocess":
        from tqdm import tqdm
        with tqdm(total=len(tasks), disable=not progress, unit="task", desc="sweep") as bar:
            rows = run_points(spec, tasks, bar.update)
    elif executor == "process":
        import concurrent.futures
        import multiprocessing
        context = multiprocessing.get_context("spawn")     # fresh interpreters: drjit is not fork-safe
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(run_points, spec, chunk) for chunk in _chunks(tasks, workers)]
            rows = [row for f in futures for row in f.result()]
    else:
        rows = _run_dask(spec, tasks, workers, scheduler)
    order = {m: i for i, m in enumerate(sweep.methods)}
    return sorted(rows, key=lambda r: (r["task"], order[r["method"]]))


def _run_dask(spec, tasks, workers, scheduler):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("the dask executor needs dask and distributed: "
                         "`.venv/bin/pip install 'lightgap[cluster]'`") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(run_points, [spec] * workers, _chunks(tasks, workers), pure=False)
        return [row for part in client.gather(futures) for row in part]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_table(rows: list[dict], path) -> Path:
    """Write rows as CSV (``.csv``) or JSON (anything else), atomically."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: json.dumps(v) if isinstance(v, list) else v for k, v in row.items()})
        text = buffer.getvalue()
    else:
        text = json.dumps(json_safe(rows), indent=1)
    with atomic.open_text(path) as f:
        f.write(text)
    return path
