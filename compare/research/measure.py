"""One scene of a research report measured: the reference, then each method, repeated.

Every number comes from :func:`compare.studies.comparison.measure` — the function ``lightgap
compare`` measures with — on a :class:`compare.studies.comparison.Plan` of one method: so a table
cell at ``--repeats 1`` is exactly what ``lightgap compare SCENE --methods M --spp N
--reference R`` prints. Repeat ``r`` renders with seed ``seed + r`` against the one
reference (seed ``seed``).

Two ± per metric, kept apart (:class:`Cell`):

- ``plus_minus_reference``: half the spread of the metric against the reference's two
  independent halves (compare's ±), averaged over the repeats;
- ``plus_minus_repeats``: the standard error of the mean over the repeats, s/√N (0 with
  one repeat).

The table's single ``plus_minus`` is both added in quadrature; the value is the mean over
the repeats. A row already measured from the same renders is read from the report's memo
(:mod:`compare.research.memo`) instead of measured again: the same numbers, without the cost.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine.reference import reference
from ..studies import analysis, comparison, light_paths
from . import calibrate as calibrate_mod, memo as memo_mod

__all__ = ["Cell", "combine", "measure_method", "measure_scene", "Measured", "SceneResult"]


@dataclasses.dataclass
class Cell:
    """One metric of one method on one scene."""
    value: float
    plus_minus_reference: float
    plus_minus_repeats: float
    undefined: str | None = None

    @property
    def plus_minus(self) -> float:
        return math.hypot(self.plus_minus_reference, self.plus_minus_repeats)


@dataclasses.dataclass
class Measured:
    """One method on one scene: its renders (one per repeat), its rows, its cells."""
    method: object                   # compare.engine.methods.Method
    spp: int
    seconds: float                   # mean render time over the repeats
    renders: list
    rows: list                       # comparison.Row per repeat
    cells: dict                      # metric -> Cell
    calibration: calibrate_mod.Calibration | None = None
    memo_keys: list = dataclasses.field(default_factory=list)   # per repeat, None where not memoised
    flip_map: np.ndarray | None = None    # the first repeat's FLIP map as measured (None: read from the memo)


@dataclasses.dataclass
class SceneResult:
    scene: object                    # plan.Scene
    reference: object                # compare.engine.reference.Reference
    noise: dict
    measured: list                   # Measured, in the plan's method order
    failed: dict = dataclasses.field(default_factory=dict)   # method label -> why it failed
    light_paths: dict = dataclasses.field(default_factory=dict)   # with --classes: label -> light_paths.Split


def combine(rows, metrics) -> dict:
    """The cells of one method from its rows over the repeats (see the module doc)."""
    cells = {}
    for name in metrics:
        why = next((r.undefined[name] for r in rows if name in r.undefined), None)
        values = np.array([r.values[name] for r in rows], dtype=np.float64)
        spread = [r.uncertainty.get(name, math.nan) for r in rows]
        ref_pm = float(np.mean(spread)) if all(math.isfinite(s) for s in spread) else math.nan
        n = len(rows)
        rep_pm = float(np.std(values, ddof=1) / math.sqrt(n)) if n > 1 and np.all(np.isfinite(values)) else 0.0
        cells[name] = Cell(float(np.mean(values)), ref_pm, rep_pm, why)
    return cells


def measure_method(p, scene, method, store, ref, noise, say, memo=None) -> Measured:
    """``method`` on ``scene`` at the plan's spp, or the equal-time spp when ``p.equal_time``;
    rows and calibrations ``memo`` holds are read, not measured (:mod:`compare.research.memo`)."""
    calibration = None
    spp = p.spp
    if p.equal_time:
        k = None if memo is None else memo_mod.calibration_key(scene.spec, method, p.equal_time, scene.size)
        cached = None if memo is None else memo.get(k, calibrate_mod.Calibration.from_memo)
        if cached is not None:
            calibration = cached
            say(f"{scene.label}: {method.label}: the calibration for {p.equal_time:g} s from memo.json")
        else:
            say(f"{scene.label}: {method.label}: calibrating for {p.equal_time:g} s")
            calibration = calibrate_mod.calibrate(scene.spec, method, p.equal_time, scene.size)
            if memo is not None:
                memo.put(k, calibration.as_dict())
        spp = calibration.spp
    renders, rows, keys, flip_map = [], [], [], None
    for r in range(p.repeats):
        seed = (p.seed + r) % 2 ** 32
        inputs = None if memo is None else \
            memo_mod.render_keys(scene.spec, scene.reference, p.ref_spp, p.seed, method, spp, seed, store.chunk_spp)
        k = None if inputs is None else memo_mod.key("row", inputs, p.metrics, p.epsilon)
        keys.append(k)
        cached = None if memo is None else memo.get(k, lambda d: _row(d, method.label))
        if cached is not None:
            rows.append(cached)
            if r == 0:      # the figures show the first repeat: its image, from the store
                renders.append(store.render(scene.spec, method, spp, seed))
            continue
        one = comparison.Plan(scene.spec, (method,), p.metrics, spp, p.ref_spp, seed, p.epsilon, scene.reference)
        done, (row,), flips = comparison.measure(one, store, ref, noise, lambda m: say(f"{scene.label}: {m}"))
        renders.append(done[method.label])
        if r == 0:
            flip_map = flips.get(method.label)
        rows.append(row)
        if memo is not None:
            memo.put(k, dataclasses.asdict(row))
    seconds = float(np.mean([row.seconds for row in rows]))
    return Measured(method, spp, seconds, renders, rows, combine(rows, p.metrics), calibration, keys, flip_map)


def _row(d: dict, label: str) -> comparison.Row:
    """A Row of method ``label`` back from the memo (JSON wrote NaN and ±inf as strings; float()
    reads them back); ValueError (or KeyError, TypeError) for an entry that is not such a row."""
    if d["method"] != label or isinstance(d["spp"], bool) or not isinstance(d["spp"], int) or d["spp"] < 1:
        raise ValueError(f"not a row of {label} at a whole number of spp")
    seconds = float(d["seconds"])
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ValueError(f"seconds {d['seconds']!r}")
    if not isinstance(d["undefined"], dict) or d["within_reference_noise"] not in (True, False, None):
        raise ValueError("undefined / within_reference_noise")
    return comparison.Row(label, str(d["side"]), d["spp"], seconds,
                          {str(k): float(v) for k, v in d["values"].items()},
                          {str(k): float(v) for k, v in d["uncertainty"].items()}, d["undefined"],
                          d["within_reference_noise"])


def measure_scene(p, scene, store, say, memo=None) -> SceneResult:
    """The reference and every method the scene can be rendered with; a method whose render
    fails is recorded in ``failed`` (the others are still measured)."""
    say(f"{scene.label}: reference {scene.reference.label} at {p.ref_spp} spp (two halves)")
    ref = reference(store, scene.spec, p.ref_spp, p.seed, scene.reference)
    noise = analysis.reference_noise(ref.half_a, ref.half_b)
    result = SceneResult(scene, ref, noise, [], dict(scene.refused))
    with metrics_mod.sharing():      # the reference's and its halves' sRGB and L*a*b*: once for the scene
        for method in p.methods:
            if method.label in scene.refused:
                continue
            try:
                result.measured.append(measure_method(p, scene, method, store, ref, noise, say, memo))
            except InputError as exc:
                result.failed[method.label] = str(exc)
    if getattr(p, "classes", None):
        say(f"{scene.label}: light path classes (lightpaths at {p.ref_spp} spp, two halves)")
        cref = light_paths.class_reference(store, scene.spec, p.ref_spp, p.seed, p.classes)
        result.light_paths = {m.method.label: light_paths.split_missing(m.method.label, cref, ref, m.renders[0].image)
                              for m in result.measured}
    return result
