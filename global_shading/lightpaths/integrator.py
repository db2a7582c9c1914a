r"""Integrator ``lightpaths``: a path tracer that sorts its light by light path expressions.

A path tracer with next-event estimation and multiple importance sampling (power heuristic),
the estimator of Mitsuba's ``path`` with the same ``max_depth`` and ``rr_depth`` (Russian
roulette from ``rr_depth`` on, with probability min(max β · η², 0.95)), so its image equals
``path``'s in expectation. Every contribution — an emitter reached by a BSDF-sampled ray, or
one sampled from a vertex — has an event string, light to eye (Heckbert): ``L``, one event per
scattering vertex, ``E``. Each class (:mod:`.classes`) is a regular expression over those
events, compiled once into a DFA (:mod:`.expressions`, :mod:`.tables`); per lane and class the
kernel keeps one UInt32 state and advances it by one table look-up (``dr.gather``) per event,
and adds the contribution to the class's AOV when the state after ``L`` accepts. The loop is
symbolic (``dr.while_loop``): one kernel for every depth, and the same kernel when only scene
parameters change (the tables are data, not code).

The event of a vertex:

- a BSDF-sampled vertex: ``S`` if the sampled lobe (``BSDFSample3f.sampled_type``) is a Dirac
  delta, else ``G`` if it is glossy, else ``D``; ``T`` if it transmits, else ``R``. A null
  interaction (``null`` BSDF) is no event.
- light sampled at a vertex (NEE) meets the vertex's smooth part (delta lobes are never
  evaluated): ``D`` if the BSDF has no glossy lobe, ``G`` if it has no diffuse lobe; ``R`` or
  ``T`` by the sides of the surface the eye and the light are on.
- a BSDF with both a diffuse and a glossy lobe (``phong``, ``roughplastic``): when some class
  tells ``D`` from ``G``, the light is split by the lobes' values f_D : f_G (NEE: f_D to ``D``,
  f − f_D to ``G``; a sampled direction: ``D`` with probability q = Y(f_D)/Y(f_D + f_G), Y the
  luminance, the throughput weighted by (f_D/f)/q, or ``G`` and (f_G/f)/(1 − q)), so each class holds its
  lobe's light in expectation. When no class tells them apart (the default classes), neither
  is done: one event stands for both.

The classes need not partition the light; when they do (the default ones, or any set that
:func:`.classes.partition_failures` passes), their sum is the image, sample by sample.

.. pluginparameters::

 * - max_depth
   - |int|
   - Longest path, in segments, as in ``path`` (1: emitters seen, 2: direct light; -1:
     unbounded, ended by Russian roulette). (Default: -1)
 * - rr_depth
   - |int|
   - Depth from which Russian roulette may end a path, as in ``path``; >= 1. (Default: 5)
 * - classes
   - |string|
   - The light path expressions, ``;``-separated, each ``name=expression`` or a bare expression
     (named ``lpe1``, ``lpe2``, … by its place); ``default`` is the six classes of
     :data:`.classes.DEFAULT`. One RGB AOV per class: ``name.R``, ``name.G``, ``name.B``.
     (Default: default)
 * - show
   - |string|
   - What the image holds: ``all`` (every path, as ``path``), a class's name (that class alone) or
     ``-name`` (every class but that one: the image without it); the AOVs hold every class
     either way. (Default: all)

Examples
--------
>>> import global_shading, mitsuba as mi, numpy as np
>>> box = mi.cornell_box()                                  # Mitsuba's, every surface diffuse
>>> box["sensor"]["film"].update(width=8, height=8)
>>> integrator = mi.load_dict({"type": "lightpaths",
...                            "classes": "emitted=LE; direct=L[DG]E; indirect=L[DG][DG]+E"})
>>> image = np.asarray(mi.render(mi.load_dict(box), integrator=integrator, spp=4))
>>> image.shape                                 # RGB, then emitted.R/G/B, direct.R/G/B, indirect.R/G/B
(8, 8, 12)
>>> bool(np.allclose(image[..., 3:6] + image[..., 6:9] + image[..., 9:12], image[..., :3]))   # a partition
True

References
----------
P. Heckbert, "Adaptive radiosity textures for bidirectional ray tracing", SIGGRAPH 1990.
E. Veach and L. Guibas, "Optimally combining sampling techniques for Monte Carlo rendering",
SIGGRAPH 1995 (the power heuristic).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from local_shading.errors import InputError
from local_shading.params import check_depths, parse_depths
from local_shading.spectrum import to_rgb

from .classes import format_classes, parse_classes
from .expressions import SYMBOL, compile_expression
from .tables import ACCEPT_BIT, ROW_MASK, pack

__all__ = ["check_options", "LightPaths", "mis_weight", "register", "UNBOUNDED"]

UNBOUNDED = 0xFFFFFFFF      # max_depth -1 as an unsigned depth: never reached


def mis_weight(pdf_a, pdf_b):
    """The power heuristic w_a = p_a² / (p_a² + p_b²), 0 where undefined."""
    a2, b2 = dr.square(pdf_a), dr.square(pdf_b)
    w = a2 / (a2 + b2)
    return dr.select(dr.isfinite(w), w, 0.0)


def check_options(max_depth=-1, rr_depth=5, classes="default", show="all", **_) -> None:
    """Refuse out-of-range options before a render (the method option check)."""
    check_depths(max_depth, rr_depth, "lightpaths")
    shown(parse_classes(classes), show)


def shown(classes, show="all"):
    """The indices of the classes the image holds for ``show`` (see the parameter table), None for all."""
    show = str(show).strip()
    if show == "all":
        return None
    names = [c.name for c in classes]
    name = show[1:] if show.startswith("-") else show
    if name not in names:
        raise InputError(f"lightpaths: show = '{show}': no class '{name}' (classes: {', '.join(names)}; "
                         f"'all', a class's name, or '-name' for all but that class)")
    return [i for i, n in enumerate(names) if (n != name) == show.startswith("-")]


class LightPaths(mi.SamplingIntegrator):
    def __init__(self, props: mi.Properties):
        mi.SamplingIntegrator.__init__(self, props)
        if "scalar" in mi.variant():
            raise InputError(f"lightpaths: needs a vectorised (llvm) variant, not {mi.variant()} "
                             "(see `lightgap doctor`)")
        self.max_depth, self.rr_depth = parse_depths(props, "lightpaths")
        self.classes = parse_classes(str(props.get("classes", "default")))
        self.show = str(props.get("show", "all"))
        check_options(self.max_depth, self.rr_depth, format_classes(self.classes), self.show)
        self.shown = shown(self.classes, self.show)
        self.tables = pack([compile_expression(c.expression) for c in self.classes])
        self.words = mi.UInt32(self.tables.words)       # the look-up table, data in every kernel

    def aov_names(self):
        """Three channels per light-path class, in the classes' order. See
        :meth:`mitsuba.SamplingIntegrator.aov_names`."""
        return [f"{c.name}.{ch}" for c in self.classes for ch in "RGB"]

    def to_string(self):
        """A one-line description. See :meth:`mitsuba.Object.to_string`."""
        return (f"LightPaths[max_depth={self.max_depth}, rr_depth={self.rr_depth}, "
                f"classes={format_classes(self.classes)}, show={self.show}]")

    # -- the classes' states -----------------------------------------------------------

    def _advance(self, words, symbol, keep=None) -> list:
        """Every class's state word after the event ``symbol`` (where ``keep`` is true: unchanged)."""
        out = []
        for word in words:
            following = dr.gather(mi.UInt32, self.words, (word & ROW_MASK) + symbol)
            out.append(following if keep is None else dr.select(keep, word, following))
        return out

    @staticmethod
    def _credit(accumulated, words, value, active) -> list:
        """Add ``value`` to each class whose word accepts (the path closed by ``L``)."""
        return [acc + dr.select(active & ((word & ACCEPT_BIT) != 0), value, 0.0)
                for acc, word in zip(accumulated, words)]

    def _nee_symbol(self, si, wo, glossy):
        """The event of light sampled at ``si`` from ``wo``: D or G (``glossy``), R or T."""
        symbol = dr.select(glossy, mi.UInt32(SYMBOL["GR"]), mi.UInt32(SYMBOL["DR"]))
        if self.tables.split_rt:
            through = mi.Frame3f.cos_theta(si.wi) * mi.Frame3f.cos_theta(wo) < 0
            symbol = symbol + dr.select(through, mi.UInt32(1), mi.UInt32(0))
        return symbol

    def _sampled_symbol(self, sampled_type, glossy):
        """The event of a BSDF-sampled vertex: S, G (``glossy``) or D, then R or T."""
        delta = mi.has_flag(sampled_type, mi.BSDFFlags.Delta)
        symbol = dr.select(delta, mi.UInt32(SYMBOL["SR"]),
                           dr.select(glossy, mi.UInt32(SYMBOL["GR"]), mi.UInt32(SYMBOL["DR"])))
        if self.tables.split_rt:
            through = mi.has_flag(sampled_type, mi.BSDFFlags.Transmission)
            symbol = symbol + dr.select(through, mi.UInt32(1), mi.UInt32(0))
        return symbol

    # -- the path --------------------------------------------------------------------

    def sample(self, scene, sampler, ray, medium=None, active=True):
        """One camera path (as ``path``), its light added to the class its events match. See
        :meth:`mitsuba.SamplingIntegrator.sample`."""
        n = len(self.classes)
        if self.max_depth == 0:
            return mi.Spectrum(0.0), mi.Bool(False), [mi.Float(0.0)] * (3 * n)
        max_depth = UNBOUNDED if self.max_depth < 0 else self.max_depth
        state = (sampler, mi.Ray3f(ray), mi.Spectrum(1.0), mi.Spectrum(0.0), mi.Float(1.0), mi.Bool(False),
                 mi.UInt32(0), dr.zeros(mi.Interaction3f), mi.Float(1.0), mi.Bool(True), mi.Bool(active),
                 [mi.UInt32(w) for w in self.tables.starts], [mi.Spectrum(0.0) for _ in range(n)])

        def body(sampler, ray, beta, result, eta, valid, depth, prev, prev_pdf, prev_delta, active,
                 words, accumulated):
            si = scene.ray_intersect(ray, ray_flags=mi.RayFlags.All, coherent=depth == 0)
            emitted, reached = self._emitted(scene, si, prev, prev_pdf, prev_delta, beta)
            result += emitted
            valid |= reached
            accumulated = self._credit(accumulated, words, emitted, mi.Bool(True))

            active_next = (depth + 1 < max_depth) & si.is_valid()
            bsdf = si.bsdf(ray)
            sampled, weights, lit, accumulated = self._scatter(scene, sampler, si, bsdf, beta, words,
                                                               accumulated, active_next)
            result += lit
            bs, bsdf_weight, symbol = sampled
            beta *= bsdf_weight * weights
            eta *= bs.eta
            null = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)
            words = self._advance(words, symbol, keep=null)

            ray = si.spawn_ray(si.to_world(bs.wo))
            valid |= active & si.is_valid() & ~null
            prev = dr.zeros(mi.Interaction3f)
            prev.p, prev.n, prev.t, prev.time, prev.wavelengths = si.p, si.n, si.t, si.time, si.wavelengths
            prev_pdf = bs.pdf
            prev_delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            depth = dr.select(si.is_valid(), depth + 1, depth)

            # Russian roulette, as path: from rr_depth on, continue with probability min(max β · η², 0.95)
            beta_max = dr.max(mi.unpolarized_spectrum(beta))
            rr_probability = dr.minimum(beta_max * dr.square(eta), 0.95)
            rr_active = depth >= self.rr_depth
            rr_continue = sampler.next_1d() < rr_probability
            beta = dr.select(rr_active, beta * dr.rcp(rr_probability), beta)
            active = active_next & (~rr_active | rr_continue) & (beta_max != 0)
            return (sampler, ray, beta, result, eta, valid, depth, prev, prev_pdf, prev_delta, active,
                    words, accumulated)

        state = dr.while_loop(state, lambda *s: s[10], body, label="lightpaths")
        result, valid, accumulated = state[3], state[5], state[12]
        aovs = []
        for value in accumulated:
            rgb = to_rgb(dr.select(valid, value, 0.0), ray.wavelengths)
            aovs.extend([rgb[0], rgb[1], rgb[2]])
        if self.shown is not None:      # show=: the image holds the chosen classes' light only
            result = sum((accumulated[i] for i in self.shown), mi.Spectrum(0.0))
        return dr.select(valid, result, 0.0), valid, aovs

    def _emitted(self, scene, si, prev, prev_pdf, prev_delta, beta):
        """β · L_e at a surface (or the environment) the ray reached, MIS-weighted against NEE
        from the previous vertex (weight 1 after a delta lobe or the camera), and whether it is an emitter."""
        emitter = si.emitter(scene)
        hit = emitter != None  # noqa: E711  (a drjit pointer array's comparison)
        ds = mi.DirectionSample3f(scene, si=si, ref=prev)
        em_pdf = scene.pdf_emitter_direction(prev, ds, hit & ~prev_delta)
        weight = dr.select(prev_delta, 1.0, mis_weight(prev_pdf, em_pdf))
        return dr.select(hit, beta * weight * emitter.eval(si, hit), 0.0), hit

    def _scatter(self, scene, sampler, si, bsdf, beta, words, accumulated, active):
        """At vertex ``si``: light sampled from an emitter (NEE, MIS-weighted) credited to the classes,
        and the BSDF's sample. Returns ((BSDFSample3f, its weight, its event), the throughput's extra
        weight of a D/G choice, the NEE light, the classes' sums)."""
        ctx = mi.BSDFContext()
        flags = bsdf.flags()
        has_glossy = mi.has_flag(flags, mi.BSDFFlags.Glossy)
        mixed = mi.has_flag(flags, mi.BSDFFlags.Diffuse) & has_glossy
        active_em = active & mi.has_flag(flags, mi.BSDFFlags.Smooth)
        ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(), True, active_em)
        active_em &= ds.pdf != 0
        wo = si.to_local(ds.d)
        sample1, sample2 = sampler.next_1d(), sampler.next_2d()
        value, pdf, bs, bsdf_weight = bsdf.eval_pdf_sample(ctx, si, wo, sample1, sample2, active)
        mis = dr.select(ds.delta, 1.0, mis_weight(ds.pdf, pdf))
        lit = dr.select(active_em, beta * value * em_weight * mis, 0.0)

        extra = mi.Spectrum(1.0)
        if self.tables.split_dg:
            glossy_share = dr.select(has_glossy, lit, 0.0)
            diffuse_part = self._lobe_value(bsdf, si, wo, active_em & mixed, mi.BSDFFlags.Diffuse)
            glossy_share = dr.select(mixed, lit - beta * diffuse_part * em_weight * mis, glossy_share)
            as_d = self._advance(words, self._nee_symbol(si, wo, mi.Bool(False)))
            as_g = self._advance(words, self._nee_symbol(si, wo, mi.Bool(True)))
            accumulated = self._credit(accumulated, as_d, lit - glossy_share, active_em)
            accumulated = self._credit(accumulated, as_g, glossy_share, active_em)
            glossy, extra = self._choose_lobe(sampler, bsdf, si, bs, mixed & active)
        else:
            # no class tells D from G: either symbol will do
            accumulated = self._credit(accumulated, self._advance(words, self._nee_symbol(si, wo, has_glossy)),
                                       lit, active_em)
            glossy = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Glossy)
        symbol = self._sampled_symbol(bs.sampled_type, glossy)
        return (bs, bsdf_weight, symbol), extra, lit, accumulated

    @staticmethod
    def _lobe_value(bsdf, si, wo, active, lobes):
        """f · cos θ of the BSDF's ``lobes`` alone (``mi.BSDFFlags.Diffuse`` or ``Glossy``)."""
        ctx = mi.BSDFContext()
        ctx.type_mask = +lobes
        return bsdf.eval(ctx, si, wo, active)

    def _choose_lobe(self, sampler, bsdf, si, bs, mixed):
        """At a BSDF with diffuse and glossy lobes, a smooth sampled direction's event: D with
        probability q = Y(f_D)/Y(f_D + f_G) (Y: luminance), else G, and the throughput's extra weight
        that gives each lobe its own value in expectation: (f_D/f)/q or (f_G/f)/(1 − q)."""
        u = sampler.next_1d()
        smooth = mixed & ~mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta) & (bs.pdf > 0)
        f_d = self._lobe_value(bsdf, si, bs.wo, smooth, mi.BSDFFlags.Diffuse)
        f_g = self._lobe_value(bsdf, si, bs.wo, smooth, mi.BSDFFlags.Glossy)
        y_d, y_g = _luminance(f_d), _luminance(f_g)
        q = dr.select(y_d + y_g > 0, y_d / (y_d + y_g), 0.0)
        choose_d = u < q
        f = f_d + f_g
        ratio = dr.select(choose_d, f_d, f_g) / dr.select(f != 0, f, 1.0)
        weight = ratio / dr.select(choose_d, q, 1.0 - q)
        glossy = dr.select(smooth, ~choose_d, mi.has_flag(bs.sampled_type, mi.BSDFFlags.Glossy))
        return glossy, mi.Spectrum(dr.select(smooth & (y_d + y_g > 0), weight, 1.0))


def _luminance(value):
    """Y of a colour (spectral variants: the mean over the wavelengths)."""
    if mi.is_spectral:
        return dr.mean(mi.unpolarized_spectrum(value))
    return mi.luminance(mi.unpolarized_spectrum(value))


def register() -> None:
    mi.register_integrator("lightpaths", lambda props: LightPaths(props))
