"""The explorer's rendering state, without any web: views, one loaded scene per name, progressive frames.

A *view* is what the page shows: a scene with its parameters, two methods (pane A and pane B),
and a display (exposure, tone curve). :func:`parse_view` checks one, as it arrives from a
browser, and refuses a bad one with one line (:class:`~local_shading.errors.InputError`).

Every scene name has one :class:`SceneSlot`: sweep workers (:class:`~compare.engine.live_scene.Worker`),
one per scene structure met lately (two tabs at two resolutions each keep theirs loaded), that
change the scene in place through ``mi.traverse`` when only traversable values moved (no kernel
is compiled again), and a lock, so that renders of one scene are serialised and two browser tabs
never set each other's values mid-render.

:class:`Progressive` is the accumulating side of a pane: frames of :data:`FRAME_SPP` samples
with seeds 0, 1, 2, …, their running mean, and the sums of the even and the odd frames —
two independent halves, from which each metric gets its ± (:func:`compare.studies.analysis.plus_minus`).

With a render store (:class:`compare.engine.store.Store`), a local pane's final frame is the store's
render of (scene, method, spp, seed 0) — the one ``lightgap render``/``compare`` keys alike —
and an accumulation is stored at :data:`CHECKPOINT_SPP` and when it stops (its even/odd sums,
float32, exact), so a revisited view is shown from disk and resumes bit for bit where it was.

Latency: a local pane first shows a :data:`PREVIEW_SPP` frame, then its ``view.spp`` one after
the global pane's first frame; a global pane first shows a :data:`PREVIEW_SPP` frame of its own
seed (:data:`PREVIEW_SEED`, never accumulated: the accumulation stays frames 0, 1, 2, …); numbers and the difference pane follow each frame as their own
message, so they never delay a picture.
"""

from __future__ import annotations

import base64
import dataclasses
import io
import json
import math
import shlex
import shutil
import threading
import time
import warnings
from pathlib import Path

import drjit as dr
import numpy as np
from PIL import Image

import mitsuba_scenes
from local_shading import atomic
from local_shading.errors import InputError

from .. import metrics as metrics_mod
from ..engine import folder_lock, methods as methods_mod, scenefiles
from ..engine.live_scene import Worker
from ..engine.render import Render, SceneSpec, backend_provenance, check_spp, versions
from ..engine.scene_structure import Task, classify
from ..engine.store import render_key
from ..engine.util import check_output_dir, json_safe
from ..image import display
from ..image.io import write_exr, write_png
from ..studies.analysis import EMITTER_MASK_SPP, plus_minus
from .encode import to_uint8 as fast

__all__ = ["check_work", "CHECKPOINT_SPP", "cli_params", "cli_text", "command_line", "DEFAULT_METHODS", "encode_png", "EPSILON", "FLIP_AT_SPP",
           "accumulates", "Frame", "frame_work", "FRAME_SPP", "ladder", "LADDER_MAX_DEPTH", "LADDER_SPP", "LADDER_STOP_SHARE",
           "LIVE_METRICS", "LOCAL_SPP", "MAX_CLASSIFIED", "MAX_FRAME_WORK", "MAX_GLOBAL_SPP", "MAX_MESSAGE",
           "MAX_NESTING", "MAX_STRUCTURES",
           "MEASURE_EVERY_S", "METRICS", "numbers", "parse_view", "plain_key", "PREVIEW_SEED", "PREVIEW_SPP",
           "Progressive", "RENDER_ONCE", "progressive_key", "SceneSlot", "Slots", "store_put", "to_uint8", "View", "ViewRun"]

FRAME_SPP = 4                 # samples per progressive frame
PREVIEW_SPP = 1               # a pane's first frame after a change (~10 ms local, ~30 ms path at 256²)
PREVIEW_SEED = 2 ** 31 - 1    # a global pane's preview: a seed no accumulated frame uses
CHECKPOINT_SPP = (256, 1024)  # an accumulation is stored at these spp (and when it stops)
MEASURE_EVERY_S = 0.25        # live numbers at most this often while a pane accumulates (and at its end)
MAX_GLOBAL_SPP = 1024         # a global pane stops accumulating here
# global methods whose pane renders once, as a local one: radiosity's seed seeds its form factors, so each
# accumulated frame (seeds 0, 1, 2, …) would solve again; its camera samples only antialias
RENDER_ONCE = ("radiosity",)
LOCAL_SPP = 16                # a local-side pane renders once, at this many samples (antialiasing)
METRICS = ("missing_reflected", "missing_energy", "relmse", "flip")
LIVE_METRICS = ("missing_reflected", "missing_energy", "relmse")   # after every measured frame: milliseconds
# HDR-FLIP costs about a second at 256² (per exposure of the reference's range, three times for its ±):
# measured only at these path spp and when the accumulation stops, so the path keeps sharpening
FLIP_AT_SPP = (64, 256)
EPSILON = 0.01                # relMSE's ε, as compare's default
DEFAULT_METHODS = ("local", "path")
MAX_MESSAGE = 64 * 1024       # bytes of one JSON view (an HTTP body, a WebSocket message); a view is a few hundred
MAX_NESTING = 8               # depth of arrays/objects in one message; a view needs 3 (resolution in params)
# The work one frame may start: spp x pixels x the method's depth (methods.Method.depth_estimate,
# ~ rays per pixel sample). 2^28 is 1024 spp of depth-16 path tracing at 128², or 16 spp of
# whitted at 1365²; the explorer's default view (256², local 16 spp | path frames of 4) is ~2^23.
# A request over it is refused before it waits for its scene's lock.
MAX_FRAME_WORK = 2 ** 28


@dataclasses.dataclass(frozen=True)
class View:
    """One checked view: scene spec, the two panes' methods, the display, and the raw JSON params."""
    spec: "object"            # compare.engine.render.SceneSpec
    methods: tuple            # (Method, Method)
    display: "object"         # compare.image.display.Display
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
    spec = SceneSpec.of(scene, **cli_params(scene, params))  # unknown names and ranges: one line
    labels = data.get("methods", list(DEFAULT_METHODS))
    if not isinstance(labels, list) or len(labels) != 2 or not all(isinstance(m, str) for m in labels):
        raise InputError(f"methods must be a list of two method texts (pane A, pane B), got {labels!r}")
    methods = tuple(methods_mod.parse(m.strip()) for m in labels)
    shown = display.Display(*display.check(data.get("exposure", 0.0), data.get("tonemap", "clip")))
    spp = check_spp(data.get("spp", LOCAL_SPP))
    max_spp = check_spp(data.get("max_spp", MAX_GLOBAL_SPP))
    if spp > MAX_GLOBAL_SPP or max_spp > MAX_GLOBAL_SPP:
        raise InputError(f"spp and max_spp must be at most {MAX_GLOBAL_SPP} in the explorer")
    view = View(spec, methods, shown, spp, max_spp)
    for method in methods:                                   # the largest frame each pane will render
        check_work(view, method, FRAME_SPP if accumulates(method) else max(spp, PREVIEW_SPP))
    return view


def cli_text(value, where: str) -> str:
    """A JSON scalar as the text the command line would pass (``true``, ``1.5``, ``abc``), so that
    the explorer's values go through the CLI's very parsers: JSON ``true`` is the word ``true``
    (refused where a number is due, as ``--set albedo=true`` is), ``1.5`` is ``1.5`` (refused as
    a seed, as ``--seed 1.5`` is). Arrays and objects are refused: no CLI value is one."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return value if isinstance(value, str) else repr(value)
    raise InputError(f"{where} must be a single value, got {_shown(value)}")


def cli_params(scene: str, params: dict) -> dict:
    """The view's scene parameters as the command line's ``--set`` texts (see :func:`cli_text`);
    a list is the CLI's comma list for an ``rgb`` parameter (three numbers) and ``WxH`` for a
    resolution (two whole numbers), and refused for any other."""
    kinds = {p.name: p.kind for p in mitsuba_scenes.get(scene).parameters}
    out = {}
    for name, value in params.items():
        where = f"scene '{scene}': parameter '{name}'"
        if isinstance(value, (list, tuple)) and kinds.get(name) in ("rgb", "resolution"):
            size = 3 if kinds[name] == "rgb" else 2
            if len(value) != size:
                raise InputError(f"{where} must be a list of {size} numbers, got {_shown(value)}")
            texts = [cli_text(v, where) for v in value]
            out[name] = ",".join(texts) if kinds[name] == "rgb" else "x".join(texts)
        else:
            out[name] = cli_text(value, where)
    return out


def _shown(value) -> str:
    text = json.dumps(value) if isinstance(value, (list, dict)) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def frame_work(view: View, method, spp: int) -> int:
    """spp × pixels × the method's depth estimate: what one frame of ``method`` costs, in rays."""
    width, height = view.params.get("resolution", (256, 256))
    return spp * width * height * method.depth_estimate


def check_work(view: View, method, spp: int) -> None:
    """Refuse a frame over :data:`MAX_FRAME_WORK`, with what to lower."""
    work = frame_work(view, method, spp)
    if work > MAX_FRAME_WORK:
        width, height = view.params.get("resolution", (256, 256))
        raise InputError(f"{method.label} at {spp} spp and {width}x{height} is too much work for one explorer "
                         f"frame ({spp} spp x {width * height} pixels x depth {method.depth_estimate} = {work:.3g}; "
                         f"at most {MAX_FRAME_WORK:.3g}): lower the resolution, the spp or the depth")


@dataclasses.dataclass
class Frame:
    """One rendered image of a pane, with what it cost (``cached``: read from the store, not rendered)."""
    image: np.ndarray
    method: str
    spp: int
    seconds: float
    rebuilt: bool
    kernels: int
    cached: bool = False
    result: "object" = None   # the compare.engine.render.Render (with its AOVs and provenance), when rendered


MAX_STRUCTURES = 3            # loaded scenes kept per scene name (one per structure: resolution, material…)
MAX_CLASSIFIED = 64           # views whose structure a slot remembers


class SceneSlot:
    """One scene name's loaded scenes (a sweep Worker per structure, the last few used) and the
    lock that serialises their renders."""

    def __init__(self, name: str):
        self.name = name
        self.workers: dict = {}           # structure -> Worker, least recently used first
        self.lock = threading.Lock()
        self.rebuilds = 0                 # scene loads, over every structure
        self.classified: dict = {}        # (scene params, method) -> (structure, in-place values)

    def _worker(self, structure: str):
        worker = self.workers.pop(structure, None) or Worker()
        self.workers[structure] = worker
        while len(self.workers) > MAX_STRUCTURES:
            del self.workers[next(iter(self.workers))]
        return worker

    def render(self, view: View, method, spp: int, seed: int, cancelled: threading.Event | None = None):
        """Render ``method`` on the view's scene (set in place when only traversable values changed).

        Returns a :class:`Frame`, or None when ``cancelled`` was set before the render could start
        (a newer view replaced this one while it waited for the lock)."""
        from ..engine.render import render_loaded  # looked up at each call (tests count the calls)
        task = Task(0, 0, 0, view.scene, view.params, {}, {}, {}, seed)
        check_work(view, method, spp)                 # before the lock: an over-large frame never holds it
        with self.lock:
            if cancelled is not None and cancelled.is_set():
                return None
            start = time.perf_counter()
            known = (json.dumps(view.spec.params, default=str), method.label)   # a view renders many frames: classify once
            if known in self.classified:
                task.structure, task.in_place = self.classified[known]
            else:
                classify([task], methods=[method.label])      # structure / in-place values; checks the method
                self.classified[known] = (task.structure, task.in_place)
                while len(self.classified) > MAX_CLASSIFIED:
                    del self.classified[next(iter(self.classified))]
            worker = self._worker(task.structure)
            before = worker.rebuilds
            with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
                dr.kernel_history()                             # start from an empty history
                scene = worker.scene_for(task)
                result = render_loaded(scene, view.spec, method, spp, seed)
                history = dr.kernel_history()
            kernels = sum(1 for k in history if k["type"] == dr.KernelType.JIT
                          and (not k.get("cache_hit") or k.get("cache_disk")))
            rebuilt = worker.rebuilds > before
            self.rebuilds += worker.rebuilds - before
            return Frame(result.image, method.label, spp, time.perf_counter() - start, rebuilt, kernels,
                         result=result)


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
    """The running mean of a global pane's frames, from the float32 sums of its even and odd frames.

    Float32 sums are what the store keeps (EXR channels, bit-exact), so an accumulation read back
    and continued gives the very pixels of one that never stopped."""

    def __init__(self):
        self.even = self.odd = None       # sums of the frames 0, 2, 4, … and 1, 3, 5, …
        self.frames = 0

    @property
    def n_even(self) -> int:
        return (self.frames + 1) // 2

    @property
    def n_odd(self) -> int:
        return self.frames // 2

    def add(self, image: np.ndarray) -> None:
        x = np.asarray(image, dtype=np.float32)
        if self.even is None:
            self.even, self.odd = np.zeros_like(x), np.zeros_like(x)
        if self.frames % 2 == 0:
            self.even += x
        else:
            self.odd += x
        self.frames += 1

    @property
    def mean(self) -> np.ndarray:
        return ((self.even + self.odd) / np.float32(self.frames)).astype(np.float32)

    def halves(self):
        """(mean of even frames, mean of odd frames), or None before there are two frames."""
        if self.n_odd == 0:
            return None
        return self.even / np.float32(self.n_even), self.odd / np.float32(self.n_odd)

    # -- the store's form: the mean as the image, the two sums as channels ----------------------

    def as_render(self, spec, method, seconds: float):
        """This accumulation as a :class:`compare.engine.render.Render` (image: the mean; AOVs: the sums)."""
        aovs = {f"{half}.{c}": np.ascontiguousarray(total[:, :, i])
                for half, total in (("even", self.even), ("odd", self.odd)) for i, c in enumerate("RGB")}
        return Render(self.mean, aovs, seconds, self.frames * FRAME_SPP, 0, {
            "scene": spec.as_dict(), "method": method.as_dict(), "method_label": method.label,
            "explore_progressive": {"frame_spp": FRAME_SPP, "frames": self.frames, "seeds": f"0..{self.frames - 1}"},
            **backend_provenance(), "versions": versions()})

    @classmethod
    def from_render(cls, result) -> "Progressive":
        acc = cls()
        acc.even = np.stack([result.aovs[f"even.{c}"] for c in "RGB"], axis=2).astype(np.float32)
        acc.odd = np.stack([result.aovs[f"odd.{c}"] for c in "RGB"], axis=2).astype(np.float32)
        acc.frames = result.spp // FRAME_SPP
        return acc


def plain_key(spec, method, spp: int, seed: int = 0):
    """The store key of one render (as ``lightgap render`` keys it), or None for a scene whose files
    cannot all be identified."""
    try:
        return render_key(spec, method, spp, seed)
    except scenefiles.Unkeyable:
        return None


def store_put(store, key: str, result) -> None:
    """Write to the store; a failure costs only the caching, with a warning."""
    try:
        store.put(key, result)
    except (OSError, InputError) as exc:
        warnings.warn(f"render not cached: {exc}", stacklevel=2)


def accumulates(method) -> bool:
    """Whether ``method``'s pane accumulates frames of new seeds (global methods but :data:`RENDER_ONCE`)."""
    return method.side == "global" and method.name not in RENDER_ONCE


def progressive_key(spec, method, frames: int) -> str:
    """The store key of an accumulation of ``frames`` frames: a key no plain render can have (the
    spec carries what the frames are), so it never stands for ``method`` at that spp."""
    marker = ("explore.progressive", f"mean of {frames} frames of {FRAME_SPP} spp, seeds 0..{frames - 1}")
    keyed = dataclasses.replace(spec, params=tuple(sorted(spec.params + (marker,), key=lambda kv: kv[0])))
    return render_key(keyed, method, frames * FRAME_SPP, 0)

def numbers(test: np.ndarray, reference: np.ndarray, halves=None, names=METRICS,
            emitters=None) -> tuple[dict, dict]:
    """({metric: value}, {metric: ±}) of ``test`` against ``reference``; ± needs the reference's
    two halves (else empty). Undefined values (an all-black reference; missing_reflected without the
    ``emitters`` mask) become None."""
    extra = {} if emitters is None else {"emitters": emitters}
    values = metrics_mod.compute(reference, test, list(names), epsilon=EPSILON, **extra)
    spread = plus_minus(test, *halves, list(names), EPSILON, **extra) if halves else {}
    return {k: _finite(v) for k, v in values.items()}, {k: _finite(v) for k, v in spread.items()}


def _finite(v):
    v = float(v)
    return v if np.isfinite(v) else None


def encode_png(image: np.ndarray, shown) -> bytes:
    """The picture the page shows: :func:`compare.image.display.encode` → uint8 → PNG bytes (Pillow)."""
    out = io.BytesIO()
    # zlib level 1: a third of the default's time at 256², a few % larger
    Image.fromarray(to_uint8(image, shown), "RGB").save(out, format="PNG", compress_level=1)
    return out.getvalue()


def to_uint8(image: np.ndarray, shown) -> np.ndarray:
    """The uint8 pixels :func:`encode_png` writes: those of :func:`compare.image.display.encode`, by table
    look-up (:mod:`compare.explore.encode`: exact, ~1 ms instead of ~15 at 256²)."""
    return fast(image, shown)


def command_line(view: View, ref_spp: int | None = None) -> str:
    """A ``lightgap compare`` command that renders this view's scene and methods again: the scene
    parameters that differ from their defaults, both methods, and (``ref_spp``) the reference's spp."""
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
    return dict(SceneSpec.of(scene).params)


class ViewRun:
    """The work of one view, one piece at a time: :meth:`step` renders the next frame (or measures,
    or stores) and returns the messages the page gets for it (``None`` once all is done).

    Local-side panes show a :data:`PREVIEW_SPP` frame at once, then their ``view.spp`` frame (seed 0)
    after the global panes' first frames; global-side panes accumulate frames of :data:`FRAME_SPP`
    (seeds 0, 1, 2, …) up to ``view.max_spp``. The numbers compare pane A (the test) with pane B (the
    reference, accumulating): their ± comes from B's two halves. They are measured after a frame, as
    their own step, at most every :data:`MEASURE_EVERY_S` (and at the end), and sent with the
    difference pane. With a ``store``, final local frames and accumulations come from it and go to it."""

    def __init__(self, view: View, slots: Slots, number: int = 0, store=None):
        self.view, self.slot, self.number, self.store = view, slots[view.scene], number, store
        self.cancelled = threading.Event()
        self.state = threading.Lock()     # guards images / spp / progress between step and save
        self.images: dict = {}            # pane -> its current image (linear)
        self.spp = {"a": 0, "b": 0}
        self.final: set = set()           # local panes showing their view.spp frame
        self.progress = {p: Progressive() for p, m in zip("ab", view.methods) if accumulates(m)}
        self.seconds = {p: 0.0 for p in self.progress}
        self.metrics: dict = {}
        self.emitters = None              # HxW bool: the pixels whose first hit is an emitter
        self.plus_minus: dict = {}
        self.metrics_spp = 0              # B's spp when the live numbers were measured
        self.flip_spp = 0                 # B's spp when FLIP was measured (0: not yet)
        self.measured_at = -math.inf      # perf_counter of the last measure
        self.measure_due = False          # a frame came since the last measure
        self.to_store: list = []          # (key, Render) waiting to be written
        self.restored = False             # the store was looked up (once, at the first step)
        self.final_spp = -(-view.max_spp // FRAME_SPP) * FRAME_SPP   # an accumulation stops here

    # -- what comes next -----------------------------------------------------------------------

    def _next(self):
        """(pane, method, kind) to render next, or None; kind: "preview" (local and global panes,
        first), "first" (a global pane's first accumulated frame), "final" (a local pane's
        ``view.spp`` frame), then "frame" for the global pane with fewer samples."""
        panes = list(zip("ab", self.view.methods))
        for pane, method in panes:
            if not accumulates(method) and pane not in self.images:
                return pane, method, "final" if self.view.spp <= PREVIEW_SPP else "preview"
        for pane, method in panes:
            if pane in self.progress and pane not in self.images:
                return pane, method, "preview"
        for pane, method in panes:
            if pane in self.progress and self.progress[pane].frames == 0:
                return pane, method, "first"
        for pane, method in panes:
            if not accumulates(method) and pane not in self.final:
                return pane, method, "final"
        waiting = [(self.spp[p], p, m) for p, m in panes if p in self.progress and self.spp[p] < self.view.max_spp]
        if not waiting:
            return None
        _, pane, method = min(waiting)
        return pane, method, "frame"

    def _both(self) -> bool:
        """Both panes have an image to measure: previews of a global pane do not count (1 spp of
        path tracing is noise, not a reference)."""
        return ("a" in self.images and "b" in self.images
                and all(acc.frames > 0 for acc in self.progress.values()))

    def step(self):
        """One piece of work; its messages (possibly none), or None when all is done or cancelled."""
        if self.cancelled.is_set():
            return None
        if not self.restored:
            self.restored = True
            restored = self._restore()
            if restored:
                return restored
        nxt = self._next()
        if nxt is None:                   # the last frame is in: store it before "done" lets a client leave
            while self.to_store:
                store_put(self.store, *self.to_store.pop(0))
        if self.measure_due and self._both() and (nxt is None or self._flip_due()
                                                  or time.perf_counter() - self.measured_at >= MEASURE_EVERY_S):
            self._measure(nxt is None)
            return [self._message("diff", None)]
        if self.to_store:                 # after the frame it belongs to was sent, before the next render
            store_put(self.store, *self.to_store.pop(0))
            return []
        if nxt is None:
            return None
        message = self._render(*nxt)
        return None if message is None else [message]

    def _flip_due(self) -> bool:
        return self.spp["b"] in FLIP_AT_SPP and self.flip_spp != self.spp["b"] and "b" in self.progress

    # -- the store -----------------------------------------------------------------------------

    def _restore(self) -> list:
        """Frames from the store: each local pane's final frame, each global pane's longest stored
        accumulation (at most ``max_spp``). Returns their messages."""
        if self.store is None:
            return []
        out = []
        self.measure_due = True           # so that no restored frame says "done" before its numbers
        for pane, method in zip("ab", self.view.methods):
            if pane in self.progress:
                for spp in sorted({s for s in CHECKPOINT_SPP if s < self.final_spp} | {self.final_spp}, reverse=True):
                    found = self.store.get(progressive_key(self.view.spec, method, spp // FRAME_SPP))
                    if found is not None:
                        self.progress[pane] = acc = Progressive.from_render(found)
                        self.seconds[pane] = found.seconds
                        with self.state:
                            self.images[pane], self.spp[pane] = acc.mean, acc.frames * FRAME_SPP
                        out.append(self._message(pane, Frame(acc.mean, method.label, self.spp[pane], 0.0,
                                                             False, 0, cached=True)))
                        break
            else:
                key = plain_key(self.view.spec, method, self.view.spp)
                found = self.store.get(key) if key else None
                if found is not None:
                    with self.state:
                        self.images[pane], self.spp[pane] = found.image, found.spp
                    self.final.add(pane)
                    out.append(self._message(pane, Frame(found.image, method.label, found.spp, 0.0,
                                                         False, 0, cached=True)))
        self.measure_due = bool(out)
        return out

    # -- rendering and measuring ---------------------------------------------------------------

    def _render(self, pane, method, kind) -> dict | None:
        if kind == "preview" and pane in self.progress:
            frame = self.slot.render(self.view, method, PREVIEW_SPP, PREVIEW_SEED, self.cancelled)
            if frame is None:
                return None
            with self.state:
                self.images[pane], self.spp[pane] = frame.image, PREVIEW_SPP
            return self._message(pane, frame)
        final = kind == "final"
        if pane in self.progress:
            acc = self.progress[pane]
            frame = self.slot.render(self.view, method, FRAME_SPP, acc.frames, self.cancelled)
            if frame is None:
                return None
            with self.state:
                acc.add(frame.image)
                self.images[pane], self.spp[pane] = acc.mean, acc.frames * FRAME_SPP
            self.seconds[pane] += frame.seconds
            spp = self.spp[pane]
            if self.store is not None and (spp in CHECKPOINT_SPP or spp >= self.view.max_spp):
                self.to_store.append((progressive_key(self.view.spec, method, acc.frames),
                                      acc.as_render(self.view.spec, method, self.seconds[pane])))
        else:
            spp = self.view.spp if final else PREVIEW_SPP
            frame = self.slot.render(self.view, method, spp, 0, self.cancelled)
            if frame is None:
                return None
            with self.state:
                self.images[pane], self.spp[pane] = frame.image, frame.spp
            if final:
                self.final.add(pane)
                key = plain_key(self.view.spec, method, spp) if self.store is not None else None
                if key:
                    self.to_store.append((key, frame.result))
        self.measure_due = True
        return self._message(pane, frame)

    def _measure(self, last: bool) -> None:
        halves = self.progress["b"].halves() if "b" in self.progress else None
        with_flip = True                  # B local: every measure; B accumulating: at FLIP_AT_SPP and the end
        if "b" in self.progress:
            with_flip = (last or self.spp["b"] in FLIP_AT_SPP) and self.flip_spp != self.spp["b"]
        names = METRICS if with_flip else LIVE_METRICS
        values, spread = numbers(self.images["a"], self.images["b"], halves, names, self._emitters())
        if not with_flip:                 # keep the last FLIP, with the spp it was measured at
            values["flip"] = self.metrics.get("flip")
            if "flip" in self.plus_minus:
                spread["flip"] = self.plus_minus["flip"]
        self.metrics, self.plus_minus, self.metrics_spp = values, spread, self.spp["b"]
        if with_flip:
            self.flip_spp = self.spp["b"]
        self.measured_at, self.measure_due = time.perf_counter(), False

    def _emitters(self):
        """missing_reflected's mask (the pixels that see an emitter first): the view's ``depth:1`` at
        :data:`EMITTER_MASK_SPP`, rendered once per view; None if the view was cancelled first."""
        if self.emitters is None:
            method = methods_mod.parse("depth:1")
            key = plain_key(self.view.spec, method, EMITTER_MASK_SPP) if self.store is not None else None
            found = self.store.get(key) if key else None          # a revisited view renders nothing
            image = found.image if found is not None else None
            if image is None:
                frame = self.slot.render(self.view, method, EMITTER_MASK_SPP, 0, self.cancelled)
                if frame is not None:
                    image = frame.image
                    if key:
                        store_put(self.store, key, frame.result)
            if image is not None:
                self.emitters = metrics_mod.luminance(image) > 0
        return self.emitters

    def diff(self) -> np.ndarray:
        """|B − A|: what the local (A) side misses of the global (B) one."""
        return np.abs(self.images["b"] - self.images["a"]).astype(np.float32)

    def done(self) -> bool:
        """No frame and no number is still to come, and the finished frames are in the store."""
        return self._next() is None and not (self.measure_due and self._both())

    def _message(self, pane: str, frame: Frame | None) -> dict:
        image = self.diff() if pane == "diff" else self.images[pane]
        message = {"type": "frame", "view": self.number, "pane": pane,
                   "png": base64.b64encode(encode_png(image, self.view.display)).decode(),
                   "metrics": self.metrics, "plus_minus": self.plus_minus, "metrics_spp": self.metrics_spp,
                   "flip_spp": self.flip_spp, "done": self.done()}
        if pane == "diff":
            message.update(method="what local misses", spp=self.spp["b"])
        else:
            message.update(method=frame.method, spp=self.spp[pane], seconds=frame.seconds,
                           rebuilt=frame.rebuilt, kernels=frame.kernels, cached=frame.cached,
                           preview=(pane not in self.final) if pane not in self.progress
                           else self.progress[pane].frames == 0)
        return message

    def save(self, root) -> "object":
        """Write the current images (EXR + PNG), the view, its numbers and a reproducing command
        into ``root/<timestamp>/`` (``<timestamp>-2``, ... if another save has that name: every save gets a
        new folder); returns that folder. The root is proved writable first."""
        if "a" not in self.images and "b" not in self.images:
            raise InputError("nothing to save yet: no frame has been rendered for this view")
        stamp = time.strftime("%Y%m%d-%H%M%S") + f"-{int(time.time() * 1000) % 1000:03d}"
        out = folder_lock.new_folder(check_output_dir(root), stamp)    # its own: two saves never share one
        with self.state:                                # one consistent snapshot, while frames go on
            images, spp = dict(self.images), dict(self.spp)
            halves = self.progress["b"].halves() if "b" in self.progress else None
        if "a" in images and "b" in images:
            images["diff"] = np.abs(images["b"] - images["a"]).astype(np.float32)
        measured, spread = ({}, {})
        if "diff" in images:                            # every number, of exactly the saved images
            measured, spread = numbers(images["a"], images["b"], halves)
        record = {"scene": self.view.scene, "params": self.view.params,
                  "methods": [m.label for m in self.view.methods],
                  "exposure": self.view.display.exposure, "tonemap": self.view.display.tonemap,
                  "spp": spp, "metrics": measured, "plus_minus": spread, "epsilon": EPSILON,
                  "command": command_line(self.view, spp["b"] if "b" in self.progress else None)}
        try:
            for name, image in images.items():
                write_exr(out / f"{name}.exr", image)
                write_png(out / f"{name}.png", image, shown=self.view.display)
            with atomic.open_text(out / "view.json") as f:
                json.dump(json_safe(record), f, indent=2)
        except Exception as exc:        # a full disk (OpenEXR: RuntimeError), a vanished folder: no half-saved view
            shutil.rmtree(out, ignore_errors=True)     # the folder this call made (its name is this call's stamp)
            raise InputError(f"could not save the view into {out}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
        return out


# -- the bounce ladder, on request ---------------------------------------------------------------

LADDER_SPP = 16               # samples per pixel of each rung
LADDER_MAX_DEPTH = 8          # depth:1 … depth:K, at most this K
LADDER_STOP_SHARE = 0.99      # …or until a rung holds this share of the unbounded path's light


def ladder(view: View, slots: Slots, store=None, max_depth: int = LADDER_MAX_DEPTH, spp: int = LADDER_SPP,
           cancelled: threading.Event | None = None):
    """The bounce ladder of the view's scene: yields one row per rung, the unbounded ``path`` first
    (the 100 %), then ``depth:1``, ``depth:2``, … (Mitsuba's path tracer cut after K segments), each
    at ``spp`` with seed 0 — one seed for all, so that rung K and rung K−1 share their first K−1
    segments and their difference is the light of bounce K alone, without the two rungs' noise.

    A row: ``{"method", "depth" (None for path), "spp", "energy" (the image's summed luminance),
    "share" (energy / path's), "added" (share − the previous rung's: what this bounce adds),
    "image", "added_image" (rung − previous rung), "seconds", "cached"}``. Renders go through the
    ``store`` when one is given (the keys of ``lightgap render``). Stops after ``max_depth`` rungs,
    once a rung holds :data:`LADDER_STOP_SHARE` of the light (from depth 2 on), or when cancelled."""
    spp = check_spp(spp)
    if not isinstance(max_depth, int) or isinstance(max_depth, bool) or not 1 <= max_depth <= 32:
        raise InputError(f"the ladder's max_depth must be a whole number in 1..32, got {max_depth!r}")
    for label in ("path", f"depth:{max_depth}"):      # the costliest rungs, before any is rendered
        check_work(view, methods_mod.parse(label), spp)
    slot = slots[view.scene]           # each render checks, under the slot's lock, that its method fits the scene

    def rung(label):
        method = methods_mod.parse(label)
        key = plain_key(view.spec, method, spp) if store is not None else None
        found = store.get(key) if key else None
        if found is not None:
            return found.image, 0.0, True
        frame = slot.render(view, method, spp, 0, cancelled)
        if frame is None:
            return None
        if key:
            store_put(store, key, frame.result)
        return frame.image, frame.seconds, False

    full = rung("path")
    if full is None:
        return
    energy_full = float(metrics_mod.luminance(full[0]).sum())
    yield {"method": "path", "depth": None, "spp": spp, "energy": energy_full, "share": 1.0 if energy_full else None,
           "added": None, "image": full[0], "added_image": None, "seconds": full[1], "cached": full[2]}
    previous, previous_share = np.zeros_like(full[0]), 0.0
    for depth in range(1, max_depth + 1):
        got = rung(f"depth:{depth}")
        if got is None:
            return
        image, seconds, cached = got
        energy = float(metrics_mod.luminance(image).sum())
        share = energy / energy_full if energy_full else None
        yield {"method": f"depth:{depth}", "depth": depth, "spp": spp, "energy": energy, "share": share,
               "added": None if share is None else share - previous_share, "image": image,
               "added_image": (image - previous).astype(np.float32), "seconds": seconds, "cached": cached}
        if share is None or (depth >= 2 and share >= LADDER_STOP_SHARE):
            return
        previous, previous_share = image, share
