r"""Integrator ``local``: ray casting with the lecture's lighting model.

    I = L_e + k_a I_a + Σ_lights  f(wi, wo) cos θ_o · L_light · V

At the first surface a camera ray hits: its emission L_e (a light or emissive
surface seen directly), the ambient term k_a I_a, and for **every** light in the
scene its direct contribution through the surface's BSDF (for ``phong`` that is
k_d max(L·N, 0) + k_s max(R·E, 0)^n with the lecture's normalization), times
the visibility V of a shadow ray. Nothing else: light that reaches the surface
after bouncing off another surface is left out. That is what "local" means.

Plugin parameters
-----------------
``ambient`` (float or "r,g,b", default 0)
    I_a, a uniform radiance that stands in for all indirect light. k_a is the
    BSDF's ``ambient_reflectance`` when it has one (``phong``), else its diffuse
    reflectance.
``shadows`` (bool, default true)
    Trace shadow rays. Without them every surface facing a light is lit, even
    behind an occluder.
``shading`` (``phong`` | ``flat`` | ``gouraud``, default ``phong``)
    Where the lighting is evaluated on a triangle: see :mod:`local_shading.shading`.
``light_samples`` (int ≥ 1, default 4)
    Samples per area or environment light per camera sample (soft shadows).
    Point, spot, ``cosine_spot`` and directional lights are delta lights: each is
    evaluated exactly once per camera sample, so a point-lit image is noise-free
    up to pixel filtering.
``specular_depth`` (int ≥ 0, default 0)
    0 is ray casting. Above 0, a ray that hits a perfectly specular surface
    (mirror, glass: a delta BSDF) continues in the reflected or refracted direction
    (Snell and Fresnel, sampled by Mitsuba's BSDF), up to that many times, and
    is shaded locally where it lands: Whitted-style recursive ray tracing. With 0
    a mirror is black: a delta BSDF reflects no light from a light of finite size.
``hide_emitters`` (bool, default false)
    Leave directly visible emitters out of the image.
``aovs`` (comma-separated names, default none)
    Extra image channels: ``diffuse`` and ``specular`` (the direct light through
    the BSDF's diffuse and glossy components), ``ambient`` (k_a, the image for
    I_a = 1, so that a best ambient can be fitted), ``emission``, ``normals``
    (world-space shading normal where the ray is shaded), ``depth`` (the first hit's distance along
    the camera ray, which starts at the near clip plane: as Mitsuba's ``aov`` integrator).

Reference: T. Whitted, "An improved illumination model for shaded display",
CACM 23(6), 1980; B. T. Phong, CACM 18(6), 1975.
"""

from __future__ import annotations

import warnings

import drjit as dr
import mitsuba as mi

from . import shading
from .errors import InputError
from .variant import JIT, logical_not, no_emitter

# what local shading reads at a hit: position, normals, shading frame, uv (textures); no derivatives
PRIMARY_FLAGS = mi.RayFlags.Minimal | mi.RayFlags.UV | mi.RayFlags.ShadingFrame
AOV_CHANNELS = {"diffuse": 3, "specular": 3, "ambient": 3, "emission": 3, "normals": 3, "depth": 1}


def _rgb_parameter(value, name, owner):
    if isinstance(value, str):
        parts = [p for p in value.replace(",", " ").split()]
    elif isinstance(value, (int, float)):
        parts = [value]
    else:
        parts = list(value)
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{owner}: {name} must be a number or r,g,b; got {value!r}") from None
    if len(values) == 1:
        values *= 3
    if len(values) != 3:
        raise InputError(f"{owner}: {name} must be a number or r,g,b; got {value!r}")
    if any(not v >= 0 for v in values):
        raise InputError(f"{owner}: {name} must be >= 0; got {value!r}")
    return values


class LocalIntegrator(mi.SamplingIntegrator):
    def __init__(self, props: mi.Properties):
        mi.SamplingIntegrator.__init__(self, props)
        owner = "local integrator"
        self.shading = str(props.get("shading", "phong"))
        if self.shading not in shading.SHADING_MODES:
            raise InputError(f"{owner}: unknown shading '{self.shading}' "
                             f"(valid: {', '.join(shading.SHADING_MODES)})")
        self.shadows = bool(props.get("shadows", True))
        self.hide_emitters = bool(props.get("hide_emitters", False))
        self.light_samples = int(props.get("light_samples", 4))
        if self.light_samples < 1:
            raise InputError(f"{owner}: light_samples must be >= 1, got {self.light_samples}")
        self.specular_depth = int(props.get("specular_depth", 0))
        if self.specular_depth < 0:
            raise InputError(f"{owner}: specular_depth must be >= 0, got {self.specular_depth}")
        ambient = props.get("ambient", 0.0)
        if not isinstance(ambient, (str, int, float)):
            ambient = list(ambient)
        self.ambient = _rgb_parameter(ambient, "ambient", owner)
        names = [a.strip() for a in str(props.get("aovs", "")).split(",") if a.strip()]
        unknown = [a for a in names if a not in AOV_CHANNELS]
        if unknown:
            raise InputError(f"{owner}: unknown aov {', '.join(unknown)} (valid: {', '.join(AOV_CHANNELS)})")
        self.aovs = names
        self._warned: set = set()

    def aov_names(self):
        out = []
        for name in self.aovs:
            out += [name] if AOV_CHANNELS[name] == 1 else [f"{name}.{c}" for c in "RGB"]
        return out

    # -- one camera sample ------------------------------------------------------------

    def sample(self, scene, sampler, ray, medium=None, active=True):
        self._warn_non_meshes(scene)
        ctx = mi.BSDFContext()
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        throughput = mi.Spectrum(1.0)
        result = mi.Spectrum(0.0)
        emission_aov = mi.Spectrum(0.0)
        # coherent: camera rays travel together, which Embree traverses faster
        si = scene.ray_intersect(ray, ray_flags=PRIMARY_FLAGS, coherent=True, active=active)
        primary_valid = si.is_valid()
        depth = dr.select(primary_valid, si.t, 0.0)
        first = mi.Bool(True)

        # Whitted recursion: follow mirrors and glass; every other surface is shaded locally.
        for _ in range(self.specular_depth):
            if not JIT and not si.is_valid():
                break
            bsdf = si.bsdf(ray)
            specular = active & si.is_valid() & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Delta)
            emitted = throughput * self._emission(scene, si, first, specular)
            result += emitted
            emission_aov += emitted
            bs, weight = bsdf.sample(ctx, si, sampler.next_1d(specular), sampler.next_2d(specular), specular)
            throughput[specular] = throughput * weight
            ray[specular] = si.spawn_ray(si.to_world(bs.wo))
            si[specular] = scene.ray_intersect(ray, specular)
            first &= logical_not(specular)

        emitted = throughput * self._emission(scene, si, first, active)
        result += emitted
        emission_aov += emitted
        lit = active & si.is_valid()
        if not JIT and not lit:            # scalar variants: nothing more to light on a miss
            return result, primary_valid, self._pack_aovs({"emission": emission_aov}, depth)
        bsdf = si.bsdf(ray)

        diffuse, specular_light = mi.Spectrum(0.0), mi.Spectrum(0.0)
        want_split = "diffuse" in self.aovs or "specular" in self.aovs
        for point, weight in shading.POINTS[self.shading](si, ray, lit):
            direct, parts = self._direct(scene, sampler, point, bsdf, ctx, lit, want_split)
            result += throughput * weight * direct
            if want_split:
                diffuse += throughput * weight * parts[0]
                specular_light += throughput * weight * parts[1]

        ambient_image = mi.Spectrum(0.0)
        if any(self.ambient) or "ambient" in self.aovs:   # two BSDF calls per sample: only when asked
            k_a = dr.select(bsdf.has_attribute("ambient_reflectance", lit),
                            bsdf.eval_attribute_3("ambient_reflectance", si, lit),
                            bsdf.eval_diffuse_reflectance(si, lit))
            ambient_image = dr.select(lit, throughput * mi.Spectrum(k_a), 0.0)
            result += ambient_image * mi.Spectrum(self.ambient)

        channels = {"diffuse": diffuse, "specular": specular_light, "ambient": ambient_image,
                    "emission": emission_aov, "normals": dr.select(lit, si.sh_frame.n, 0.0)}
        return result, primary_valid, self._pack_aovs(channels, depth)

    def _pack_aovs(self, channels: dict, depth) -> list:
        """The requested AOVs as the flat list of Floats Mitsuba expects (missing ones are 0)."""
        out = []
        for name in self.aovs:
            if name == "depth":
                out.append(mi.Float(depth))
            else:
                value = channels.get(name, mi.Spectrum(0.0))
                out += [value[0], value[1], value[2]]
        return out

    # -- the pieces ------------------------------------------------------------------------

    def _emission(self, scene, si, first, active):
        """Radiance emitted towards the viewer by what the ray hit (or the environment)."""
        visible = active & logical_not(first & self.hide_emitters)
        emitter = si.emitter(scene)
        if no_emitter(emitter):
            return mi.Spectrum(0.0)
        return dr.select(visible, emitter.eval(si, visible), 0.0)

    def _direct(self, scene, sampler, si, bsdf, ctx, active, want_split):
        """Σ over every light of f·cosθ·L·V at ``si``; with ``want_split`` also (diffuse, glossy)."""
        total = mi.Spectrum(0.0)
        parts = [mi.Spectrum(0.0), mi.Spectrum(0.0)]
        for emitter in scene.emitters():
            delta = mi.has_flag(emitter.flags(), mi.EmitterFlags.Delta)
            count = 1 if delta else self.light_samples
            for _ in range(count):
                sample = mi.Point2f(0.5) if delta else sampler.next_2d(active)
                ds, radiance = emitter.sample_direction(si, sample, active)
                ok = active & (ds.pdf > 0) & dr.any(radiance != 0)
                if self.shadows:
                    ok &= logical_not(scene.ray_test(si.spawn_ray_to(ds.p), ok))
                wo = si.to_local(ds.d)
                value = bsdf.eval(ctx, si, wo, ok)
                total += dr.select(ok, value * radiance, 0.0) / count
                if want_split:
                    for k, flag in enumerate((mi.BSDFFlags.Diffuse, mi.BSDFFlags.Glossy)):
                        part_ctx = mi.BSDFContext()
                        part_ctx.type_mask = +flag
                        parts[k] += dr.select(ok, bsdf.eval(part_ctx, si, wo, ok) * radiance, 0.0) / count
        return total, parts

    def _warn_non_meshes(self, scene):
        if self.shading == "phong" or id(scene) in self._warned:
            return
        self._warned.add(id(scene))
        names = shading.non_mesh_shapes(scene)
        if names:
            warnings.warn(f"{self.shading} shading needs triangle meshes; these shapes use phong "
                          f"shading instead: {', '.join(names)}", stacklevel=2)

    def to_string(self):
        return (f"LocalIntegrator[shading={self.shading}, shadows={self.shadows}, "
                f"ambient={self.ambient}, light_samples={self.light_samples}, "
                f"specular_depth={self.specular_depth}]")


def register() -> None:
    mi.register_integrator("local", lambda props: LocalIntegrator(props))
