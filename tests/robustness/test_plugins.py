"""Bad input to lightgap's Mitsuba plugins (phong, cosine_spot, local) and their edge cases.

Each test's docstring is one line, "input or fault -> expected behaviour": the catalogue's
README table is generated from them.
"""

import math

import mitsuba as mi
import numpy as np
import pytest

T = mi.ScalarTransform4f
ALBEDO = 0.6
INTENSITY = 5.0
FOOTPRINT = 1e-5        # the camera sees a tiny patch of the plane: one radiance, up to 1e-5


def plane_radiance(light: dict, x: float) -> np.ndarray:
    """``local``'s image of a tiny patch at (x, 0, 0) of a Lambertian plane z = 0 lit by ``light``."""
    scene = mi.load_dict({
        "type": "scene",
        "sensor": {"type": "orthographic",
                   "to_world": T().look_at(origin=[x, 0, 5], target=[x, 0, 0], up=[0, 1, 0])
                   .scale([FOOTPRINT, FOOTPRINT, 1]),
                   "film": {"type": "hdrfilm", "width": 4, "height": 4, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "plane": {"type": "rectangle", "to_world": T().scale([20, 20, 1]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [ALBEDO] * 3}}},
        "light": light})
    return np.array(mi.render(scene, integrator=mi.load_dict({"type": "local"}), spp=4))


def lambert_under_a_point(x: float, height: float) -> float:
    """L = ρ/π · I cos θ / d² at (x, 0, 0) under an isotropic point of intensity I at (0, 0, height)."""
    d2 = x * x + height * height
    return ALBEDO / math.pi * INTENSITY * (height / math.sqrt(d2)) / d2


# -- cosine_spot beyond 90° (issue 10, item 18) -------------------------------------------------

def spot_pointing_up(exponent: float, cutoff: float) -> dict:
    """A cosine_spot 1 above the plane with its axis pointing away from it (+z)."""
    return {"type": "cosine_spot", "position": [0, 0, 1], "direction": [0, 0, 1], "exponent": exponent,
            "cutoff_angle": cutoff, "intensity": {"type": "rgb", "value": [INTENSITY] * 3}}


def test_cosine_spot_exponent_0_cutoff_120_lights_up_to_the_cutoff():
    """cosine_spot exponent=0, cutoff_angle=120 pointing away from a plane -> I cos θ/d² where φ ≤ 120°, dark beyond."""
    light = spot_pointing_up(0.0, 120.0)
    # at x = 2.5 the light leaves at φ = 180° − atan(2.5) = 111.8°: inside the cutoff, cos^0 φ = 1
    assert np.allclose(plane_radiance(light, 2.5), lambert_under_a_point(2.5, 1.0), rtol=1e-4)
    # at x = 0.5, φ = 153.4° > 120°: outside
    assert np.all(plane_radiance(light, 0.5) == 0)


def test_cosine_spot_positive_exponent_sends_nothing_behind_it():
    """cosine_spot exponent=2, cutoff_angle=150, a point at φ = 112° -> black (max(cos φ, 0)^e = 0), not NaN."""
    image = plane_radiance(spot_pointing_up(2.0, 150.0), 2.5)
    assert np.all(image == 0)


@pytest.mark.parametrize("exponent, cutoff, power", [
    (0.0, 120.0, 2 * math.pi * (1 - math.cos(math.radians(120)))),   # uniform over the cap
    (0.0, 180.0, 4 * math.pi),                                        # a point light
    (3.0, 120.0, 2 * math.pi / 4),                                    # ∫ cos^3 φ dω over the hemisphere
])
def test_cosine_spot_light_paths_carry_the_closed_form_power(exponent, cutoff, power):
    """cosine_spot's sample_ray (ptracer) with a cutoff above 90° -> every ray inside the lit cone, weight = I ∫ falloff dω."""
    spot = mi.load_dict({**spot_pointing_up(exponent, cutoff), "intensity": {"type": "rgb", "value": [1.0] * 3}})
    n = 4096
    rng = np.random.default_rng(1)
    u = [mi.Point2f(mi.Float(rng.random(n)), mi.Float(rng.random(n))) for _ in range(2)]
    ray, weight = spot.sample_ray(mi.Float(0.0), mi.Float(rng.random(n)), u[0], u[1])
    cos_phi = np.array(ray.d)[2]
    lowest = math.cos(math.radians(cutoff)) if exponent == 0 else 0.0
    assert np.all(cos_phi >= lowest - 1e-6)
    assert np.allclose(np.array(weight), power, rtol=1e-5)
    # and the directions follow the falloff: E[cos φ] of the density ∝ cos^e φ on [lowest, 1]
    e1 = exponent + 1
    expected_mean = (e1 / (e1 + 1)) * (1 - lowest ** (e1 + 1)) / (1 - lowest ** e1)
    assert abs(cos_phi.mean() - expected_mean) < 5 * cos_phi.std() / math.sqrt(n)


# -- plugin errors in a user's XML, booleans as booleans (issue 10, item 10) ----------------------

def load_xml(body: str):
    return mi.load_string(f'<scene version="3.0.0">{body}</scene>')


BAD_PLUGINS = {
    "phong exponent 0": ('<shape type="sphere"><bsdf type="phong" id="floor"><float name="exponent" value="0"/>'
                         '</bsdf></shape>', "phong BSDF 'floor': exponent must be a positive number, got 0"),
    "phong exponent -1": ('<bsdf type="phong" id="floor"><float name="exponent" value="-1"/></bsdf>',
                          "phong BSDF 'floor': exponent must be a positive number, got -1"),
    "phong k_d + k_s > 1": ('<bsdf type="phong" id="floor"><rgb name="diffuse_reflectance" value="0.8"/>'
                            '<float name="specular_reflectance" value="0.5"/></bsdf>',
                            "phong BSDF 'floor': diffuse_reflectance + specular_reflectance = 1.3 > 1 is not "
                            "energy conserving (lower one, or set normalized=false)"),
    "phong unknown lobe": ('<bsdf type="phong" id="floor"><string name="lobe" value="cook-torrance"/></bsdf>',
                           "phong BSDF 'floor': unknown lobe 'cook-torrance' (valid: phong, blinn)"),
    "cosine_spot zero direction": ('<emitter type="cosine_spot" id="spot"><vector name="direction" value="0,0,0"/>'
                                   '</emitter>',
                                   "cosine_spot 'spot': direction must be a non-zero finite vector, got (0, 0, 0)"),
    "phong normalized=maybe": ('<bsdf type="phong" id="floor"><string name="normalized" value="maybe"/></bsdf>',
                               "phong BSDF 'floor': normalized must be true or false, got 'maybe'"),
    "local shadows=perhaps": ('<integrator type="local"><string name="shadows" value="perhaps"/></integrator>',
                              "local integrator: shadows must be true or false, got 'perhaps'"),
}


@pytest.mark.parametrize("case", BAD_PLUGINS)
def test_a_bad_plugin_parameter_in_xml_gives_the_plugins_own_one_line_message(case):
    """phong exponent ≤ 0, k_d+k_s > 1, unknown lobe, zero spot direction, a non-boolean in XML -> the plugin's own one-line message, recoverable with errors.plugin_error."""
    from local_shading.errors import InputError, plugin_error
    body, message = BAD_PLUGINS[case]
    with pytest.raises(Exception) as info:
        load_xml(body)
    recovered = plugin_error(info.value)
    assert isinstance(recovered, InputError)
    assert str(recovered) == message
    assert "\n" not in message and len(message) < 160


def test_string_false_in_xml_is_read_as_false():
    """<string name="normalized" value="false"/> and <string name="shadows" value="false"/> -> false (not bool("false"))."""
    from local_shading.local import LocalIntegrator
    # k_d + k_s = 1.7 is refused in normalized mode: loading it at all shows "false" was read as false
    scene = load_xml('<shape type="sphere"><bsdf type="phong"><string name="normalized" value="false"/>'
                     '<float name="diffuse_reflectance" value="0.9"/><float name="specular_reflectance" '
                     'value="0.8"/></bsdf></shape>')
    assert scene.shapes()[0].bsdf().normalized is False
    integrator = mi.load_string('<integrator version="3.0.0" type="local"><string name="shadows" value="false"/>'
                                '<string name="hide_emitters" value="off"/></integrator>')
    assert isinstance(integrator, LocalIntegrator)
    assert integrator.shadows is False and integrator.hide_emitters is False
    upper = load_xml('<shape type="sphere"><bsdf type="phong"><string name="normalized" value="TRUE"/></bsdf></shape>')
    assert upper.shapes()[0].bsdf().normalized is True



def _triangle_without_normals(name: str):
    props = mi.Properties()
    props["bsdf"] = mi.load_dict({"type": "diffuse"})
    mesh = mi.Mesh(name, 3, 1, props, has_vertex_normals=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float([-0.5, -0.5, 1.0, 0.5, -0.5, 1.0, 0.0, 0.5, 1.0])
    params["faces"] = mi.UInt32([0, 2, 1])          # facing the camera at the origin (it looks along +z)
    params.update()
    return mesh


@pytest.mark.parametrize("shading", ["flat", "gouraud"])
def test_flat_and_gouraud_shading_survive_meshes_without_normals(shading):
    """flat/gouraud local with a mesh without vertex normals in the scene, or merely alive elsewhere -> renders (was: 'gather from an empty array')."""
    import mitsuba_scenes
    elsewhere = _triangle_without_normals("elsewhere")        # e.g. left over by another plugin  # noqa: F841
    scene = mi.load_dict(mitsuba_scenes.build("shading-modes", resolution=12))
    image = np.array(mi.render(scene, integrator=mi.load_dict({"type": "local", "shading": shading}), spp=1))
    assert np.all(np.isfinite(image)) and image.mean() > 0
    with_one = mi.load_dict({"type": "scene", "tri": _triangle_without_normals("tri"),
                             "light": {"type": "point", "position": [0, 0, 0]},
                             "sensor": {"type": "perspective", "fov": 60,
                                        "film": {"type": "hdrfilm", "width": 8, "height": 8}}})
    lit = np.array(mi.render(with_one, integrator=mi.load_dict({"type": "local", "shading": shading}), spp=1))
    assert lit.max() > 0 and np.all(np.isfinite(lit))


# -- FLIP against a black reference (issue 10, item 15) ----------------------------------------

def test_black_reference_leaves_flip_undefined_and_reports_every_other_metric():
    """metrics.compute(black reference, test, "all") -> FLIP and missing energy undefined (NaN with the reason; missing reflected too: no emitter mask), every other metric a number."""
    from compare import metrics
    black = np.zeros((16, 16, 3), dtype=np.float32)
    values = metrics.compute(black, np.full_like(black, 0.2), "all")
    undefined = {name for name, value in values.items() if math.isnan(value)}
    assert undefined == {"flip", "missing_energy", "missing_reflected"}
    assert "the reference is black" in values["flip"].reason
    assert "no first-hit emitter mask" in values["missing_reflected"].reason
    assert set(values) == set(metrics.METRICS)


def test_diff_against_a_black_reference_still_prints_every_metric(tmp_path, capsys):
    """lightgap diff black.exr test.exr --metrics all -> exit 0, FLIP shown as undefined with the reason, the others as numbers."""
    from compare.cli import main
    from compare.image.io import write_exr
    black = np.zeros((16, 16, 3), dtype=np.float32)
    write_exr(tmp_path / "black.exr", black)
    write_exr(tmp_path / "test.exr", np.full_like(black, 0.2))
    assert main(["diff", str(tmp_path / "black.exr"), str(tmp_path / "test.exr"), "--metrics", "all"]) == 0
    lines = {line.split()[0]: line.split(None, 1)[1] for line in capsys.readouterr().out.splitlines() if line.strip()}
    assert lines["flip"].startswith("undefined") and "the reference is black" in lines["flip"]
    assert lines["missing_reflected"].startswith("undefined")      # two image files carry no emitter mask
    numbers = {name: float(text) for name, text in lines.items()
               if name not in ("flip", "missing_energy", "missing_reflected")}
    assert numbers["mse"] == pytest.approx(0.04, rel=1e-5) and all(math.isfinite(v) for v in numbers.values())


# -- determinism (issue 10, item 17) -----------------------------------------------------------

PTRACER_RELATIVE_BOUND = 1e-5     # README and DESIGN state this bound; measured ≤ 2.3e-6 at 256 spp


def test_ptracer_repeats_within_the_rounding_of_its_film_sums():
    """ptracer twice with one seed -> pixels differ only by float rounding of the film's sums (≤ 1e-5 relative)."""
    from compare import render
    a, b = (render("cornell-box", "ptracer", spp=16, seed=5, resolution=24).image for _ in range(2))
    bound = PTRACER_RELATIVE_BOUND * np.maximum(np.abs(a), np.abs(b))
    assert np.all(np.abs(a - b) <= bound)


def test_ptracer_with_one_thread_repeats_bit_for_bit():
    """ptracer with drjit on one thread, twice with one seed -> the same image bit for bit (the order of the film's adds is fixed)."""
    import drjit as dr
    from compare import render
    threads = dr.thread_count()
    dr.set_thread_count(1)
    try:
        a, b = (render("cornell-box", "ptracer", spp=8, seed=5, resolution=16).image for _ in range(2))
    finally:
        dr.set_thread_count(threads)
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32))


def _other_methods():
    from compare.engine import methods
    # a method that takes an argument (depth:K, voldepth:K) is tried with K = 3
    return [f"{name}:3" if methods.SPECS[name].argument else name for name in methods.NAMES if name != "ptracer"]


# raster fails on the area-lit box today (its scene extraction calls Emitter.shape(), which Mitsuba
# 3.9's Python Emitter lacks): its determinism is checked on the point-lit box
SCENE_FOR = {"raster": "cornell-box-point"}


@pytest.mark.parametrize("method", _other_methods())
def test_every_other_method_repeats_bit_for_bit(method):
    """any method but ptracer, twice with one scene and seed -> the same image bit for bit."""
    from compare import render
    scene = SCENE_FOR.get(method, "cornell-box")
    a, b = (render(scene, method, spp=4, seed=5, resolution=16).image for _ in range(2))
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
