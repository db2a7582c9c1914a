r"""Integrator ``local``: ray casting with the lecture's lighting model.

    I = L_e + k_a I_a + Σ_lights  f(L, E) cos θ · L_light · V

At the first surface a camera ray hits: its emission L_e (a light or emissive
surface seen directly), the ambient term k_a I_a, and for **every** light in the
scene its direct contribution through the surface's BSDF (for ``phong`` that is
k_d max(L·N, 0) + k_s max(R·E, 0)^n with the lecture's normalization), times
the visibility V of a shadow ray. The light's one radiance L_light stands for the
lecture's I_d and I_s. Nothing else: light that reaches the surface after bouncing
off another surface is left out. That is what "local" means.

With ``specular_depth`` > 0, a ray that hits a perfectly specular surface (mirror,
glass: a delta BSDF) continues in the reflected direction and, at glass, also in the
refracted one (Snell), each weighted by its Fresnel share, and each is shaded locally
where it lands: Whitted's recursive ray tracing, deterministic (no branch is chosen at
random, so a point-lit image has no noise beyond pixel filtering). With 0 a mirror is black: a delta BSDF
reflects no light from a light of finite size.

Reference: T. Whitted, "An improved illumination model for shaded display",
CACM 23(6), 1980; B. T. Phong, CACM 18(6), 1975.
"""

from __future__ import annotations

import warnings

import drjit as dr
import mitsuba as mi

from . import media, shading
from .direct import direct_light
from .spectrum import Light, to_rgb, unit_light
from .errors import InputError
from .params import parse_bool, parse_number
from .variant import JIT, logical_not, no_emitter

__all__ = ["AOV_CHANNELS", "LOBE_AOVS", "LocalIntegrator", "PRIMARY_FLAGS", "register"]

# what local shading reads at a hit: position, normals, shading frame, uv (textures); no derivatives
PRIMARY_FLAGS = mi.RayFlags.Minimal | mi.RayFlags.UV | mi.RayFlags.ShadingFrame
AOV_CHANNELS = {"diffuse": 3, "specular": 3, "ambient": 3, "emission": 3, "normals": 3, "depth": 1}
# the AOVs that split the direct light by the BSDF's lobes, and the lobe each one keeps
LOBE_AOVS = {"diffuse": mi.BSDFFlags.Diffuse, "specular": mi.BSDFFlags.Glossy}


class LocalIntegrator(mi.SamplingIntegrator):
    r"""Ray casting with the lecture's local lighting model; Whitted recursion on request.

    .. pluginparameters::

     * - ambient
       - |float| or |string|
       - I_a, a uniform radiance that stands in for all indirect light: one number or
         "r,g,b". k_a is the BSDF's ``ambient_reflectance`` when it has one (``phong``),
         else its diffuse reflectance. (Default: 0)
     * - shadows
       - |bool|
       - Trace shadow rays. Without them every surface facing a light is lit, even
         behind an occluder. (Default: true)
     * - shading
       - |string|
       - ``phong``, ``flat`` or ``gouraud``: where the lighting is evaluated on a
         triangle (see :mod:`local_shading.shading`). (Default: ``phong``)
     * - light_samples
       - |int|
       - Samples per area or environment light per camera sample (soft shadows), ≥ 1.
         Point, spot, ``cosine_spot`` and directional lights are delta lights: each is
         evaluated exactly once per camera sample, so a point-lit image is noise-free
         up to pixel filtering. (Default: 4)
     * - specular_depth
       - |int|
       - 0 is ray casting; above 0, rays continue through that many mirror or glass
         (delta BSDF) hits before being shaded locally: Whitted. (Default: 0)
     * - hide_emitters
       - |bool|
       - Leave directly visible emitters out of the image. (Default: false)
     * - area_lights
       - |bool|
       - Emissive surfaces (emitters with an area: Mitsuba's ``area``) are lights: shadow rays
         sample their area and they light other surfaces. false is the lecture's emissive term
         k_e: such a surface glows with its L_e where it is seen and lights nothing; point,
         spot, directional and environment lights still light. (Default: true)
     * - aovs
       - |string|
       - Extra image channels, comma-separated: ``diffuse`` and ``specular`` (the direct
         light through the BSDF's diffuse and glossy components), ``ambient`` (k_a, the
         image for I_a = 1, so that a best ambient can be fitted), ``emission``,
         ``normals`` (world-space shading normal where the ray is shaded), ``depth`` (the
         first hit's distance along the camera ray, which starts at the near clip plane:
         as Mitsuba's ``aov`` integrator). (Default: none)
     * - fog, fog_colour, fog_end
       - |string|, |float| or |string|, |float|
       - In a scene with media, camera and shadow rays are attenuated by Beer–Lambert; ``fog``
         ``exp|exp2|linear`` adds OpenGL's (1 − f) C_fog with C_fog = ``fog_colour``
         (see :mod:`local_shading.media`). (Default: none, 0, 2)
    """

    def __init__(self, props: mi.Properties):
        owner = "local integrator"
        # Mitsuba's base class reads hide_emitters as a boolean and refuses a string ("false")
        if "hide_emitters" in props and isinstance(props.get("hide_emitters"), str):
            value = parse_bool(props.get("hide_emitters"), f"{owner}: hide_emitters")
            del props["hide_emitters"]
            props["hide_emitters"] = value
        mi.SamplingIntegrator.__init__(self, props)
        self.shading = str(props.get("shading", "phong"))
        if self.shading not in shading.SHADING_MODES:
            raise InputError(f"{owner}: unknown shading '{self.shading}' "
                             f"(valid: {', '.join(shading.SHADING_MODES)})")
        self.shadows = parse_bool(props.get("shadows", True), f"{owner}: shadows")
        self.hide_emitters = parse_bool(props.get("hide_emitters", False), f"{owner}: hide_emitters")
        self.area_lights = parse_bool(props.get("area_lights", True), f"{owner}: area_lights")
        self.light_samples = parse_number(props.get("light_samples", 4), f"{owner}: light_samples", "int")
        if self.light_samples < 1:
            raise InputError(f"{owner}: light_samples must be >= 1, got {self.light_samples}")
        self.specular_depth = parse_number(props.get("specular_depth", 0), f"{owner}: specular_depth", "int")
        if self.specular_depth < 0:
            raise InputError(f"{owner}: specular_depth must be >= 0, got {self.specular_depth}")
        ambient = props.get("ambient", 0.0)
        if not isinstance(ambient, (str, int, float)):
            ambient = list(ambient)                                   # an RGB colour object
        self.ambient = parse_number(ambient, f"{owner}: ambient", "rgb")     # I_a
        if any(not v >= 0 for v in self.ambient):
            raise InputError(f"{owner}: ambient must be >= 0, got {ambient!r}")
        self.ambient_light = Light(self.ambient)                      # I_a as a Spectrum (spectral: × D65)
        self.fog = media.Fog.from_props(props, owner)                 # fog, fog_colour, fog_end (media.py)
        names = [a.strip() for a in str(props.get("aovs", "")).split(",") if a.strip()]
        unknown = [a for a in names if a not in AOV_CHANNELS]
        if unknown:
            raise InputError(f"{owner}: unknown aov {', '.join(unknown)} (valid: {', '.join(AOV_CHANNELS)})")
        self.aovs = names
        self._warned: set = set()       # the shape-name lists already warned about
        self._checked_scene = None       # held, so its id cannot be reused by another scene
        # True traces the loop over the lights unrolled (one copy per light: the kernel grows with
        # them); the same image bit for bit. Not a plugin property: for tests and benchmarks only.
        self._unrolled_lights = False
        # True picks reflection or refraction at random (probability F), one ray per sample: the
        # Whitted of before, kept as the estimator the split one is tested against. Tests only.
        self._stochastic_whitted = False

    def aov_names(self):
        """The AOV channels this integrator writes, three per RGB AOV. See
        :meth:`mitsuba.SamplingIntegrator.aov_names`."""
        out = []
        for name in self.aovs:
            out += [name] if AOV_CHANNELS[name] == 1 else [f"{name}.{c}" for c in "RGB"]
        return out

    # -- one camera sample ------------------------------------------------------------

    def sample(self, scene, sampler, ray, medium=None, active=True):
        """One camera sample: Whitted's tree of rays through delta BSDFs (both rays at glass), then the
        local model's light. See :meth:`mitsuba.SamplingIntegrator.sample`."""
        self._warn_non_meshes(scene)
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        β = mi.Spectrum(1.0)                 # throughput of the medium and the mirrors and glass passed
        result = mi.Spectrum(0.0)
        # coherent: camera rays travel together, which Embree traverses faster
        si = scene.ray_intersect(ray, ray_flags=PRIMARY_FLAGS, coherent=True, active=active)
        if self._has_media(scene):        # Beer–Lambert to the first surface, and the fog term (media.py)
            si, β, haze, medium = media.camera(scene, ray, si, medium, self.fog, PRIMARY_FLAGS, active)
            result += haze
        hit_anything = si.is_valid()        # the camera ray hit a surface (Mitsuba's "valid")
        depth = dr.select(hit_anything, si.t, 0.0)
        medium = medium if self._has_media(scene) else None
        if self.specular_depth == 0:
            result_leaf, channels = self._leaf(scene, sampler, ray, si, mi.Spectrum(β), mi.Bool(True), active, medium)
        else:
            result_leaf, channels = self._whitted(scene, sampler, ray, si, β, active, medium)
        return result + result_leaf, hit_anything, self._pack_aovs(channels, depth, ray.wavelengths)

    # -- Whitted: both rays at every mirror and glass, to specular_depth ------------------------

    def _whitted(self, scene, sampler, ray0, si0, β0, active, medium):
        """The lecture's recursive ray tracing: at a delta surface the reflected ray and, at glass, the
        refracted one are both traced, each weighted by its share (Fresnel's F and 1 − F, as Mitsuba's
        BSDF reports them: the lobe's probability times its weight), down to ``specular_depth``.

        No random choice: the tree of rays is walked depth first without a stack, one leaf (a ray
        shaded locally) per iteration of a symbolic loop. ``choice`` holds one bit per level (0:
        reflect, 1: refract); after a leaf, the deepest level that could still refract is switched to
        1, the deeper bits are cleared, and the next path is traced again from the camera. The kernel
        holds ``specular_depth`` delta hits and one local shading, whatever the depth; the time grows
        with the leaves, at most 2^depth per pixel sample, each re-tracing at most depth rays (a
        mirror alone: one leaf; a glass ball seen through itself at depth 8: tens)."""
        def cond(choice, more, sums, sampler):
            return more

        def body(choice, more, sums, sampler):
            leaf, splittable = self._whitted_path(scene, sampler, ray0, si0, β0, choice, more, medium)
            first = more & (choice == 0)
            sums = [a + dr.select(more, b, 0.0) for a, b in zip(sums[:-1], leaf[:-1])] + \
                   [dr.select(first, leaf[-1], sums[-1])]           # the normals: the first leaf's
            candidates = splittable & ~choice
            level = _highest_bit(candidates)
            more = more & (candidates != 0)
            choice = dr.select(more, (choice & ((mi.UInt32(1) << level) - 1)) | (mi.UInt32(1) << level), choice)
            return choice, more, sums, sampler

        names = ["result"] + list(self._channel_names())
        sums = [mi.Spectrum(0.0) for _ in names] + [mi.Vector3f(0.0)]
        state = (mi.UInt32(0), mi.Bool(active), sums, sampler)
        if JIT:
            _, _, sums, _ = dr.while_loop(state=state, cond=cond, body=body,
                                          labels=("choice", "more", "sums", "sampler"), label="whitted: leaves")
        else:
            while state[1]:
                state = body(*state)
            sums = state[2]
        channels = dict(zip(names[1:], sums[1:-1]))
        channels["normals"] = sums[-1]
        return sums[0], channels

    def _whitted_path(self, scene, sampler, ray0, si0, β0, choice, active, medium):
        """One path of the tree (the branch ``choice`` picks at each delta hit) and its local shading:
        ([result, channel..., normals], the levels at which both rays exist as bits)."""
        ray, si, β = mi.Ray3f(ray0), mi.SurfaceInteraction3f(si0), mi.Spectrum(β0)
        camera_ray, splittable = mi.Bool(True), mi.UInt32(0)
        emitted_on_the_way = mi.Spectrum(0.0)
        for level in range(self.specular_depth):
            if not JIT and not (active and si.is_valid()):
                break
            bsdf = si.bsdf(ray)
            on_delta = active & si.is_valid() & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Delta)
            if not JIT and not on_delta:
                break
            # a surface on the way glows once, on the first path through it (its deeper bits 0)
            first_visit = (choice >> level) == 0
            emitted_on_the_way += β * self._emission(scene, si, camera_ray, on_delta & first_visit)
            context = mi.BSDFContext()
            reflect, w_r = bsdf.sample(context, si, mi.Float(0.0), mi.Point2f(0.5), on_delta)
            refract, w_t = bsdf.sample(context, si, mi.Float(_ALMOST_ONE), mi.Point2f(0.5), on_delta)
            both = on_delta & (reflect.sampled_type != refract.sampled_type)
            if self._stochastic_whitted:    # one of the two, with probability F: its weight is share / F
                take = both & (sampler.next_1d(on_delta) >= reflect.pdf)
                share = dr.select(take, w_t, w_r)
            else:
                splittable |= dr.select(both, mi.UInt32(1 << level), mi.UInt32(0))
                take = both & (((choice >> level) & 1) == 1)
                share = dr.select(take, refract.pdf * w_t, reflect.pdf * w_r)     # F or 1 − F, times the weight
            wo = dr.select(take, refract.wo, reflect.wo)
            if JIT:
                β[on_delta] = β * share
                ray[on_delta] = si.spawn_ray(si.to_world(wo))
                si[on_delta] = scene.ray_intersect(ray, on_delta)
            else:
                β, ray = β * share, si.spawn_ray(si.to_world(wo))
                si = scene.ray_intersect(ray, True)
            camera_ray &= logical_not(on_delta)
        result, channels = self._leaf(scene, sampler, ray, si, β, camera_ray, active, medium)
        channels["emission"] = channels["emission"] + emitted_on_the_way      # new objects: no += on a shared one
        out = [result + emitted_on_the_way] + [channels[n] for n in self._channel_names()] + [channels["normals"]]
        return out, splittable

    def _channel_names(self):
        """The colour channels a leaf adds up (the emission and the lobe and ambient AOVs)."""
        return ["emission"] + [n for n in ("diffuse", "specular", "ambient") if n in self.aovs]

    # -- one ray shaded locally ----------------------------------------------------------------

    def _leaf(self, scene, sampler, ray, si, β, camera_ray, active, medium):
        """The lecture's local model where ``ray`` landed (throughput β): emission, Σ lights, ambient.
        Returns (radiance, {channel: value}) with every channel of :meth:`_channel_names` and normals."""
        emission = β * self._emission(scene, si, camera_ray, active)
        channels = {n: mi.Spectrum(0.0) for n in self._channel_names()}
        channels["emission"], channels["normals"] = emission, mi.Vector3f(0.0)
        shaded = active & si.is_valid()     # a surface to light locally (not a miss)
        if not JIT and not shaded:          # scalar variants: nothing more to light on a miss
            return emission, channels
        bsdf = si.bsdf(ray)
        # Σ_lights f cos θ L_light V, at each point the shading mode lights (one for phong shading)
        contexts = [mi.BSDFContext()] + self._lobe_contexts()
        sums = [mi.Spectrum(emission)] + [mi.Spectrum(0.0) for _ in contexts[1:]]   # image, lobe AOVs (+= in place: a copy)
        for point, weight in shading.POINTS[self.shading](scene, si, ray, shaded):
            for k, direct in enumerate(self._direct(scene, sampler, point, bsdf, contexts, shaded, medium)):
                sums[k] += β * weight * direct
        result = sums[0]
        channels.update(self._lobe_channels(sums[1:]))
        if any(self.ambient) or "ambient" in self.aovs:   # two BSDF calls per sample: only when asked
            ambient_image = dr.select(shaded, β * self._k_a(bsdf, si, shaded), 0.0)   # k_a
            result += ambient_image * self.ambient_light.eval(si, shaded)            # k_a I_a
            channels["ambient"] = ambient_image * unit_light(si, shaded)             # the image for I_a = 1
        channels["normals"] = dr.select(shaded, si.sh_frame.n, 0.0)
        return result, channels

    # -- the pieces ------------------------------------------------------------------------

    def _emission(self, scene, si, camera_ray, active):
        """Radiance emitted towards the viewer by what the ray hit (or the environment)."""
        visible = active & logical_not(camera_ray & self.hide_emitters)
        emitter = si.emitter(scene)
        if no_emitter(emitter):
            return mi.Spectrum(0.0)
        return dr.select(visible, emitter.eval(si, visible), 0.0)

    def _direct(self, scene, sampler, si, bsdf, contexts, active, medium=None) -> list:
        """Σ over the lights of the scene at ``si`` (:func:`direct_light`), with this integrator's
        light samples, shadows and medium; without ``area_lights`` the emissive surfaces are not lights."""
        return direct_light(scene, si, bsdf, contexts, active, self._lights(scene), sampler=sampler,
                            light_samples=self.light_samples, shadows=self.shadows, medium=medium,
                            symbolic=not self._unrolled_lights)

    def _lights(self, scene) -> list:
        """The emitters that light surfaces: all of the scene's, or without ``area_lights`` all but the
        emissive surfaces (the lecture's k_e glows and lights nothing)."""
        if self.area_lights:
            return scene.emitters()
        return [e for e in scene.emitters() if not mi.has_flag(e.flags(), mi.EmitterFlags.Surface)]

    def _lobe_contexts(self) -> list:
        """One BSDF context per requested lobe AOV (``diffuse``, ``specular``), in LOBE_AOVS order."""
        out = []
        for name, flag in LOBE_AOVS.items():
            if name in self.aovs:
                ctx = mi.BSDFContext()
                ctx.type_mask = +flag
                out.append(ctx)
        return out

    def _lobe_channels(self, sums: list) -> dict:
        """The lobe AOVs by name, from the sums :meth:`_direct` made for :meth:`_lobe_contexts`."""
        names = [name for name in LOBE_AOVS if name in self.aovs]
        return dict(zip(names, sums))

    @staticmethod
    def _k_a(bsdf, si, active) -> mi.Spectrum:
        """k_a: the BSDF's ambient reflectance if it has one (``phong``), else its diffuse one."""
        # spectral variants: the attribute as a spectrum (eval_attribute_3 is an RGB triple there)
        attribute = bsdf.eval_attribute if mi.is_spectral else bsdf.eval_attribute_3
        return mi.Spectrum(dr.select(bsdf.has_attribute("ambient_reflectance", active),
                                     attribute("ambient_reflectance", si, active),
                                     bsdf.eval_diffuse_reflectance(si, active)))

    def _pack_aovs(self, channels: dict, depth, wavelengths) -> list:
        """The requested AOVs as the flat list of Floats Mitsuba expects (missing ones are 0);
        colours as linear sRGB (spectral variants: converted at the ray's wavelengths)."""
        out = []
        for name in self.aovs:
            if name == "depth":
                out.append(mi.Float(depth))
            else:
                value = channels.get(name, mi.Spectrum(0.0))
                if name != "normals":
                    value = to_rgb(value, wavelengths)
                out += [value[0], value[1], value[2]]
        return out

    def _has_media(self, scene) -> bool:
        return media.in_scene(scene)

    def _warn_non_meshes(self, scene):
        if self.shading == "phong" or scene is self._checked_scene:
            return
        self._checked_scene = scene
        names = tuple(shading.non_mesh_shapes(scene))
        if names and names not in self._warned:   # once per set of shapes, not per id(scene)
            self._warned.add(names)
            warnings.warn(f"{self.shading} shading needs triangle meshes; these shapes use phong "
                          f"shading instead: {', '.join(names)}", stacklevel=2)

    def to_string(self):
        """A one-line description. See :meth:`mitsuba.Object.to_string`."""
        return (f"LocalIntegrator[shading={self.shading}, shadows={self.shadows}, "
                f"ambient={self.ambient}, light_samples={self.light_samples}, area_lights={self.area_lights}, "
                f"specular_depth={self.specular_depth}]")


_ALMOST_ONE = 1.0 - 2.0 ** -24     # the largest float below 1: the BSDF's second lobe (refraction) where it has one


def _highest_bit(mask):
    """Index of the highest set bit of a UInt32 (0 for 0): the deepest level still open."""
    if JIT:
        return dr.select(mask == 0, mi.UInt32(0), mi.UInt32(31) - dr.lzcnt(mask))
    return max(int(mask).bit_length() - 1, 0)


def register() -> None:
    mi.register_integrator("local", lambda props: LocalIntegrator(props))
