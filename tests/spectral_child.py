"""Renders for tests/test_spectral.py, in a process of its own (the variant is per process and the
test session stays in llvm_ad_rgb). Prints one JSON object of measurements; asserts nothing."""

import json
import math
import sys

import numpy as np

import local_shading  # noqa: F401  (backend first)
import mitsuba as mi

from local_shading import plugins
from mitsuba_scenes import spectra

T = mi.ScalarTransform4f
CHROMATICITY_PAIRS = [("apple", "A"), ("green", "FL11"), ("purplish-blue", "D65")]
AGREEMENT_CASES = [("neutral-5", "E"), ("white-95", "E"), ("neutral-5", "D65"), ("apple", "D65")]


def patch_scene(surface: str, illuminant: str, res: int = 16, material: str = "phong") -> dict:
    """A flat patch z = 0 seen head-on by an orthographic camera, lit at normal incidence by a
    directional light whose irradiance is the illuminant's spectrum (luminance 1)."""
    reflectance = spectra.to_mitsuba(spectra.reflectance(surface))
    bsdf = {"type": "phong", "diffuse_reflectance": reflectance, "specular_reflectance": 0.0} \
        if material == "phong" else {"type": "diffuse", "reflectance": reflectance}
    return {
        "type": "scene",
        "sensor": {"type": "orthographic", "near_clip": 0.001,
                   "to_world": T().look_at(origin=[0, 0, 2], target=[0, 0, 0], up=[0, 1, 0]).scale([0.5, 0.5, 1]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}}},
        "patch": {"type": "rectangle", "bsdf": bsdf},
        "light": {"type": "directional", "direction": [0, 0, -1],
                  "irradiance": spectra.to_mitsuba(spectra.illuminant(illuminant))},
    }


def render(scene_dict, spp, integrator=None, seed=0):
    integrator = mi.load_dict(integrator or {"type": "local"})
    return np.array(mi.render(mi.load_dict(scene_dict), integrator=integrator, spp=spp, seed=seed), dtype=np.float64)


def stats(image):
    """Per-channel mean and standard error over pixels (each pixel an independent estimate)."""
    flat = image.reshape(-1, image.shape[-1])
    return flat.mean(axis=0).tolist(), (flat.std(axis=0, ddof=1) / math.sqrt(len(flat))).tolist()


def plane_closed_forms(spp):
    """The closed forms of tests/test_local.py's lit plane, as means over many pixels: the spectral
    variant's per-pixel values carry wavelength noise, their mean must not move."""
    out = {}
    direction = np.array([0.3, -0.4, -1.0])
    base = {"type": "scene",
            "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0],
                                                                         up=[0, 1, 0]).scale([0.001, 0.001, 1]),
                       "film": {"type": "hdrfilm", "width": 16, "height": 16, "rfilter": {"type": "box"}}},
            "plane": {"type": "rectangle", "to_world": T().scale([20, 20, 1]),
                      "bsdf": {"type": "phong", "diffuse_reflectance": 0.6, "specular_reflectance": 0.0}}}
    directional = {**base, "light": {"type": "directional", "direction": direction.tolist(),
                                     "irradiance": {"type": "rgb", "value": [3.0] * 3}}}
    out["directional"] = {"measured": stats(render(directional, spp)),
                          "expected": 0.6 / math.pi * 3.0 * (-direction[2] / np.linalg.norm(direction))}
    # cosine_spot straight above at height h, axis down: E = I / h² at the centre
    h, intensity = 1.5, 8.0
    spot = {**base, "light": {"type": "cosine_spot", "position": [0, 0, h], "direction": [0, 0, -1],
                              "exponent": 6.0, "intensity": {"type": "rgb", "value": [intensity] * 3}}}
    out["cosine_spot"] = {"measured": stats(render(spot, spp)), "expected": 0.6 / math.pi * intensity / h ** 2}
    return out


def main():
    spp = int(sys.argv[1]) if len(sys.argv) > 1 else 128
    out = {"start_variant": mi.variant(), "agreement": {}}
    rgb_variant = mi.variant()
    for surface, illuminant in AGREEMENT_CASES:
        out["agreement"][f"{surface}/{illuminant}"] = {"rgb": stats(render(patch_scene(surface, illuminant), spp))}
    plugins.use_variant(plugins.spectral_variant())
    out["spectral_variant"] = mi.variant()
    out["chromaticity"] = {}
    for surface, illuminant in CHROMATICITY_PAIRS:
        out["chromaticity"][f"{surface}/{illuminant}"] = stats(render(patch_scene(surface, illuminant), spp))
    for surface, illuminant in AGREEMENT_CASES:
        out["agreement"][f"{surface}/{illuminant}"]["spectral"] = stats(render(patch_scene(surface, illuminant), spp))
    out["planes"] = plane_closed_forms(spp)
    plugins.use_variant(rgb_variant)
    from compare.studies import spectral
    out["gap"] = {name: {k: v for k, v in spectral.rgb_vs_spectral(name, spp=64).items() if k in ("balls", "noise", "mean_delta_e")}
                  for name in ("D65", "FL2")}
    out["variant_after_gap"] = mi.variant()
    # back to RGB, then the scalar variants: the plugins follow every switch
    plugins.use_variant(rgb_variant)
    out["back_to_rgb"] = stats(render(patch_scene("neutral-5", "E", res=4), 4))[0]
    mi.set_variant("scalar_rgb")          # plain Mitsuba call: the variant callback re-registers
    out["scalar_rgb_phong"] = stats(render(patch_scene("neutral-5", "E", res=2), 2))[0]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
