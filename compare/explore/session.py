"""The explorer's rendering state, without any web: views, one loaded scene per name, progressive frames.

A *view* is what the page shows: a scene with its parameters, two methods (pane A and pane B),
and a display (exposure, tone curve). :func:`parse_view` checks one, as it arrives from a
browser, and refuses a bad one with one line (:class:`~local_shading.errors.InputError`).

Every scene name has one :class:`SceneSlot`: a sweep :class:`~compare.sweep_worker.Worker`
that keeps the scene loaded and changes it in place through ``mi.traverse`` when only
traversable values moved (no kernel is compiled again), and a lock, so that renders of one
scene are serialised and two browser tabs never set each other's values mid-render.

:class:`Progressive` is the accumulating side of a pane: frames of :data:`FRAME_SPP` samples
with seeds 0, 1, 2, …, their running mean, and the means of the even and the odd frames —
two independent halves, from which each metric gets its ± (:func:`compare.analysis.plus_minus`).
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np

from local_shading.errors import InputError

FRAME_SPP = 4                 # samples per progressive frame
MAX_GLOBAL_SPP = 1024         # a global pane stops accumulating here
LOCAL_SPP = 16                # a local-side pane renders once, at this many samples (antialiasing)
METRICS = ("missing_energy", "relmse", "flip")
LIVE_METRICS = ("missing_energy", "relmse")   # after every measured frame: milliseconds
# HDR-FLIP costs about a second at 256² (per exposure of the reference's range, three times for its ±):
# measured only at these path spp and when the accumulation stops, so the path keeps sharpening
FLIP_AT_SPP = (64, 256)
EPSILON = 0.01                # relMSE's ε, as compare's default
DEFAULT_METHODS = ("local", "path")
MAX_MESSAGE = 64 * 1024       # bytes of one JSON view; a view is a few hundred


@dataclasses.dataclass(frozen=True)
class View:
    """One checked view: scene spec, the two panes' methods, the display, and the raw JSON params."""
    spec: "object"            # compare.render.SceneSpec
    methods: tuple            # (Method, Method)
    display: "object"         # compare.display.Display
    spp: int = LOCAL_SPP
    max_spp: int = MAX_GLOBAL_SPP

    @property
    def scene(self) -> str:
        return self.spec.name

    @property
    def params(self) -> dict:
        return dict(self.spec.params)


def parse_view(data) -> View:
    """A :class:`View` from the page's JSON object ``{scene, params, methods, exposure, tonemap}``.

    Unknown scenes and parameters, out-of-range values and methods that cannot render the scene
    are refused with one line; missing fields take their defaults."""
    import mitsuba_scenes
    from .. import display, methods as methods_mod
    from ..render import SceneSpec, check_spp
    if not isinstance(data, dict):
        raise InputError(f"a view must be a JSON object, got {type(data).__name__}")
    known = {"type", "scene", "params", "methods", "exposure", "tonemap", "spp", "max_spp"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"unknown view field {', '.join(map(repr, unknown))} (valid: {', '.join(sorted(known))})")
    scene = data.get("scene")
    if not isinstance(scene, str) or scene not in mitsuba_scenes.names():
        raise InputError(f"unknown scene {scene!r} (valid: {', '.join(mitsuba_scenes.names())})")
    params = data.get("params", {})
    if not isinstance(params, dict):
        raise InputError(f"params must be a JSON object of scene parameters, got {type(params).__name__}")
    spec = SceneSpec.of(scene, **params)                     # unknown names and ranges: one line
    labels = data.get("methods", list(DEFAULT_METHODS))
    if not isinstance(labels, list) or len(labels) != 2 or not all(isinstance(m, str) for m in labels):
        raise InputError(f"methods must be a list of two method texts (pane A, pane B), got {labels!r}")
    methods = tuple(methods_mod.parse(m.strip()) for m in labels)
    shown = display.Display(*display.check(data.get("exposure", 0.0), data.get("tonemap", "clip")))
    spp = check_spp(data.get("spp", LOCAL_SPP))
    max_spp = check_spp(data.get("max_spp", MAX_GLOBAL_SPP))
    if spp > MAX_GLOBAL_SPP or max_spp > MAX_GLOBAL_SPP:
        raise InputError(f"spp and max_spp must be at most {MAX_GLOBAL_SPP} in the explorer")
    return View(spec, methods, shown, spp, max_spp)


@dataclasses.dataclass
class Frame:
    """One rendered image of a pane, with what it cost."""
    image: np.ndarray
    method: str
    spp: int
    seconds: float
    rebuilt: bool
    kernels: int


class SceneSlot:
    """One scene name's loaded scene (a sweep Worker) and the lock that serialises its renders."""

    def __init__(self, name: str):
        from ..sweep_worker import Worker
        self.name = name
        self.worker = Worker()
        self.lock = threading.Lock()

    def render(self, view: View, method, spp: int, seed: int, cancelled: threading.Event | None = None):
        """Render ``method`` on the view's scene (set in place when only traversable values changed).

        Returns a :class:`Frame`, or None when ``cancelled`` was set before the render could start
        (a newer view replaced this one while it waited for the lock)."""
        import drjit as dr
        from ..render import render_loaded
        from ..sweep_plan import Task, classify
        task = Task(0, 0, 0, view.scene, view.params, {}, {}, {}, seed)
        with self.lock:
            if cancelled is not None and cancelled.is_set():
                return None
            start = time.perf_counter()
            classify([task], methods=[method.label])          # structure / in-place values; checks the method
            before = self.worker.rebuilds
            with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
                dr.kernel_history()                             # start from an empty history
                scene = self.worker.scene_for(task)
                result = render_loaded(scene, view.spec, method, spp, seed)
                history = dr.kernel_history()
            kernels = sum(1 for k in history if k["type"] == dr.KernelType.JIT
                          and (not k.get("cache_hit") or k.get("cache_disk")))
            return Frame(result.image, method.label, spp, time.perf_counter() - start,
                         self.worker.rebuilds > before, kernels)


class Slots:
    """The slots of every scene name, made on first use."""

    def __init__(self):
        self._slots: dict[str, SceneSlot] = {}
        self._guard = threading.Lock()

    def __getitem__(self, name: str) -> SceneSlot:
        with self._guard:
            if name not in self._slots:
                self._slots[name] = SceneSlot(name)
            return self._slots[name]


class Progressive:
    """The running mean of a global pane's frames and its even / odd halves."""

    def __init__(self):
        self.total = self.even = self.odd = None
        self.frames = 0
        self.n_even = self.n_odd = 0

    def add(self, image: np.ndarray) -> None:
        x = image.astype(np.float64)
        if self.total is None:
            self.total, self.even, self.odd = np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)
        self.total += x
        if self.frames % 2 == 0:
            self.even += x
            self.n_even += 1
        else:
            self.odd += x
            self.n_odd += 1
        self.frames += 1

    @property
    def mean(self) -> np.ndarray:
        return (self.total / self.frames).astype(np.float32)

    def halves(self):
        """(mean of even frames, mean of odd frames), or None before there are two frames."""
        if self.n_odd == 0:
            return None
        return (self.even / self.n_even).astype(np.float32), (self.odd / self.n_odd).astype(np.float32)


def numbers(test: np.ndarray, reference: np.ndarray, halves=None, names=METRICS) -> tuple[dict, dict]:
    """({metric: value}, {metric: ±}) of ``test`` against ``reference``; ± needs the reference's
    two halves (else empty). Undefined values (an all-black reference) become None."""
    from .. import metrics as metrics_mod
    from ..analysis import plus_minus
    values = metrics_mod.compute(reference, test, list(names), epsilon=EPSILON)
    spread = plus_minus(test, *halves, list(names), EPSILON) if halves else {}
    return {k: _finite(v) for k, v in values.items()}, {k: _finite(v) for k, v in spread.items()}


def _finite(v):
    v = float(v)
    return v if np.isfinite(v) else None


def encode_png(image: np.ndarray, shown) -> bytes:
    """The picture the page shows: :func:`compare.display.encode` → uint8 → PNG bytes (Pillow)."""
    import io
    from PIL import Image
    out = io.BytesIO()
    Image.fromarray(to_uint8(image, shown), "RGB").save(out, format="PNG")
    return out.getvalue()


def to_uint8(image: np.ndarray, shown) -> np.ndarray:
    """The uint8 pixels :func:`encode_png` writes (the tests' oracle uses this conversion)."""
    from ..images import PNG_LEVELS
    from .. import display
    return (display.encode(image, shown) * PNG_LEVELS + 0.5).astype(np.uint8)


def command_line(view: View, ref_spp: int | None = None) -> str:
    """A ``lightgap compare`` command that renders this view's scene and methods again: the scene
    parameters that differ from their defaults, both methods, and (``ref_spp``) the reference's spp."""
    import shlex
    defaults = _defaults(view.scene)
    parts = ["lightgap", "compare", view.scene]
    for key, value in sorted(view.params.items()):
        if defaults.get(key) == value:
            continue
        if key == "resolution":
            w, h = value
            parts += ["--res", str(w) if w == h else f"{w}x{h}"]
        else:
            parts += ["--set", f"{key}={value}"]
    parts += ["--methods", ",".join(m.label for m in view.methods), "--spp", str(view.spp)]
    if ref_spp:
        parts += ["--ref-spp", str(ref_spp)]
    parts += ["--exposure", f"{view.display.exposure:g}", "--tonemap", view.display.tonemap]
    return " ".join(shlex.quote(p) for p in parts)


def _defaults(scene: str) -> dict:
    """The scene's parameters at their defaults, as a SceneSpec stores them."""
    from ..render import SceneSpec
    return dict(SceneSpec.of(scene).params)


class ViewRun:
    """The work of one view, one render at a time: :meth:`step` renders the next frame and returns
    the messages the page gets for it (``None`` once every pane is done).

    Local-side panes render once at ``view.spp``; global-side panes accumulate frames of
    :data:`FRAME_SPP` (seeds 0, 1, 2, …) up to ``view.max_spp``. The numbers compare pane A
    (the test) with pane B (the reference, accumulating): their ± comes from B's two halves."""

    def __init__(self, view: View, slots: Slots, number: int = 0):
        self.view, self.slot, self.number = view, slots[view.scene], number
        self.cancelled = threading.Event()
        self.state = threading.Lock()     # guards images / spp / progress between step and save
        self.images: dict = {}            # pane -> its current image (linear)
        self.spp = {"a": 0, "b": 0}
        self.progress = {p: Progressive() for p, m in zip("ab", view.methods) if m.side == "global"}
        self.metrics: dict = {}
        self.plus_minus: dict = {}
        self.metrics_spp = 0              # B's spp when the live numbers were measured
        self.flip_spp = 0                 # B's spp when FLIP was measured (0: not yet)

    def _next(self):
        """(pane, method) to render next, or None: local panes first, then the global pane with fewer samples."""
        for pane, method in zip("ab", self.view.methods):
            if method.side != "global" and pane not in self.images:
                return pane, method
        waiting = [(self.spp[p], p, m) for p, m in zip("ab", self.view.methods)
                   if p in self.progress and self.spp[p] < self.view.max_spp]
        if not waiting:
            return None
        _, pane, method = min(waiting)
        return pane, method

    def step(self):
        """Render one frame; its messages (pane frame, then diff), or None when done or cancelled."""
        nxt = self._next()
        if nxt is None or self.cancelled.is_set():
            return None
        pane, method = nxt
        if pane in self.progress:
            acc = self.progress[pane]
            frame = self.slot.render(self.view, method, FRAME_SPP, acc.frames, self.cancelled)
            if frame is None:
                return None
            with self.state:
                acc.add(frame.image)
                self.images[pane], self.spp[pane] = acc.mean, acc.frames * FRAME_SPP
        else:
            frame = self.slot.render(self.view, method, self.view.spp, 0, self.cancelled)
            if frame is None:
                return None
            with self.state:
                self.images[pane], self.spp[pane] = frame.image, frame.spp
        both = "a" in self.images and "b" in self.images
        if both and not self.cancelled.is_set():
            self._measure()
        out = [self._message(pane, frame)]
        if both:
            out.append(self._message("diff", frame))
        return out

    def _measure(self) -> None:
        halves = self.progress["b"].halves() if "b" in self.progress else None
        with_flip = "b" not in self.progress or self.spp["b"] in FLIP_AT_SPP or self._next() is None
        names = METRICS if with_flip else LIVE_METRICS
        values, spread = numbers(self.images["a"], self.images["b"], halves, names)
        if not with_flip:                 # keep the last FLIP, with the spp it was measured at
            values["flip"] = self.metrics.get("flip")
            if "flip" in self.plus_minus:
                spread["flip"] = self.plus_minus["flip"]
        self.metrics, self.plus_minus, self.metrics_spp = values, spread, self.spp["b"]
        if with_flip:
            self.flip_spp = self.spp["b"]

    def diff(self) -> np.ndarray:
        """|B − A|: what the local (A) side misses of the global (B) one."""
        return np.abs(self.images["b"] - self.images["a"]).astype(np.float32)

    def _message(self, pane: str, frame: Frame) -> dict:
        import base64
        image = self.diff() if pane == "diff" else self.images[pane]
        message = {"type": "frame", "view": self.number, "pane": pane, "png": base64.b64encode(encode_png(image, self.view.display)).decode(),
                   "metrics": self.metrics, "plus_minus": self.plus_minus, "metrics_spp": self.metrics_spp,
                   "flip_spp": self.flip_spp,
                   "done": self._next() is None}
        if pane == "diff":
            message.update(method="what local misses", spp=self.spp["b"])
        else:
            message.update(method=frame.method, spp=self.spp[pane], seconds=frame.seconds,
                           rebuilt=frame.rebuilt, kernels=frame.kernels)
        return message

    def save(self, root) -> "object":
        """Write the current images (EXR + PNG), the view, its numbers and a reproducing command
        into ``root/<timestamp>/``; returns that folder. The folder is proved writable first."""
        import json
        from pathlib import Path
        from .. import atomic
        from ..images import write_exr, write_png
        from ..util import check_output_dir, json_safe
        if "a" not in self.images and "b" not in self.images:
            raise InputError("nothing to save yet: no frame has been rendered for this view")
        stamp = time.strftime("%Y%m%d-%H%M%S") + f"-{int(time.time() * 1000) % 1000:03d}"
        out = check_output_dir(Path(root) / stamp)
        with self.state:                                # one consistent snapshot, while frames go on
            images, spp = dict(self.images), dict(self.spp)
            halves = self.progress["b"].halves() if "b" in self.progress else None
        if "a" in images and "b" in images:
            images["diff"] = np.abs(images["b"] - images["a"]).astype(np.float32)
        measured, spread = ({}, {})
        if "diff" in images:                            # every number, of exactly the saved images
            measured, spread = numbers(images["a"], images["b"], halves)
        for name, image in images.items():
            write_exr(out / f"{name}.exr", image)
            write_png(out / f"{name}.png", image, shown=self.view.display)
        record = {"scene": self.view.scene, "params": self.view.params,
                  "methods": [m.label for m in self.view.methods],
                  "exposure": self.view.display.exposure, "tonemap": self.view.display.tonemap,
                  "spp": spp, "metrics": measured, "plus_minus": spread, "epsilon": EPSILON,
                  "command": command_line(self.view, spp["b"] if "b" in self.progress else None)}
        with atomic.open_text(out / "view.json") as f:
            json.dump(json_safe(record), f, indent=2)
        return out
