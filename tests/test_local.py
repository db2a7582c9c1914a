"""The local integrator and the cosine spotlight: cross-checks with Mitsuba, closed forms, shading modes."""

import math
from pathlib import Path

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from mitsuba_scenes.validation import pixel_positions
from stats import pixel_welch_test

T = mi.ScalarTransform4f
DATA = Path(mitsuba_scenes.__file__).parent / "data"
ALPHA = 0.01          # family-wise false-alarm rate of each test, Šidák-corrected per channel
# Power, measured: with these renders the ≥ 99.5 % criterion fails for local scaled by 1.02 on the
# point-lit box (97.2 % pass) and by 1.05 on the area-lit one (95.0 %).
SEEDS = range(8)


def renders(scene_dict, integrator, spp, seeds=SEEDS, seed_offset=0):
    scene = mi.load_dict(scene_dict)
    integ = mi.load_dict(integrator) if isinstance(integrator, dict) else integrator
    return [np.array(mi.render(scene, integrator=integ, spp=spp, seed=s + seed_offset)) for s in seeds]


def cornell(light=None, **params):
    scene = mitsuba_scenes.build("cornell-box-point" if light else "cornell-box", resolution=24,
                                 material="mitsuba", **params)
    if light:
        scene["light"] = light
    return scene


SPOT = {"type": "spot", "to_world": T().look_at(origin=[0.2, 0.9, 0.3], target=[0, -1, 0], up=[0, 0, 1]),
        "cutoff_angle": 40.0, "beam_width": 25.0, "intensity": {"type": "rgb", "value": [6, 5, 4]}}
COSINE_SPOT = {"type": "cosine_spot", "position": [0.2, 0.9, 0.3], "direction": [-0.1, -1, -0.2],
               "exponent": 8.0, "cutoff_angle": 60.0, "intensity": {"type": "rgb", "value": [12, 9, 6]}}
CROSS_CHECK_SCENES = {
    "point, diffuse": lambda: cornell(light=mitsuba_scenes.parts.point_light([0, 0.8, 0], [2, 1.5, 1])),
    "area, roughplastic": lambda: cornell(box_specular=0.3, box_exponent=20),
    "spot, roughplastic": lambda: cornell(light=SPOT, box_specular=0.3, box_exponent=20),
    "cosine_spot, phong": lambda: {**mitsuba_scenes.build("cornell-box-point", resolution=24,
                                                          box_specular=0.3), "light": COSINE_SPOT},
}


@pytest.mark.parametrize("name", CROSS_CHECK_SCENES)
def test_local_equals_mitsuba_direct_and_path_depth_2(name):
    scene = CROSS_CHECK_SCENES[name]()
    local = renders(scene, {"type": "local"}, spp=16)
    direct = renders(scene, {"type": "direct", "emitter_samples": 1}, spp=64, seed_offset=1000)
    path2 = renders(scene, {"type": "path", "max_depth": 2}, spp=64, seed_offset=2000)
    for reference in (direct, path2):
        fraction, _ = pixel_welch_test(local, reference, alpha=ALPHA)
        assert fraction >= 0.995, (name, fraction)
    # and the comparison is not vacuous: the image is lit
    assert np.mean(local) > 0.02


def test_cosine_spot_works_in_the_light_tracer():
    scene = CROSS_CHECK_SCENES["cosine_spot, phong"]()
    path = renders(scene, {"type": "path", "max_depth": 3}, spp=64)
    ptracer = renders(scene, {"type": "ptracer", "max_depth": 3}, spp=64, seed_offset=500)
    fraction, _ = pixel_welch_test(ptracer, path, alpha=ALPHA)
    assert fraction >= 0.995, fraction
    assert np.mean(path) > 0.02


# -- closed forms on the lit plane ------------------------------------------------------

EXTENT = 0.0005   # a tiny patch: a pixel's footprint is too small for pixel jitter to matter at 1e-4


def plane_scene(lights, albedo=0.6, offset=(0.0, 0.0)):
    """A Lambertian plane z = 0 (Mitsuba diffuse) seen from above around ``offset``, with ``lights``."""
    res = 12
    scene = {
        "type": "scene",
        "sensor": {"type": "orthographic",
                   "to_world": T().look_at(origin=[offset[0], offset[1], 5], target=[offset[0], offset[1], 0],
                                           up=[0, 1, 0]).scale([EXTENT, EXTENT, 1]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"},
                            "pixel_format": "rgb"},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "plane": {"type": "rectangle", "to_world": T().scale([20, 20, 1]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [albedo] * 3}}},
    }
    for i, light in enumerate(lights):
        scene[f"light{i}"] = light
    xy = pixel_positions((res, res), EXTENT, subsamples=6) + np.array(offset)
    points = np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)
    return scene, points


def lambert(points, albedo, irradiance):
    return (albedo / math.pi * irradiance).mean(axis=2)


def point_irradiance(points, position, intensity):
    to_light = np.array(position) - points
    d2 = np.sum(to_light ** 2, axis=-1)
    cos_theta = to_light[..., 2] / np.sqrt(d2)
    return intensity * cos_theta / d2


def local_image(scene, **options):
    return np.array(mi.render(mi.load_dict(scene), integrator=mi.load_dict({"type": "local", **options}),
                              spp=4))[:, :, 0]


def test_plane_under_one_and_three_point_lights():
    lights = [((0.3, -0.2, 1.0), 5.0), ((-1.0, 0.5, 0.7), 2.0), ((0.1, 1.2, 2.0), 9.0)]
    dicts = [{"type": "point", "position": list(p), "intensity": {"type": "rgb", "value": [i] * 3}}
             for p, i in lights]
    scene, points = plane_scene(dicts[:1])
    expected = lambert(points, 0.6, point_irradiance(points, *lights[0]))
    assert np.allclose(local_image(scene), expected, rtol=1e-4)
    scene, points = plane_scene(dicts)
    expected = lambert(points, 0.6, sum(point_irradiance(points, p, i) for p, i in lights))
    assert np.allclose(local_image(scene), expected, rtol=1e-4)


def test_plane_under_a_directional_light():
    direction = np.array([0.3, -0.4, -1.0])        # where the light travels
    scene, points = plane_scene([{"type": "directional", "direction": direction.tolist(),
                                  "irradiance": {"type": "rgb", "value": [3.0] * 3}}])
    cos_theta = -direction[2] / np.linalg.norm(direction)
    expected = 0.6 / math.pi * 3.0 * cos_theta
    assert np.allclose(local_image(scene), expected, rtol=1e-4)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.5, 0.2), (1.2, -0.8)])
def test_plane_under_the_cosine_spot(offset):
    position, axis, e, intensity = np.array([0.1, 0.0, 1.5]), np.array([0.2, 0.1, -1.0]), 6.0, 8.0
    scene, points = plane_scene([{"type": "cosine_spot", "position": position.tolist(),
                                  "direction": axis.tolist(), "exponent": e,
                                  "intensity": {"type": "rgb", "value": [intensity] * 3}}], offset=offset)
    leaving = points - position
    cos_phi = np.sum(leaving * axis / np.linalg.norm(axis), axis=-1) / np.linalg.norm(leaving, axis=-1)
    expected = lambert(points, 0.6, point_irradiance(points, position, intensity) * cos_phi ** e)
    image = local_image(scene)
    assert np.allclose(image, expected, rtol=1e-4)
    assert image.min() > 0


def test_cosine_spot_cutoff_is_dark_outside_the_cone():
    scene, _ = plane_scene([{"type": "cosine_spot", "position": [0, 0, 1], "direction": [0, 0, -1],
                             "exponent": 1.0, "cutoff_angle": 30.0}], offset=(1.0, 0.0))   # 45° off-axis
    assert np.all(local_image(scene) == 0)


def test_shadows_off_lights_an_occluded_point_and_ambient_adds_ka_ia():
    light = {"type": "point", "position": [2, 0, 2], "intensity": {"type": "rgb", "value": [4.0] * 3}}
    scene, points = plane_scene([light])
    scene["blocker"] = {"type": "sphere", "center": [1, 0, 1], "radius": 0.2}   # out of the camera's view
    shadowed = local_image(scene)
    unshadowed = local_image(scene, shadows=False)
    assert np.all(shadowed == 0)
    assert np.allclose(unshadowed, lambert(points, 0.6, point_irradiance(points, (2, 0, 2), 4.0)), rtol=1e-4)
    # ambient: + k_a I_a exactly (k_a = the diffuse albedo 0.6 for Mitsuba's diffuse)
    assert np.allclose(local_image(scene, ambient=0.25), 0.6 * 0.25, rtol=1e-6)
    # with phong, k_a is its ambient_reflectance
    scene["plane"]["bsdf"] = {"type": "phong", "diffuse_reflectance": 0.6, "specular_reflectance": 0.0,
                              "ambient_reflectance": 0.3}
    assert np.allclose(local_image(scene, ambient="0.1,0.2,0.4"), 0.3 * 0.1, rtol=1e-6)


def test_multiple_lights_sum_linearly():
    a = mitsuba_scenes.parts.point_light([0.4, 0.7, 0.2], [2, 1, 1])
    b = mitsuba_scenes.parts.point_light([-0.5, 0.2, 0.6], [0.5, 1, 2])
    base = mitsuba_scenes.build("cornell-box-point", resolution=24, box_specular=0.3)
    del base["light"]
    images = {}
    for label, lights in (("a", [a]), ("b", [b]), ("ab", [a, b])):
        scene = dict(base, **{f"l{i}": light for i, light in enumerate(lights)})
        images[label] = renders(scene, {"type": "local"}, spp=4, seeds=[3])[0]
    assert np.allclose(images["ab"], images["a"] + images["b"], rtol=1e-5, atol=1e-7)
    assert images["a"].mean() > 0.01 and images["b"].mean() > 0.01


# -- flat, Gouraud and Phong shading on a 12-segment sphere -------------------------------

KD, KS, N = 0.5, 0.4, 20.0
LIGHT_POS, LIGHT_I = np.array([2.0, 3.0, -4.0]), 20.0
EYE = np.array([0.0, 0.0, -5.0])


@pytest.fixture(scope="module")
def coarse_sphere():
    scene = mi.load_dict({
        "type": "scene",
        "ball": {"type": "obj", "filename": str(DATA / "uv_sphere_12.obj"),
                 "bsdf": {"type": "phong", "diffuse_reflectance": KD, "specular_reflectance": KS, "exponent": N}},
        "light": {"type": "point", "position": LIGHT_POS.tolist(), "intensity": {"type": "rgb", "value": [LIGHT_I] * 3}},
    })
    mesh = scene.shapes()[0]
    params = mi.traverse(mesh)
    vertices = np.array(params["vertex_positions"]).reshape(-1, 3)
    normals = np.array(params["vertex_normals"]).reshape(-1, 3)
    faces = np.array(params["faces"]).reshape(-1, 3)
    rng = np.random.default_rng(5)
    targets = np.concatenate([rng.uniform(-0.95, 0.95, (3000, 2)), np.zeros((3000, 1))], axis=1)
    return scene, vertices, normals, faces, targets


def lighting(p, n, eye):
    """The normalized Phong model at points p with normals n, seen from eye (numpy, rows)."""
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    to_light = LIGHT_POS - p
    d2 = np.sum(to_light ** 2, axis=1)
    l = to_light / np.sqrt(d2)[:, None]
    e = eye - p
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    n_l, n_e = np.sum(n * l, axis=1), np.sum(n * e, axis=1)
    r = 2 * n_l[:, None] * n - l
    cos_a = np.maximum(np.sum(r * e, axis=1), 0)
    f = KD / math.pi + KS * (N + 2) / (2 * math.pi) * cos_a ** N
    return np.where((n_l > 0) & (n_e > 0), f * n_l * LIGHT_I / d2, 0.0)


def cast(scene, targets, shading):
    count = len(targets)
    origin = mi.Point3f(*[mi.Float(np.full(count, c)) for c in EYE])
    direction = targets - EYE
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    ray = mi.Ray3f(origin, mi.Vector3f(*[mi.Float(np.ascontiguousarray(direction[:, i])) for i in range(3)]))
    # no shadow rays: a coarse mesh shadows itself near the terminator (interpolated normals
    # face the light where the facets do not), which the numpy model below leaves out
    integrator = mi.load_dict({"type": "local", "shading": shading, "shadows": False})
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(0, count)
    value, valid, _ = integrator.sample(scene, sampler, ray, None, True)
    si = scene.ray_intersect(ray)
    return (np.array(value)[0], np.array(valid), np.array(si.prim_index), np.array(si.p).T,
            np.array(si.sh_frame.n).T)


def barycentric_np(p, a, b, c):
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = d00 * d11 - d01 ** 2
    wb, wc = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    return np.stack([1 - wb - wc, wb, wc], axis=1)


def test_phong_shading_lights_each_pixel_with_the_interpolated_normal(coarse_sphere):
    scene, *_, targets = coarse_sphere
    value, valid, _, p, shading_normal = cast(scene, targets, "phong")
    assert valid.mean() > 0.5
    expected = lighting(p[valid], shading_normal[valid], EYE)
    assert np.allclose(value[valid], expected, rtol=1e-4, atol=1e-6)


def test_flat_shading_is_constant_per_face(coarse_sphere):
    scene, vertices, normals, faces, targets = coarse_sphere
    value, valid, prim, p, _ = cast(scene, targets, "flat")
    tri = vertices[faces[prim[valid]]]
    centroid = tri.mean(axis=1)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    expected = lighting(centroid, face_n, EYE)
    assert np.allclose(value[valid], expected, rtol=1e-4, atol=1e-6)
    for face in np.unique(prim[valid]):
        on_face = value[valid][prim[valid] == face]
        assert np.ptp(on_face) <= 1e-5 * max(on_face.max(), 1e-3)


def test_gouraud_interpolates_the_lighting_at_the_vertices(coarse_sphere):
    scene, vertices, normals, faces, targets = coarse_sphere
    value, valid, prim, p, _ = cast(scene, targets, "gouraud")
    tri_index = faces[prim[valid]]
    weights = barycentric_np(p[valid], *(vertices[tri_index[:, k]] for k in range(3)))
    per_vertex = np.stack([lighting(vertices[tri_index[:, k]], normals[tri_index[:, k]], EYE)
                           for k in range(3)], axis=1)
    expected = np.sum(weights * per_vertex, axis=1)
    assert np.allclose(value[valid], expected, rtol=1e-4, atol=1e-6)


def test_gouraud_misses_the_highlight_that_phong_shading_shows(coarse_sphere):
    scene, *_, targets = coarse_sphere
    phong_value, valid, *_ = cast(scene, targets, "phong")
    gouraud_value, *_ = cast(scene, targets, "gouraud")
    # the classic artefact: the peak of the highlight falls inside a triangle, between vertices
    assert gouraud_value[valid].max() < 0.8 * phong_value[valid].max()


def test_flat_and_gouraud_warn_about_shapes_that_are_not_meshes():
    scene_dict = mitsuba_scenes.build("lit-plane", resolution=8)
    scene_dict["ball"] = {"type": "sphere", "center": [0, 0, 0.3], "radius": 0.2}   # analytic, no faces
    scene = mi.load_dict(scene_dict)
    for mode in ("flat", "gouraud"):
        integrator = mi.load_dict({"type": "local", "shading": mode})
        with pytest.warns(UserWarning, match="use phong shading instead: ball$"):
            np.array(mi.render(scene, integrator=integrator, spp=1))


# -- Whitted recursion -----------------------------------------------------------------------

def mirror_scene():
    """A camera looks at a mirror that reflects a diffuse quad lit by a point light."""
    return {
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 30,
                   "to_world": T().look_at(origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 24, "height": 24, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}},
        "mirror": {"type": "rectangle", "to_world": T().scale([2, 2, 1]),
                   "bsdf": {"type": "conductor", "material": "none"}},
        "quad": {"type": "rectangle",
                 "to_world": T().translate([0, 0, 6]).rotate([0, 1, 0], 180).scale([3, 3, 1]),
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.5, 0.3]}}},
        "light": {"type": "point", "position": [0, 1.0, 5.0], "intensity": {"type": "rgb", "value": [3.0] * 3}},
    }


def test_whitted_mirror_shows_the_quads_local_shading():
    scene = mirror_scene()
    whitted = renders(scene, {"type": "local", "specular_depth": 1}, spp=16)
    # Mitsuba's path with max_depth 3 follows camera → mirror → quad and lights the quad
    # directly, nothing more: the same estimate for this scene
    path = renders(scene, {"type": "path", "max_depth": 3}, spp=64, seed_offset=100)
    fraction, _ = pixel_welch_test(whitted, path, alpha=ALPHA)
    assert fraction >= 0.995, fraction
    assert np.mean(whitted) > 0.01
    # ray casting alone: a mirror reflects no light of a point light, so it is black
    cast_only = renders(scene, {"type": "local", "specular_depth": 0}, spp=4, seeds=[0])[0]
    assert np.all(cast_only == 0)


def test_whitted_glass_slab_transmits_per_fresnel():
    ior = 1.5
    scene = {
        "type": "scene",
        "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
                   .scale([0.5, 0.5, 1]),
                   "film": {"type": "hdrfilm", "width": 16, "height": 16, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}},
        "slab": {"type": "cube", "to_world": T().scale([2, 2, 0.1]),
                 "bsdf": {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}},
        "glow": {"type": "rectangle", "to_world": T().translate([0, 0, -1]).scale([3, 3, 1]),
                 "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0] * 3}}},
    }
    # Enter and leave the slab at normal incidence: T² with T = 1 − ((n−1)/(n+1))²;
    # internal reflections would need more than 2 specular bounces to reach the light.
    transmittance = (1 - ((ior - 1) / (ior + 1)) ** 2) ** 2
    images = renders(scene, {"type": "local", "specular_depth": 2}, spp=64, seeds=range(4))
    mean = np.mean(images)
    stderr = np.std(np.asarray(images).reshape(-1)) / math.sqrt(np.asarray(images).size / 3)
    assert abs(mean - transmittance) < 4 * stderr + 1e-4, (mean, transmittance)
    # with no recursion the glass itself is black: no local light on a delta BSDF
    assert np.all(renders(scene, {"type": "local"}, spp=4, seeds=[0])[0] == 0)


# -- AOVs and bad parameters ---------------------------------------------------------------------

def test_aovs_split_the_image_into_its_terms():
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box-point", resolution=16, box_specular=0.3))
    integrator = mi.load_dict({"type": "local", "ambient": 0.2, "aovs": "diffuse,specular,ambient,emission,depth"})
    names = integrator.aov_names()
    data = np.array(mi.render(scene, integrator=integrator, spp=4))
    rgb = data[:, :, :3]
    channel = {name: data[:, :, 3 + i] for i, name in enumerate(names)}
    part = lambda n: np.stack([channel[f"{n}.{c}"] for c in "RGB"], axis=2)  # noqa: E731
    total = part("diffuse") + part("specular") + 0.2 * part("ambient") + part("emission")
    assert np.allclose(rgb, total, rtol=1e-4, atol=1e-6)
    assert part("specular").max() > 0 and part("diffuse").max() > 0
    assert channel["depth"].max() > 3.0          # the back wall is about 4.9 away


@pytest.mark.parametrize("options, message", [
    ({"shading": "toon"}, "unknown shading 'toon'"),
    ({"ambient": -0.1}, "ambient must be >= 0"),
    ({"specular_depth": -1}, "specular_depth must be >= 0"),
    ({"light_samples": 0}, "light_samples must be >= 1"),
    ({"aovs": "albedo"}, "unknown aov albedo"),
])
def test_bad_parameters_are_clear_errors(options, message):
    with pytest.raises(Exception, match=message):
        mi.load_dict({"type": "local", **options})


def test_cosine_spot_bad_parameters():
    with pytest.raises(Exception, match="exponent must be >= 0"):
        mi.load_dict({"type": "cosine_spot", "exponent": -1.0})
    with pytest.raises(Exception, match="cutoff_angle"):
        mi.load_dict({"type": "cosine_spot", "cutoff_angle": 0.0})



@pytest.mark.parametrize("environment", ["constant", "envmap"])
def test_a_convex_object_under_a_uniform_sky_reflects_its_albedo(environment):
    # nothing occludes a convex object's view of the sky: L = ρ · L_sky, with no interreflection
    sky = {"type": "constant", "radiance": {"type": "rgb", "value": [1.0] * 3}} if environment == "constant" \
        else {"type": "envmap", "bitmap": mi.Bitmap(np.ones((16, 32, 3), dtype=np.float32))}
    scene = {"type": "scene", "sky": sky,
             "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5] * 3}}},
             "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
                        .scale([0.5, 0.5, 1]),
                        "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}},
                        "sampler": {"type": "independent"}}}
    images = np.asarray(renders(scene, {"type": "local", "light_samples": 4}, spp=32, seeds=range(4)))
    values = images.reshape(-1)
    stderr = values.std() / math.sqrt(values.size / 3)
    assert abs(values.mean() - 0.5) < 4 * stderr + 1e-3, (values.mean(), stderr)


def test_cosine_spot_to_world_equals_position_and_direction():
    position, target = [0.3, -0.2, 1.5], [0.5, 0.1, 0.0]
    direction = [t - p for t, p in zip(target, position)]
    by_vectors = {"type": "cosine_spot", "position": position, "direction": direction, "exponent": 4.0}
    by_transform = {"type": "cosine_spot", "exponent": 4.0,
                    "to_world": T().look_at(origin=position, target=target, up=[0, 1, 0])}
    images = [local_image(plane_scene([light], offset=(0.4, 0.0))[0]) for light in (by_vectors, by_transform)]
    assert np.allclose(images[0], images[1], rtol=1e-5) and images[0].min() > 0


def test_depth_aov_is_the_distance_to_the_first_hit():
    # orthographic camera at z = 5 looking at the plane z = 0; camera rays start at the near clip
    # plane (0.01), so, like Mitsuba's own depth AOV, every pixel reads 4.99
    scene, _ = plane_scene([])
    integrator = mi.load_dict({"type": "local", "aovs": "depth,normals"})
    data = np.array(mi.render(mi.load_dict(scene), integrator=integrator, spp=1))
    names = integrator.aov_names()
    assert names == ["depth", "normals.R", "normals.G", "normals.B"]
    assert np.allclose(data[:, :, 3], 4.99, rtol=1e-5)
    assert np.allclose(data[:, :, 6], 1.0, rtol=1e-5)            # the plane's normal is +z


# -- Whitted as the lecture draws it: both rays at glass, no random choice -------------------------

def _mirror_and_glass(res=32):
    scene = mitsuba_scenes.build("mirror-and-glass", resolution=res)
    assert scene["light"]["type"] == "point"             # a delta light: no light sampling noise
    return scene


def _through_pixel_centres(integrator, scene, seed):
    """The integrator's radiance along one camera ray through each pixel's centre, its sampler seeded
    with ``seed``: no pixel jitter, so only the integrator's own random choices can vary."""
    sensor = scene.sensors()[0]
    width, height = sensor.film().crop_size()
    index = dr.arange(mi.UInt32, width * height)
    centre = mi.Point2f((mi.Float(index % width) + 0.5) / width, (mi.Float(index // width) + 0.5) / height)
    ray, _ = sensor.sample_ray(0.0, 0.5, centre, mi.Point2f(0.5))
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, width * height)
    radiance, _, _ = integrator.sample(scene, sampler, ray)
    return np.array(mi.Color3f(radiance)).T.reshape(height, width, 3)


def _stochastic_whitted(depth):
    integrator = mi.load_dict({"type": "local", "specular_depth": depth})
    integrator._stochastic_whitted = True
    return integrator


def test_whitted_traces_both_rays_so_two_seeds_give_one_image():
    scene = mi.load_dict(_mirror_and_glass())
    split = mi.load_dict({"type": "local", "specular_depth": 8})
    a, b = (_through_pixel_centres(split, scene, seed) for seed in (0, 1))
    assert np.max(np.abs(a - b)) <= 1e-6 * max(np.max(a), 1.0)
    assert np.mean(a) > 0.05
    # the random choice of before differs between the seeds on the glass ball
    chosen = _stochastic_whitted(8)
    a, b = (_through_pixel_centres(chosen, scene, seed) for seed in (0, 1))
    assert np.mean(np.abs(a - b) > 1e-3) > 0.01


def test_split_whitted_has_the_mean_of_the_random_choice():
    """Welch per pixel (α = 0.01, Šidák-corrected): 4 renders of each at 32 spp (pixel jitter is the split
    one's only noise); and the image means within 1 %."""
    scene = _mirror_and_glass()
    split = renders(scene, {"type": "local", "specular_depth": 4}, spp=32, seeds=range(4))
    chosen = renders(scene, _stochastic_whitted(4), spp=32, seeds=range(4), seed_offset=100)
    fraction, _ = pixel_welch_test(split, chosen, alpha=ALPHA)
    assert fraction > 0.995
    assert np.mean(split) == pytest.approx(np.mean(chosen), rel=0.01)
