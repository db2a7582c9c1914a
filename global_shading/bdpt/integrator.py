r"""Integrator ``bdpt``: bidirectional path tracing with multiple importance sampling.

Per sample, a camera subpath z₀ … z_t and a light subpath y₀ … y_s are traced
(:mod:`.vertex`) and joined by every strategy (s, t) of every path length
(:mod:`.connect`), weighted by the power heuristic over the strategies of that
length (:mod:`.mis`): the method of Veach's thesis, ch. 10, and pbrt's BDPT.
The t = 1 strategies (light vertices joined to the pinhole) land anywhere on the
film and are splatted there, each carrying 1 / (samples per pixel) — one light subpath
is traced per camera sample, so W·H·spp light subpaths estimate the whole image.

A pass is one kernel: both walks, every strategy and every MIS weight of its samples are
traced unrolled (max_depth is a Python int) and evaluated once, so the subpath vertices stay
in registers and only each sample's outputs (its camera-side estimate and its max_depth
splats) reach memory; passes are sized so that those outputs stay within a memory budget.
One kernel instead of one per depth and per strategy (37 at max_depth 5) renders the same
image bit for bit and saves the stored vertices re-read by every strategy; with ~0.2 KiB of
outputs per sample instead of ~2 KiB of vertices, a render needs fewer passes, each traced in
Python once (one at 256², 16 spp, where it took 16). On the
Cornell box at 256², 16 spp, bdpt's CPU time per sample went from 7.9x path's to 3.6x at
max_depth 5 and from 12.3x to 4.9x at max_depth 8 (bench/bench_bdpt.py measures it).

max_depth = −1 (unbounded, Russian roulette ends the walks, as Mitsuba's ``path``) and ``loop=true``
use :mod:`.loop` instead: symbolic loops whose two kernels have a fixed size for any depth, with
O(1) MIS weights carried along the subpaths. The integrator's parameters are listed on :class:`BDPT`.

Supported: perspective cameras; ``area``, ``point``, ``spot``, ``cosine_spot``, ``envmap`` and ``constant``
lights (an environment is rendered by :mod:`.loop` at any max_depth: light subpaths from the emitter's own
``sample_ray``, camera paths that escape, next-event estimation to it); ``diffuse``, ``phong``, ``roughplastic``,
``plastic``, ``conductor``, ``roughconductor``, ``dielectric``, ``roughdielectric`` and ``twosided``, isotropic
or anisotropic. Anything else (media, on a shape or around the camera; directional and projector lights, other
cameras or BSDFs) raises :class:`InputError` naming it.

Examples
--------
>>> import global_shading, mitsuba as mi, numpy as np
>>> scene = mi.load_dict({"type": "scene",            # a diffuse square under a point light, seen from above
...     "sensor": {"type": "perspective", "to_world": mi.ScalarTransform4f().look_at(
...                    origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0]),
...                "film": {"type": "hdrfilm", "width": 8, "height": 8}},
...     "square": {"type": "rectangle", "bsdf": {"type": "diffuse"}},
...     "light": {"type": "point", "position": [0, 0, 1], "intensity": {"type": "rgb", "value": 1.0}}})
>>> image = mi.render(scene, integrator=mi.load_dict({"type": "bdpt", "max_depth": 3}), spp=16)
>>> path = mi.render(scene, integrator=mi.load_dict({"type": "path", "max_depth": 3}), spp=16)
>>> image.shape, bool(abs(np.mean(image) / np.mean(path) - 1) < 0.05)     # one image, two estimators
((8, 8, 3), True)

References
----------
E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*, PhD thesis, Stanford, 1997.
E. Veach and L. Guibas, "Bidirectional estimators for light transport", EGWR 1994.
E. Lafortune and Y. Willems, "Bi-directional path tracing", Compugraphics 1993.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from local_shading.errors import InputError
from local_shading.params import parse_bool, parse_depths, parse_number
from local_shading.plugins import is_plugin

from . import budget
from .emitters import EmitterTable
from .film import Film

SUPPORTED_BSDFS = {"SmoothDiffuse", "RoughPlastic", "SmoothPlastic", "SmoothConductor", "RoughConductor",
                   "SmoothDielectric", "RoughDielectric", "TwoSidedBRDF", "TwoSided"}


def shape_label(shape, index: int) -> str:
    """How messages name a shape: ``shape 'ball'``, or by type and index (``shape 3, a Rectangle``) without an id."""
    return f"shape '{shape.id()}'" if shape.id() else f"shape {index}, a {shape.class_name()}"


def strategies(max_depth: int) -> list[tuple[int, int]]:
    """Every (s, t) with s + t − 1 ≤ max_depth segments, t ≥ 1, and s = 0 only with t ≥ 2."""
    return [(s, k + 1 - s) for k in range(1, max_depth + 1) for s in range(0, k + 1)]


class BDPT(mi.SamplingIntegrator):
    r"""Bidirectional path tracing with the power heuristic (see the module).

    .. pluginparameters::

     * - max_depth
       - |int|
       - Longest path, in segments, as in Mitsuba's ``path`` (1: emitters seen directly, 2: direct
         light): −1, unbounded (Russian roulette ends the walks, :mod:`.loop`), or 1..32, where every
         depth is traced into one kernel whose size grows as max_depth² (:mod:`.budget`). (Default: −1, as ``path``)
     * - rr_depth
       - |int|
       - Depth from which Russian roulette may end a subpath, as in ``path``; >= 1. (Default: 5)
     * - strategies
       - |bool|
       - Also write the image of every strategy (s, t), MIS-weighted and unweighted, as AOVs
         ``s{s}t{t}.weighted.R`` … ``s{s}t{t}.unweighted.B`` (Veach's pyramid). (Default: false)
     * - loop
       - |bool|
       - Trace the walks in symbolic loops, light vertices in arrays (:mod:`.loop`): two kernels of a
         fixed size for any max_depth, always so for max_depth = −1; no ``strategies`` AOVs. (Default: false)
     * - pass_bytes
       - |int|
       - Memory budget of one pass's per-sample outputs, in bytes; >= 65536 (a pass of the unrolled
         kernel holds at least one sample of every pixel; one of ``loop`` whole samples, ~7.6 KiB each
         unbounded, 120 B for each light vertex a sample can store at a finite depth: max_depth − 1).
         A render whose estimated memory (kernel, pass, film) exceeds half the
         memory available is refused before anything is allocated. (Default: 2^28)

    .. code-block:: python

        {"type": "bdpt", "max_depth": 5, "strategies": True}
    """

    def __init__(self, props: mi.Properties):
        mi.SamplingIntegrator.__init__(self, props)
        if "scalar" in mi.variant():
            raise InputError(f"bdpt: needs a vectorised (llvm) variant, not {mi.variant()} "
                             "(see `lightgap doctor`)")
        self.max_depth, self.rr_depth = parse_depths(props, "bdpt", lowest=1)
        self.strategies = parse_bool(props.get("strategies", False), "bdpt: strategies")
        self.pass_bytes = parse_number(props.get("pass_bytes", 1 << 28), "bdpt: pass_bytes", "int")
        budget.check_depth(self.max_depth, self.rr_depth)
        self.loop = parse_bool(props.get("loop", False), "bdpt: loop") or self.max_depth == -1
        if self.loop and self.strategies:
            raise InputError("bdpt: strategies=true needs the unrolled kernel: a max_depth in "
                             f"1..{budget.MAX_DEPTH} and loop=false")
        if self.pass_bytes < 1 << 16:
            raise InputError(f"bdpt: pass_bytes must be >= 65536, got {self.pass_bytes}")
        self._checked: dict = {}

    def channels(self, loop: bool = False) -> tuple[int, int]:
        """(camera-side channels per sample: RGB, weight, strategy AOVs; channels per splat); ``loop``: in
        the symbolic loops whatever ``self.loop`` says."""
        if self.loop or loop:
            return 4, 3
        n_cam = 4 + (2 * 3 * len(strategies(self.max_depth)) if self.strategies else 0)
        n_light = 3 + (2 * 3 * self.max_depth if self.strategies else 0)
        return n_cam, n_light

    def bytes_per_sample(self, loop: bool = False) -> int:
        """Memory one sample's outputs take in a pass: its camera channels, and for each of its
        max_depth splats the film position, the mask and the splat channels (4 bytes each), and
        the sampler state; ``loop`` as in :meth:`channels`."""
        if self.loop or loop:
            from .loop import bytes_per_sample
            return bytes_per_sample(self.max_depth)
        n_cam, n_light = self.channels()
        return 4 * (n_cam + self.max_depth * (3 + n_light)) + 16

    def estimate(self, pixels: int, spp: int, infinite: bool = False) -> budget.Estimate:
        """The kernel size, compile time and memory of a render of ``pixels`` pixels at ``spp``
        (:func:`.budget.estimate`), known before anything is allocated; ``infinite``: the scene has an
        environment, which the symbolic loops render at any max_depth."""
        loop = self.loop or infinite
        n_cam, n_light = self.channels(loop)
        return budget.estimate(self.max_depth, self.bytes_per_sample(loop), n_cam + n_light, pixels, spp,
                               self.pass_bytes, loop)

    @staticmethod
    def _memory_limit() -> int:
        from global_shading.radiosity.form_factors import available_memory
        return available_memory()

    def aov_names(self):
        if not self.strategies:
            return []
        return [f"s{s}t{t}.{kind}.{c}" for s, t in strategies(self.max_depth)
                for kind in ("weighted", "unweighted") for c in "RGB"]

    def to_string(self):
        return (f"BDPT[max_depth={self.max_depth}, rr_depth={self.rr_depth}, strategies={self.strategies}, "
                f"loop={self.loop}]")

    # -- what it renders ----------------------------------------------------------------

    def check_scene(self, scene, sensor) -> EmitterTable:
        """Refuse what bdpt does not handle (one line, naming it); returns the scene's emitter table."""
        key = (id(scene), id(sensor))
        if key in self._checked:
            return self._checked[key]
        from local_shading.phong import Phong
        if sensor.class_name() != "PerspectiveCamera":
            raise InputError(f"bdpt: sensor type {sensor.class_name()} is not supported (perspective cameras are)")
        if sensor.get_medium() is not None:
            raise InputError("bdpt: the camera sits in a participating medium; bdpt renders surfaces only "
                             "(use volpath)")
        for index, shape in enumerate(scene.shapes()):
            label = shape_label(shape, index)
            if shape.interior_medium() is not None or shape.exterior_medium() is not None:
                raise InputError(f"bdpt: {label} bounds a participating medium; "
                                 "bdpt renders surfaces only (use volpath)")
            bsdf = shape.bsdf()
            name = "phong" if is_plugin(bsdf, Phong) else bsdf.class_name()
            if name != "phong" and name not in SUPPORTED_BSDFS:
                raise InputError(f"bdpt: BSDF {name} of {label} is not supported "
                                 "(diffuse, phong, plastic, roughplastic, conductor, dielectric and "
                                 "their rough and twosided forms are)")
        table = EmitterTable(scene)
        if table.infinite and self.strategies:
            raise InputError("bdpt: strategies=true is not available with an environment light (envmap, constant): "
                             "those scenes are rendered by the symbolic loops, which keep no per-strategy images")
        self._checked[key] = table
        return table

    # -- the render -------------------------------------------------------------------

    def render(self, scene, sensor=0, seed=0, spp=0, develop=True, evaluate=True):
        if isinstance(sensor, int):
            sensor = scene.sensors()[sensor]
        film = sensor.film()
        width, height = (int(v) for v in film.crop_size())
        spp = int(spp) if spp else int(sensor.sampler().sample_count())
        table = self.check_scene(scene, sensor)
        budget.check_memory(self.estimate(width * height, spp, table.infinite), self._memory_limit())
        names = self.aov_names()
        if not scene.emitters():
            return mi.TensorXf(np.zeros((height, width, 3 + len(names)), dtype=np.float32))

        n_cam, n_light = self.channels(table.infinite)
        if self.loop or table.infinite:
            from . import loop
            accumulator = Film(film, n_cam, n_light)
            loop.render(scene, sensor, table, accumulator, spp, seed, self.max_depth, self.rr_depth, self.pass_bytes)
            return self._develop(accumulator)
        spp_pass = max(1, min(spp, self.pass_bytes // max(1, self.bytes_per_sample() * width * height)))
        while spp % spp_pass:
            spp_pass -= 1
        accumulator = Film(film, n_cam, n_light)
        for pass_index in range(spp // spp_pass):
            self._render_pass(scene, sensor, table, accumulator, width, height, spp_pass, spp, seed, pass_index)
        return self._develop(accumulator)

    def _render_pass(self, scene, sensor, table, film, width, height, spp_pass, spp, seed, pass_index):
        # imported here: their drjit structs and contexts exist in vectorised variants only
        from .vertex import camera_walk, light_walk
        n = width * height * spp_pass
        idx = dr.arange(mi.UInt32, n)
        pixel = idx // dr.opaque(mi.UInt32, spp_pass)
        # the sample's number in the whole image, pixel · spp + its number in the pixel: its random
        # stream does not depend on how the samples are split into passes
        sample = pixel * dr.opaque(mi.UInt32, spp) + idx % dr.opaque(mi.UInt32, spp_pass) \
            + dr.opaque(mi.UInt32, pass_index * spp_pass)
        v0, v1 = mi.sample_tea_32(dr.opaque(mi.UInt32, seed), sample)
        rng = mi.PCG32()
        # what PCG32(n, v0, v1) does with the lane number (adds it to both), done with the sample's
        rng.seed(mi.UInt64(v0) + mi.UInt64(sample), mi.UInt64(v1) + mi.UInt64(sample))

        pos = mi.Vector2u(pixel % width, pixel // width)
        pos_f = mi.Vector2f(pos) + mi.Vector2f(rng.next_float32(), rng.next_float32())
        scale = dr.rcp(mi.ScalarVector2f(width, height))
        ray, _ = sensor.sample_ray(0.0, rng.next_float32(), pos_f * scale, mi.Point2f(0.5))
        camera = camera_walk(scene, sensor, table, rng, ray, self.max_depth, self.rr_depth)
        light = light_walk(scene, table, rng, n, self.max_depth, self.rr_depth)
        # 1 / spp as an opaque value: a literal would be baked into the kernel, compiled anew for every spp
        values, splats = self._connect(scene, sensor, table, camera, light, rng, dr.opaque(mi.Float, 1.0 / spp))
        # where the splats land, in the same kernel; their values are 0 where they do not (to_camera's select)
        splats = [(film.landing(uv), splat) for uv, splat, _ in splats]
        dr.eval(values, splats)   # the pass's one kernel
        for where, splat in splats:
            film.put_splat(where, splat)
        film.put_camera(pixel, pos_f, values)

    def _connect(self, scene, sensor, table, camera, light, rng, inv_spp):
        """Every strategy (s, t) of the pass's subpaths: (the camera-side channels of each sample, Σ w C over
        t ≥ 2 and the strategy AOVs; the (film position, values, mask) of each t = 1 splat)."""
        from . import connect
        L = mi.Spectrum(0.0)      # the camera-side estimate of this sample, Σ w C over t ≥ 2
        aovs = []
        splats = []               # (film position, values, mask) of each t = 1 strategy
        t1_count = 0
        for s, t in strategies(self.max_depth):
            if t == 1:
                c, w, uv, active = connect.to_camera(scene, sensor, camera, light, s, rng)
                values = [w * c[i] * inv_spp for i in range(3)]
                if self.strategies:
                    extra = [mi.Float(0.0)] * (2 * 3 * self.max_depth)
                    for i in range(3):
                        extra[6 * t1_count + i] = w * c[i] * inv_spp
                        extra[6 * t1_count + 3 + i] = c[i] * inv_spp
                    values += extra
                    aovs += [None]    # its images come from the splats
                splats.append((uv, values, active))
                t1_count += 1
                continue
            if s == 0:
                c, w = connect.emitter_hit(camera, light, t)
            elif s == 1:
                c, w = connect.next_event(scene, table, camera, light, t, rng)
            else:
                c, w = connect.join(scene, camera, light, s, t)
            L = L + w * c
            if self.strategies:
                aovs.append((w * c, c))
        values = [L[0], L[1], L[2], mi.Float(1.0)]
        for entry in aovs:
            if entry is None:
                values += [mi.Float(0.0)] * 6
            else:
                values += [entry[0][0], entry[0][1], entry[0][2], entry[1][0], entry[1][1], entry[1][2]]
        return values, splats

    def _develop(self, film):
        camera_side, light = film.develop()
        channels = [camera_side[..., :3] + light[..., :3]]
        if self.strategies:
            t1 = 0
            for i, (s, t) in enumerate(strategies(self.max_depth)):
                if t == 1:
                    channels.append(light[..., 3 + 6 * t1: 9 + 6 * t1])
                    t1 += 1
                else:
                    channels.append(camera_side[..., 4 + 6 * i: 10 + 6 * i])
        return mi.TensorXf(np.ascontiguousarray(np.concatenate(channels, axis=-1), dtype=np.float32))


def register() -> None:
    mi.register_integrator("bdpt", lambda props: BDPT(props))
