"""``local`` under many lights: one symbolic loop over the lights (local_shading/direct.py).

The loop gives the image the unrolled Python loop gives, bit for bit (the unrolled loop is what
scalar variants run and what ``local`` traced before); the kernel's size does not grow with the
number of lights; and 128 lights still sum as the closed form says."""

import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from mitsuba_scenes import parts
from test_local import lambert, plane_scene, point_irradiance

RES, SPP, SEED = 16, 2, 5


def _lights(count, mixed=False) -> dict:
    """The point-lit Cornell box with ``count`` lights at seeded places: point lights, or with
    ``mixed`` every fourth a point, a cosine_spot, a Mitsuba spot and a directional light."""
    scene = mitsuba_scenes.build("cornell-box-point", resolution=RES, box_specular=0.3)
    del scene["light"]
    rng = np.random.default_rng(count)
    for i in range(count):
        p = [float(rng.uniform(-0.8, 0.8)), float(rng.uniform(0.0, 0.9)), float(rng.uniform(-0.8, 0.8))]
        kind = i % 4 if mixed else 0
        if kind == 0:
            scene[f"l{i}"] = parts.point_light(p, float(rng.uniform(0.1, 1.0)))
        elif kind == 1:
            scene[f"l{i}"] = {"type": "cosine_spot", "position": p, "direction": [0.1, -1, 0.05],
                              "exponent": 4.0, "cutoff_angle": 70.0, "intensity": parts.rgb([1, 0.5, 0.3])}
        elif kind == 2:
            scene[f"l{i}"] = {"type": "spot", "cutoff_angle": 40.0, "intensity": parts.rgb([2, 2, 1]),
                              "to_world": mi.ScalarTransform4f().look_at(origin=p, target=[0, -1, 0], up=[0, 0, 1])}
        else:
            scene[f"l{i}"] = {"type": "directional", "direction": [0.2, -1, 0.3], "irradiance": parts.rgb([0.1, 0.2, 0.1])}
    return scene


def _area_point_and_sky() -> dict:
    """Delta lights between lights with an area: the area light, a point light, an environment."""
    scene = mitsuba_scenes.build("cornell-box", resolution=RES)
    scene["point"] = parts.point_light([0.3, 0.5, 0.2], 0.5)
    scene["sky"] = {"type": "constant", "radiance": parts.rgb([0.05, 0.05, 0.1])}
    return scene


AOVS = "diffuse,specular,ambient,emission,normals,depth"
CASES = {
    "multiple-lights, gouraud, ambient, aovs": (lambda: mitsuba_scenes.build("multiple-lights", resolution=RES),
                                                {"shading": "gouraud", "ambient": 0.1, "aovs": AOVS}),
    "16 lights of four kinds, whitted": (lambda: _lights(16, mixed=True), {"specular_depth": 2, "ambient": 0.05}),
    "area + point + sky, 3 light samples, flat": (_area_point_and_sky, {"light_samples": 3, "shading": "flat",
                                                                       "aovs": "diffuse,specular"}),
    "area + point + sky, stratified sampler": (_area_point_and_sky, {"light_samples": 2}),
    "cornell-box: one area light, 3 light samples": (lambda: mitsuba_scenes.build("cornell-box", resolution=RES),
                                                     {"light_samples": 3, "ambient": 0.02}),
    "fog, exp2": (lambda: mitsuba_scenes.build("fog", resolution=RES), {"fog": "exp2", "fog_colour": 0.2}),
    "mirror-and-glass, whitted": (lambda: mitsuba_scenes.build("mirror-and-glass", resolution=RES),
                                  {"specular_depth": 4}),
}


def _render(scene_dict, options, unrolled=False, spp=SPP):
    integrator = mi.load_dict({"type": "local", **options})
    integrator._unrolled_lights = unrolled
    return np.array(mi.render(mi.load_dict(scene_dict), integrator=integrator, spp=spp, seed=SEED))


@pytest.mark.filterwarnings("ignore:gouraud shading needs triangle meshes")
@pytest.mark.parametrize("case", CASES)
def test_the_symbolic_loop_gives_the_unrolled_loops_image_bit_for_bit(case):
    build, options = CASES[case]
    scene = build()
    if "stratified" in case:          # a sampler whose dimension index moves on every draw
        scene["sensor"]["sampler"] = {"type": "stratified", "sample_count": 4}
    symbolic, unrolled = _render(scene, options), _render(scene, options, unrolled=True)
    assert symbolic.shape == unrolled.shape
    assert np.array_equal(symbolic.view(np.uint32), unrolled.view(np.uint32)), \
        f"{np.sum(symbolic != unrolled)} values differ, at most by {np.nanmax(np.abs(symbolic - unrolled)):.3g}"
    assert np.mean(symbolic[..., :3]) > 1e-3          # lit: the comparison is not of two black images


_OPERATIONS_CHILD = r"""
import json, sys
import drjit as dr, mitsuba as mi, numpy as np
import test_local_lights as t
out = []
for unrolled in (False, True):
    for n in (2, 16):
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            t._render(t._lights(n), {}, unrolled=unrolled, spp=1)
            history = dr.kernel_history()
        out.append(max(k["operation_count"] for k in history if k["type"] == dr.KernelType.JIT))
print(json.dumps(out))
"""


def test_the_kernel_does_not_grow_with_the_number_of_lights():
    """The operation count of the largest kernel of a first render, at 2 and 16 point lights. In a
    child process: a virtual call traces every emitter alive, so the emitters of other tests' scenes
    (area lights, skies) would add their code, and the garbage collector would change it between
    the two renders."""
    import json
    import os
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _OPERATIONS_CHILD], capture_output=True, text=True, timeout=600,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr[-2000:]
    symbolic_2, symbolic_16, unrolled_2, unrolled_16 = json.loads(out.stdout.strip().splitlines()[-1])
    assert symbolic_16 == symbolic_2, (symbolic_2, symbolic_16)
    # the count does see lights where the loop is unrolled: tens of operations per light
    assert unrolled_16 - unrolled_2 > 14 * 20, (unrolled_2, unrolled_16)


def test_128_lights_on_a_plane_sum_as_the_closed_form():
    rng = np.random.default_rng(7)
    lights = [((float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(0.3, 2.0))),
               float(rng.uniform(0.05, 0.5))) for _ in range(128)]
    scene, points = plane_scene([{"type": "point", "position": list(p), "intensity": parts.rgb(i)}
                                 for p, i in lights])
    image = _render(scene, {}, spp=4)[:, :, 0]
    expected = lambert(points, 0.6, sum(point_irradiance(points, p, i) for p, i in lights))
    assert np.allclose(image, expected, rtol=1e-4)


def test_n_identical_point_lights_are_n_times_one():
    light = {"type": "point", "position": [0.2, -0.3, 1.1], "intensity": parts.rgb(0.7)}
    one, points = plane_scene([light])
    many, _ = plane_scene([light] * 32)
    single, summed = _render(one, {})[:, :, 0], _render(many, {})[:, :, 0]
    assert np.allclose(single, lambert(points, 0.6, point_irradiance(points, (0.2, -0.3, 1.1), 0.7)), rtol=1e-4)
    assert np.allclose(summed, 32 * single, rtol=1e-5)
    assert single.min() > 0 and math.isfinite(float(summed.max()))


_SCALAR_CHILD = r"""
import json, sys
import local_shading, mitsuba as mi, numpy as np, mitsuba_scenes
out = []
for name, options in json.loads(sys.argv[1]):
    scene = mi.load_dict(mitsuba_scenes.build(name, resolution=8))
    image = mi.render(scene, integrator=mi.load_dict({"type": "local", **options}), spp=16, seed=1)
    out.append(float(np.mean(np.array(image))))
print(json.dumps([mi.variant(), out]))
"""
SCALAR_CASES = [("multiple-lights", {}), ("mirror-and-glass", {"specular_depth": 4}), ("mirror-and-glass", {}),
                ("shading-modes", {"shading": "gouraud"}), ("shading-modes", {"shading": "flat"})]


def _means_in(variant):
    import json
    import os
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _SCALAR_CHILD, json.dumps(SCALAR_CASES)], capture_output=True,
                         text=True, timeout=600, env={**os.environ, "LIGHTGAP_VARIANT": variant,
                                                      "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr[-2000:]
    chosen, means = json.loads(out.stdout.strip().splitlines()[-1])
    assert chosen == variant
    return means


def test_scalar_variant_sums_lights_follows_mirrors_and_shades_gouraud_and_flat_as_llvm():
    """scalar_rgb runs the Python loop over the lights, Whitted's plain assignments and Gouraud's
    fallback for analytic shapes; its images have the llvm variant's mean within the pixel-sampling
    noise of 8x8 pixels at 16 spp (the two variants draw different samples: ≤ 3 % seen, 8 % allowed)."""
    scalar, llvm = _means_in("scalar_rgb"), _means_in("llvm_ad_rgb")
    for case, s, j in zip(SCALAR_CASES, scalar, llvm):
        assert abs(s - j) <= 0.08 * j, (case, s, j)
    whitted, plain = scalar[1], scalar[2]
    assert whitted > plain + 0.03          # the mirror ball shows the room instead of black
