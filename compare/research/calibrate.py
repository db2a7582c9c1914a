"""Equal time: the spp that fills S seconds with one method on this machine, measured.

A method's time is modelled as ``t(n) = a + b·n`` for ``n`` spp: ``a`` the fixed cost of a
render (the kernel's launch, a radiosity solve), ``b`` the seconds per sample per pixel.
:func:`calibrate` renders a warm-up (it compiles the kernels, so compile time is not
counted), then the method at 1, 4, 16, ... spp (each timed twice, the shorter kept: a busy
machine stalls single renders) until a render takes ``CALIBRATION_S`` (or
a quarter of the equal time, if shorter), and fits the line through the last two points. The
equal-time spp is ``(S − a) / b``, at least 1 and at most ``MAX_SAMPLES`` samples in one
render (Mitsuba renders all samples of a call in one wavefront, in memory). Calibration
renders are not cached: they measure the machine now. The result is kept in the report's
memo (:func:`compare.research.memo.calibration_key`: scene, method, S, film size and this
machine), so a re-run into the same folder on the same machine reuses it (``reused``) and
renders nothing to calibrate; another folder, machine or S calibrates again.
"""

from __future__ import annotations

import dataclasses
import math

from ..engine.render import MAX_SPP, SceneSpec, load_scene, render_loaded

__all__ = ["calibrate", "Calibration", "CALIBRATION_S", "CALIBRATION_SEED", "fit", "GROWTH", "MAX_SAMPLES",
           "TIMINGS"]

CALIBRATION_S = 0.25           # a calibration render long enough for the clock, short beside S
MAX_SAMPLES = 1 << 23          # pixels × spp of one render: ~8 M lanes, a few GB at most
GROWTH = 4
TIMINGS = 2                    # renders per calibration point; the shortest counts
CALIBRATION_SEED = 2_000_003   # never a test render's or the reference's seed


@dataclasses.dataclass(frozen=True)
class Calibration:
    """What the calibration measured for one method on one scene, and the spp it chose."""
    method: str
    spp: int                    # the equal-time spp
    seconds_per_spp: float      # b
    overhead_s: float           # a
    points: tuple               # ((spp, seconds), ...) of the calibration renders
    capped: bool                # spp was limited by MAX_SAMPLES (or MAX_SPP), not by the time
    reused: bool = False        # read from the report's memo (measured by an earlier run), not measured now

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_memo(cls, d: dict) -> "Calibration":
        """A calibration an earlier run stored (:meth:`as_dict`), marked ``reused``; ValueError (or
        KeyError, TypeError) when ``d`` is not one: spp outside 1..MAX_SPP, a time not finite or negative."""
        spp = d["spp"]
        if isinstance(spp, bool) or not isinstance(spp, int) or not 1 <= spp <= MAX_SPP:
            raise ValueError(f"spp {spp!r} is not a whole number in 1..{MAX_SPP}")
        times = [float(d["seconds_per_spp"]), float(d["overhead_s"])]
        points = tuple((int(n), float(t)) for n, t in d["points"])
        if not all(math.isfinite(t) and t >= 0 for t in times + [t for _, t in points]):
            raise ValueError("a calibration time is not a finite, non-negative number of seconds")
        if not isinstance(d["capped"], bool):
            raise ValueError(f"capped {d['capped']!r} is not true or false")
        return cls(str(d["method"]), spp, times[0], times[1], points, d["capped"], True)


def fit(points) -> tuple[float, float]:
    """(a, b) of ``t = a + b·n`` through the last two (n, t) points; b falls back to t/n (a = 0)
    when the two times do not grow (timer noise on a busy machine).

    >>> fit([(1, 0.2), (4, 0.5)])
    (0.1, 0.1)
    """
    (n1, t1), (n2, t2) = points[-2], points[-1]
    b = (t2 - t1) / (n2 - n1)
    if b <= 0:
        return 0.0, t2 / n2
    return max(0.0, t1 - b * n1), b


def calibrate(spec: SceneSpec, method, seconds: float, size: tuple) -> Calibration:
    """The spp of ``method`` on ``spec`` (``size``: (width, height)) that fills ``seconds``."""
    mi_scene = load_scene(spec)
    pixels = size[0] * size[1]
    most = max(1, min(MAX_SPP, MAX_SAMPLES // pixels))
    render_loaded(mi_scene, spec, method, 1, CALIBRATION_SEED)       # warm-up: compiles the kernels
    target = min(CALIBRATION_S, seconds / 4.0)
    points, n = [], 1
    while True:
        # the shorter of two: a render the machine's other work stalled says nothing of the method
        took = min(render_loaded(mi_scene, spec, method, n, CALIBRATION_SEED).seconds for _ in range(TIMINGS))
        points.append((n, took))
        if (took >= target and len(points) >= 2) or n >= most:
            break
        n = min(most, n * GROWTH)
    if len(points) < 2:
        points.insert(0, (0, 0.0))
    a, b = fit(points)
    wanted = (seconds - a) / b if b > 0 else most
    spp = int(max(1, min(most, wanted)))
    label = getattr(method, "label", str(method))
    return Calibration(label, spp, b, a, tuple(points), wanted > most)
