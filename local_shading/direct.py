r"""Σ over the lights of f·cos θ·L_light·V at a surface point: the direct light of ``local``.

The lights are a *table* (:class:`LightTable`): one row per light sample, in the scene's order of
emitters, a delta light (point, spot, ``cosine_spot``, directional) once, a light with an area (or
the environment) ``light_samples`` times. Each row holds the emitter's pointer, whether it is a
delta light and 1/its number of rows' weight (its sample count).

In JIT variants the sum is one symbolic loop (``dr.while_loop``) over the rows: each iteration
gathers its row, samples the light through the pointer (a virtual call: each emitter's own
``sample_direction``), traces the shadow ray and adds the term. The kernel holds the loop's body
once, so its size, and its trace and compile time, do not grow with the number of lights; its run
time does, linearly. The rows are visited in the order the sum is written, so the image is the one
an unrolled Python loop gives, bit for bit (:func:`direct_light` with ``symbolic=False``, the only
way in scalar variants, where an emitter is a plain object and a loop is a Python loop). A table of
one row (a scene of one delta light) is traced inline, without the loop and the virtual call, as
Mitsuba's scene calls its only emitter directly.

A virtual call traces every emitter alive in the process (Dr.Jit's registry of instances, this
scene's and any other's), and Dr.Jit merges the identical code of emitters of one type
(``JitFlag.MergeFunctions``): the trace grows a little with the lights, the compiled kernel not.

A light with an area draws its 2-D sample from the sampler inside a symbolic ``if`` (only for
such rows), so every sampler's state (the independent sampler's random stream, the stratified
ones' dimension index) advances exactly as in the unrolled loop: a delta light draws nothing.
"""

from __future__ import annotations

import dataclasses

import drjit as dr
import mitsuba as mi

from . import media
from .variant import JIT, logical_not

__all__ = ["DELTA_LIGHT_SAMPLE", "direct_light", "LightTable"]

# a delta light is evaluated once, at this (unused) sample: it has one position or direction
DELTA_LIGHT_SAMPLE = 0.5


def _is_delta(emitter) -> bool:
    return mi.has_flag(emitter.flags(), mi.EmitterFlags.Delta)


@dataclasses.dataclass
class LightTable:
    """One row per light sample: the emitter, whether it is a delta light, its sample count.

    ``rows`` are Python tuples (emitter, delta, count); in JIT variants also as arrays for the
    symbolic loop: ``pointers`` (EmitterPtr; the emitter itself when it is the same in every row)
    and ``size`` (UInt32, opaque, so that one kernel serves every number of lights); ``delta`` and ``count`` are one Python value when every row has the same
    (point lights only: no branch and no division in the loop), else a Bool and a Float array."""
    rows: list
    pointers: object = None
    delta: object = None
    count: object = None
    size: object = None

    @classmethod
    def of(cls, emitters, light_samples: int) -> "LightTable":
        rows = []
        for emitter in emitters:
            delta = _is_delta(emitter)
            count = 1 if delta else light_samples
            rows += [(emitter, delta, count)] * count
        table = cls(rows)
        if JIT and rows:
            emitters = [e for e, _, _ in rows]
            # one emitter in every row (an area light's samples): called directly, no virtual call
            single = all(e is emitters[0] for e in emitters)
            table.pointers = emitters[0] if single else mi.EmitterPtr(emitters)
            table.delta = _uniform_or(mi.Bool, [d for _, d, _ in rows])
            table.count = _uniform_or(mi.Float, [c for _, _, c in rows])
            table.size = dr.opaque(mi.UInt32, len(rows))
        return table

    def at(self, row):
        """(emitter, delta, count) of ``row`` in the symbolic loop."""
        emitter = dr.gather(mi.EmitterPtr, self.pointers, row) if isinstance(self.pointers, mi.EmitterPtr) \
            else self.pointers
        return emitter, _gathered(mi.Bool, self.delta, row), _gathered(mi.Float, self.count, row)


def _uniform_or(kind, values):
    """The one value all ``values`` share, else them as an array of ``kind``."""
    return values[0] if len(set(values)) == 1 else kind(values)


def _gathered(kind, column, row):
    return column if isinstance(column, (bool, int)) else dr.gather(kind, column, row)


def direct_light(scene, si, bsdf, contexts, active, emitters, sampler=None, light_samples=1, shadows=True,
                 medium=None, symbolic=True) -> list:
    """Σ over ``emitters`` of f·cos θ·L_light·V at ``si``, once per BSDF context in ``contexts``.

    All contexts see the same light samples and shadow rays. A delta light is evaluated once; a
    light with an area takes ``light_samples`` samples from ``sampler``. ``medium``: the scene has
    media, and the shadow ray carries e^{−τ} (:mod:`local_shading.media`). ``symbolic``: one
    symbolic loop over the lights (JIT variants); False unrolls them into the kernel, the same sum
    (scalar variants always). Used by ``local`` and by radiosity's specular pass
    (``global_shading.radiosity.integrator``)."""
    table = LightTable.of(emitters, light_samples)
    term = _Term(scene, si, bsdf, contexts, active, sampler, shadows, medium)
    sums = [mi.Spectrum(0.0) for _ in contexts]
    # one row (one delta light) needs no loop: its term is traced inline, a direct call on the emitter
    if not (JIT and symbolic and len(table.rows) > 1):
        for emitter, delta, count in table.rows:
            sample = mi.Point2f(DELTA_LIGHT_SAMPLE) if delta else sampler.next_2d(active)
            sums = term.add(sums, emitter, sample, count)
        return sums
    return _loop(table, term, sums)


def _loop(table: LightTable, term: "_Term", sums: list) -> list:
    """The sum as one ``dr.while_loop`` over the table's rows."""
    def cond(row, sums, sampler):
        return row < table.size

    def body(row, sums, sampler):
        emitter, delta, count = table.at(row)
        sample = term.light_sample(delta)
        return row + 1, term.add(list(sums), emitter, sample, count), sampler

    row = mi.UInt32(0)
    _, sums, _ = dr.while_loop(state=(row, sums, term.sampler), cond=cond, body=body,
                               labels=("row", "sums", "sampler"), label="local: Σ lights")
    return list(sums)


class _Term:
    """One light sample's term f·cos θ·L_light·V at ``si``, for each BSDF context."""

    def __init__(self, scene, si, bsdf, contexts, active, sampler, shadows, medium):
        self.scene, self.si, self.bsdf, self.contexts = scene, si, bsdf, contexts
        self.active, self.sampler, self.shadows, self.medium = active, sampler, shadows, medium

    def light_sample(self, delta) -> mi.Point2f:
        """The delta sample where ``delta``; else the sampler's next 2-D sample (drawn only there)."""
        if self.sampler is None or delta is True:     # every light is a delta light
            return mi.Point2f(DELTA_LIGHT_SAMPLE)
        active = self.active
        if delta is False:                            # none is
            return self.sampler.next_2d(active)

        def draw(sampler, delta):
            return sampler, sampler.next_2d(active)

        def fixed(sampler, delta):
            return sampler, mi.Point2f(DELTA_LIGHT_SAMPLE)

        # the sampler is returned by both branches: that is what makes its new state the if's output
        _, sample = dr.if_stmt(args=(self.sampler, delta), cond=logical_not(delta), true_fn=draw,
                               false_fn=fixed, label="local: light sample")
        return sample

    def add(self, sums: list, emitter, sample, count) -> list:
        """``sums`` plus this light sample's term / ``count`` (one per context)."""
        scene, si, active = self.scene, self.si, self.active
        ds, radiance = emitter.sample_direction(si, sample, active)    # L_light (/ pdf)
        # this light sample carries light to si and, with shadows, nothing blocks it (V = 1)
        reaches = active & (ds.pdf > 0) & dr.any(radiance != 0)
        if self.medium is not None:
            radiance = radiance * media.shadow(scene, si, ds.p, self.medium, reaches, self.shadows)
        elif self.shadows:
            reaches &= logical_not(scene.ray_test(si.spawn_ray_to(ds.p), reaches))
        L = si.to_local(ds.d)          # towards the light, in the shading frame
        return [total + dr.select(reaches, self.bsdf.eval(ctx, si, L, reaches) * radiance, 0.0) / count
                for total, ctx in zip(sums, self.contexts)]
