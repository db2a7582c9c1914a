"""Radiosity: form factors against closed forms, the furnace, the sphere enclosure, the bounce ladder
against the path tracer, convergence with patch size, the displays, the first shot, bad options.

Monte Carlo tolerances are stated where they are used: a form factor estimated from R rays has
standard error sqrt(F(1-F)/R); tests allow 4 of them (two-sided alpha ~ 6e-5) or the stated 1%.
"""

import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import global_shading  # noqa: F401
import mitsuba_scenes
from compare import metrics
from global_shading.radiosity import form_factors, integrator as radiosity, patches as patches_mod, solve
from local_shading.errors import InputError

T = mi.ScalarTransform4f


def square(to_world, **extra):
    return {"type": "rectangle", "to_world": to_world, **extra}


def group_factor(p, F, a, b):
    """F from the patches of shape a to those of shape b (ids): the area-weighted mean of the rows of a."""
    shape = p.shape[p.triangle]
    a, b = p.shape_names.index(a), p.shape_names.index(b)
    A = p.patch_areas
    rows = F[shape == a][:, shape == b].sum(axis=1).A1
    return float((A[shape == a] * rows).sum() / A[shape == a].sum())


def estimate(scene_dict, rays, patch_size=10.0, seed=1):
    scene = mi.load_dict({"type": "scene", **scene_dict})
    p = patches_mod.build(scene, patch_size=patch_size)
    F, _ = form_factors.estimate(form_factors.Tracer(p), rays, seed)
    return p, F


RAYS = 400_000       # per patch: 4 sigma of F = 0.0686 is 0.27 %, below the 1 % asked


@pytest.mark.parametrize("distance, exact", [(1.0, 0.199825), (0.5, 0.415253), (2.0, 0.068590)])
def test_parallel_unit_squares(distance, exact):
    p, F = estimate({"a": square(T().scale([0.5, 0.5, 1])),
                     "b": square(T().translate([0, 0, distance]).rotate([1, 0, 0], 180).scale([0.5, 0.5, 1]))},
                    RAYS)
    assert group_factor(p, F, "a", "b") == pytest.approx(exact, rel=0.01)
    assert group_factor(p, F, "b", "a") == pytest.approx(exact, rel=0.01)


def test_perpendicular_unit_squares_sharing_an_edge():
    # a in z = 0 (normal +z), b in x = 0 (normal +x), sharing the edge x = z = 0
    p, F = estimate({"a": square(T().translate([0.5, 0.5, 0]).scale([0.5, 0.5, 1])),
                     "b": square(T().translate([0, 0.5, 0.5]).rotate([0, 1, 0], 90).scale([0.5, 0.5, 1]))},
                    RAYS)
    assert group_factor(p, F, "a", "b") == pytest.approx(0.200044, rel=0.01)


def test_coaxial_disks_radius_equal_to_distance():
    # exact for disks; the tessellated disks (56-gons at patch_size 0.15) lose 0.2 % of their area
    p, F = estimate({"a": {"type": "disk"},
                     "b": {"type": "disk", "to_world": T().translate([0, 0, 1]).rotate([1, 0, 0], 180)}},
                    rays=1000, patch_size=0.15)
    assert group_factor(p, F, "a", "b") == pytest.approx(0.381966, rel=0.01)


def _unsymmetric_pair():
    """A unit square and a tilted, offset 0.6 x 0.3 rectangle above it: no symmetry to hide an error."""
    return {"a": square(T().scale([0.5, 0.5, 1])),
            "b": square(T().translate([0.3, 0.2, 0.8]).rotate([1, 0, 0], 160).rotate([0, 0, 1], 25)
                        .scale([0.3, 0.15, 1]))}


def test_reciprocity_within_monte_carlo_error():
    """A_a F_ab = A_b F_ba: z = difference / its standard error (binomial counts), |z| < 4."""
    rays = 100_000
    p, F = estimate(_unsymmetric_pair(), rays)
    shape = p.shape[p.triangle]
    ia, ib = p.shape_names.index("a"), p.shape_names.index("b")
    area_a, area_b = p.patch_areas[shape == ia].sum(), p.patch_areas[shape == ib].sum()
    f_ab, f_ba = group_factor(p, F, "a", "b"), group_factor(p, F, "b", "a")
    n_a, n_b = rays * (shape == ia).sum(), rays * (shape == ib).sum()
    sigma = math.hypot(area_a * math.sqrt(f_ab * (1 - f_ab) / n_a), area_b * math.sqrt(f_ba * (1 - f_ba) / n_b))
    z = (area_a * f_ab - area_b * f_ba) / sigma
    assert abs(z) < 4, (f_ab, f_ba, z)
    assert area_a == pytest.approx(1.0, rel=1e-5) and area_b == pytest.approx(0.18, rel=1e-5)


def test_unsymmetric_pair_against_pyviewfactor():
    """Second oracle: pyviewfactor's semi-analytic view factor of the same two polygons (to 1 %)."""
    pvf = pytest.importorskip("pyviewfactor")
    pv = pytest.importorskip("pyvista")
    p, F = estimate(_unsymmetric_pair(), RAYS)
    scene = mi.load_dict({"type": "scene", **_unsymmetric_pair()})
    quads = []
    for shape in scene.shapes():
        v = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
        quads.append(pv.PolyData(v[[0, 1, 3, 2]], faces=[4, 0, 1, 2, 3]))
    names = [s.id() for s in scene.shapes()]
    exact = pvf.compute_viewfactor(quads[names.index("b")], quads[names.index("a")])     # F(a -> b)
    assert exact > 0.04
    assert group_factor(p, F, "a", "b") == pytest.approx(exact, rel=0.01)


def closed_box(albedo=0.5, radiance=None, patch_size=0.5):
    box = {"type": "cube", "flip_normals": True, "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb",
                                                                                           "value": albedo}}}
    if radiance is not None:
        box["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": radiance}}
    return mi.load_dict({"type": "scene", "box": box})


def test_closed_box_rows_sum_to_one():
    scene = closed_box()
    p = patches_mod.build(scene, patch_size=0.5)
    F, _ = form_factors.estimate(form_factors.Tracer(p), rays=256, seed=0)
    rows = F.sum(axis=1).A1
    # every ray hits a wall from inside; only rays slipping through an edge (float cracks) may leak
    assert rows.min() > 0.99 and rows.mean() == pytest.approx(1.0, abs=1e-3)
    assert F.diagonal().max() == 0.0         # a flat patch never sees itself


@pytest.mark.parametrize("solver", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("patch_size", [1.0, 0.3])
def test_furnace(solver, patch_size):
    """Every wall emits E and reflects rho: B = E / (1 - rho) on every patch at any discretisation, to 0.5 %
    (exact up to the tolerance: the rows of F-hat sum to 1 whatever its noise)."""
    rho, L_e = 0.6, 2.0
    solution = radiosity.solve(closed_box(rho, L_e), patch_size=patch_size, rays=64, solver=solver,
                               tolerance=1e-6)
    expected = math.pi * L_e / (1 - rho)
    assert np.allclose(solution.radiosity, expected, rtol=5e-3), (solution.radiosity.min(), solution.radiosity.max())
    assert solution.result.residual <= 1e-6


def test_furnace_shooting():
    """Shooting distributes by columns, whose sums are 1 only in expectation: the area-weighted mean is
    E / (1 - rho) to 0.5 % (power is conserved exactly), and the spread of single patches falls as
    rays^-1/2 (measured: 4.8 % at 64 rays, 2.3 % at 256, 1.2 % at 1024)."""
    rho, L_e = 0.6, 2.0
    expected = math.pi * L_e / (1 - rho)
    spread = []
    for rays in (64, 256):
        solution = radiosity.solve(closed_box(rho, L_e), patch_size=0.5, rays=rays, solver="shooting",
                                   tolerance=1e-5)
        B, A = solution.radiosity[:, 0], solution.patches.patch_areas
        assert (B * A).sum() / A.sum() == pytest.approx(expected, rel=5e-3)
        spread.append(B.std() / expected)
    assert 1.4 < spread[0] / spread[1] < 2.8, spread


def test_furnace_scene_image():
    """The library's furnace scene (a glowing sphere, camera inside): every pixel L_e / (1 - rho)."""
    scene = mi.load_dict(mitsuba_scenes.build("furnace", resolution=16, albedo=0.5, radiance=1.0))
    image = np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patch_size": 0.3,
                                                               "rays": 64, "display": "gouraud"}), spp=1))
    assert np.allclose(image[:, :, :3], 2.0, rtol=5e-3)


def sphere_enclosure(albedo, resolution=16):
    return mi.load_dict({
        "type": "scene",
        "sensor": mitsuba_scenes.parts.sensor((resolution, resolution), origin=(0, 0, 0), target=(0, 0, 1), fov=60),
        "wall": {"type": "sphere", "radius": 1.0, "flip_normals": True,
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": albedo}}},
        "light": {"type": "point", "position": [0, 0, 0], "intensity": {"type": "rgb", "value": 1.0}},
    })


def test_sphere_enclosure_and_missing_energy():
    """A point light at the centre of a diffuse sphere: H_0 = I / R^2 on every patch, B = rho H_0 / (1 - rho);
    direct-only (iterations=1) rho H_0, so local's missing energy there is exactly rho — as path says."""
    rho = 0.5
    scene = sphere_enclosure(rho)
    full = radiosity.solve(scene, patch_size=0.15, rays=64, tolerance=1e-6)
    direct = radiosity.solve(scene, patch_size=0.15, rays=64, tolerance=0.0, iterations=1)
    # centroids of a tessellated sphere lie inside it: H_0 exceeds I/R^2 by < 1 % at this patch size
    assert np.allclose(full.radiosity, rho / (1 - rho), rtol=0.01)
    assert np.allclose(direct.radiosity, rho, rtol=0.01)
    missing = 1 - direct.radiosity.sum() / full.radiosity.sum()
    assert missing == pytest.approx(rho, abs=0.005)
    path = np.array(mi.render(scene, integrator=mi.load_dict({"type": "path"}), spp=256))[:, :, :3].mean()
    path_direct = np.array(mi.render(scene, integrator=mi.load_dict({"type": "path", "max_depth": 2}),
                                     spp=16))[:, :, :3].mean()
    assert 1 - path_direct / path == pytest.approx(missing, abs=0.03)


@pytest.mark.parametrize("solver", ["jacobi", "shooting"])
def test_convex_object_under_uniform_environment(solver):
    """A convex diffuse sphere under a constant environment of radiance 1: H = pi on every patch, L = rho
    (no interreflection); the escaping form-factor rays carry the environment."""
    scene = mi.load_dict({"type": "scene", "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
                          "ball": {"type": "sphere", "bsdf": {"type": "diffuse",
                                                              "reflectance": {"type": "rgb", "value": 0.4}}}})
    solution = radiosity.solve(scene, patch_size=0.3, rays=16, solver=solver)
    assert np.allclose(solution.radiance, 0.4, rtol=1e-5)


def test_twosided_surface_has_two_patches_per_triangle():
    """A twosided plane lit from below: its back patches carry the light, its fronts stay dark."""
    scene = mi.load_dict({"type": "scene",
                          "plane": square(T().scale([1, 1, 1]), bsdf={"type": "twosided", "bsdf": {
                              "type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}}}),
                          "light": {"type": "point", "position": [0, 0, -1.0],
                                    "intensity": {"type": "rgb", "value": 1.0}}})
    solution = radiosity.solve(scene, patch_size=0.5, rays=16)
    p = solution.patches
    assert p.count == 2 * len(p.triangles) and np.all(p.side_patch[:, 1] >= 0)
    back = p.sign < 0
    assert solution.radiosity[~back].max() == 0.0
    # at a back patch centre c: B = rho I cos / d^2 with the light 1 below the plane's centre
    c = p.centroids[back]
    d2 = (c ** 2).sum(axis=1) - c[:, 2] ** 2 + 1.0
    expected = 0.5 * 1.0 / d2 * (1.0 / np.sqrt(d2))
    assert np.allclose(solution.radiosity[back, 0], expected, rtol=1e-4)


@pytest.fixture(scope="module")
def cornell():
    return mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=32, material="mitsuba"))


@pytest.fixture(scope="module")
def cornell_reference(cornell):
    return np.array(mi.render(cornell, integrator=mi.load_dict({"type": "path"}), spp=1024, seed=7))[:, :, :3]


def test_jacobi_iterate_k_is_path_depth_k_plus_1(cornell):
    """The energy bounce k adds (mean image) agrees with path's depth:k+1 minus depth:k. Measured on this
    box at 2,000 patches: radiosity's increments are 1-5 % below path's (discretisation, and path's own
    noise at 256 spp ~0.5 %); the test allows 8 %."""
    path = [np.array(mi.render(cornell, integrator=mi.load_dict({"type": "path", "max_depth": k + 1}),
                               spp=256, seed=3))[:, :, :3].mean() for k in range(4)]
    ours = [np.array(mi.render(cornell, integrator=mi.load_dict(
        {"type": "radiosity", "patches": 2000, "iterations": k, "tolerance": 0.0, "display": "gouraud"}),
        spp=16))[:, :, :3].mean() for k in range(4)]
    assert np.allclose(np.diff(ours), np.diff(path), rtol=0.08), (np.diff(ours), np.diff(path))


def test_convergence_with_patch_size(cornell, cornell_reference):
    """relMSE(radiosity, path) falls over three refinements; measured (32 px, 1024-spp reference):
    flat 0.034, 0.019, 0.012 and Gouraud 0.015, 0.009, 0.0065 at patch_size 0.5, 0.25, 0.125;
    the image mean stays ~1.5 % low at the finest (reported in BENCHMARKS/DESIGN, not hidden)."""
    for display in ("flat", "gouraud"):
        errors = []
        for size in (0.5, 0.25, 0.125):
            integrator = mi.load_dict({"type": "radiosity", "patch_size": size, "display": display})
            image = np.array(mi.render(cornell, integrator=integrator, spp=16))[:, :, :3]
            errors.append(metrics.relmse(cornell_reference, image))
        assert errors[0] > errors[1] > errors[2], (display, errors)


def test_solvers_agree(cornell):
    """Gauss-Seidel reaches Jacobi's solution of the same F in fewer sweeps; shooting (its own rays) agrees
    on the power in the box within Monte Carlo error: Welch t over 4 seeds each, |t| < 4."""
    from scipy import stats
    kwargs = dict(patches=500, rays=128, tolerance=1e-6)
    jacobi = radiosity.solve(cornell, solver="jacobi", **kwargs)
    seidel = radiosity.solve(cornell, solver="gauss-seidel", **kwargs)
    assert np.allclose(seidel.radiosity, jacobi.radiosity, rtol=1e-4, atol=1e-6)
    assert seidel.result.iterations < jacobi.result.iterations
    power = lambda s: (s.radiosity * s.patches.patch_areas[:, None]).sum()   # noqa: E731
    kwargs["tolerance"] = 1e-5
    ours = [power(radiosity.solve(cornell, solver="jacobi", seed=k, **kwargs)) for k in range(4)]
    shot = [power(radiosity.solve(cornell, solver="shooting", seed=k, **kwargs)) for k in range(4)]
    t = stats.ttest_ind(ours, shot, equal_var=False).statistic
    assert abs(t) < 4, (ours, shot)


def test_flat_display_is_constant_per_patch(cornell):
    """With one sample per pixel every pixel is exactly one patch's L = B / pi (or black)."""
    integrator = mi.load_dict({"type": "radiosity", "patches": 300, "rays": 64})
    image = np.array(mi.render(cornell, integrator=integrator, spp=1))[:, :, :3].reshape(-1, 3)
    values = integrator.solution(cornell).radiance.astype(np.float32)
    known = {tuple(v) for v in values} | {(0.0, 0.0, 0.0)}
    assert all(tuple(px) in known for px in image)


def camera_rays(points, origin=(0.0, 0.0, 3.9)):
    origin = np.asarray(origin, dtype=np.float64)
    d = points - origin
    dist = np.linalg.norm(d, axis=1)
    d = d / dist[:, None]
    ray = mi.Ray3f(mi.Point3f(*np.repeat(origin[None], len(d), 0).T.astype(np.float32)),
                   mi.Vector3f(*d.T.astype(np.float32)))
    return ray, d, dist


def test_gouraud_never_mixes_surfaces(cornell):
    """Vertices are never shared between shapes, nor between a cube's faces; and the red wall seen right
    at its corner with the white floor stays as red as its middle (mixing in the floor's white vertex values
    would raise G/R from ~0.07 to > 0.2)."""
    p = patches_mod.build(cornell, patch_size=0.25)
    owner = np.full(len(p.vertices), -1)
    owner[p.triangles.reshape(-1)] = np.repeat(p.shape, 3)
    for k in range(3):
        assert np.all(owner[p.triangles[:, k]] == p.shape)
    # every vertex is shared only by triangles of one plane: no vertex sees two normals
    normals = np.repeat(p.normals, 3, axis=0)
    idx = p.triangles.reshape(-1)
    mean = np.stack([np.bincount(idx, normals[:, c], len(p.vertices)) for c in range(3)], 1)
    mean /= np.bincount(idx, minlength=len(p.vertices))[:, None]
    assert np.linalg.norm(normals - mean[idx], axis=1).max() < 1e-6

    integrator = mi.load_dict({"type": "radiosity", "patch_size": 0.25, "display": "gouraud"})
    flat = mi.load_dict({"type": "radiosity", "patch_size": 0.25, "display": "flat"})
    z = np.linspace(-0.9, 0.6, 40) + 0.00123     # off the patch edges: an edge-on ray may slip between two
    corner = np.stack([np.full_like(z, -0.999), np.full_like(z, -0.99517), z], 1)    # red wall, by the floor
    middle = np.stack([np.full_like(z, -0.999), np.full_like(z, 0.0123), z], 1)
    ratios = {}
    for name, pts in (("corner", corner), ("middle", middle)):
        ray, d, dist = camera_rays(pts)
        hit = np.array(cornell.ray_intersect(ray).p, dtype=np.float64).T
        seen = (hit[:, 0] < -0.99) & (np.abs(hit[:, 1] - pts[:, 1]) < 0.01)     # the ray lands on the red wall
        values = []
        for integ in (integrator, flat):
            mi.render(cornell, integrator=integ, spp=1)           # solves; then its display traces our rays
            sampler = mi.load_dict({"type": "independent"})
            sampler.seed(0, len(pts))
            L, _, _ = integ.sample(cornell, sampler, ray)
            values.append(np.array(L, dtype=np.float64).reshape(3, -1).T[seen])
        assert seen.sum() > 10
        ratios[name] = values[0][:, 1] / values[0][:, 0]
        assert not np.allclose(values[0], values[1])             # Gouraud does interpolate
    assert ratios["middle"].max() < 0.15
    assert ratios["corner"].max() < 0.15, ratios


def test_point_light_first_shot_is_locals_direct_light():
    """At patch centres the camera sees, B_0/pi = rho H_0 / pi equals what `local` computes there (1e-3)."""
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box-point", resolution=16))
    solution = radiosity.solve(scene, patches=400, rays=16, iterations=0, tolerance=0.0)
    p = solution.patches
    front = p.sign > 0
    centres = p.centroids[front].astype(np.float64)
    origin = np.array([0.0, 0.0, 3.9])
    d = centres - origin
    dist = np.linalg.norm(d, axis=1)
    d /= dist[:, None]
    ray = mi.Ray3f(mi.Point3f(*np.repeat(origin[None], len(d), 0).T.astype(np.float32)),
                   mi.Vector3f(*d.T.astype(np.float32)))
    local = mi.load_dict({"type": "local"})
    sampler = mi.load_dict({"type": "independent"})  # unused by delta lights
    sampler.seed(0, len(d))
    L, _, _ = local.sample(scene, sampler, ray)
    L = np.array(L, dtype=np.float64).reshape(3, -1).T
    si = scene.ray_intersect(ray)
    seen = np.abs(np.array(si.t) - dist) < 1e-4 * dist               # the camera sees this centre
    facing = np.einsum("ij,ij->i", p.patch_normals[front], d) < 0
    lit = seen & facing & (p.reflectance[front].max(axis=1) > 0)
    ours = (p.reflectance * solution.direct)[front] / math.pi
    assert lit.sum() > 50 and (ours[lit].max(axis=1) > 0).sum() > 20
    assert np.allclose(ours[lit], L[lit], rtol=1e-3, atol=1e-6)


def test_specular_pass_adds_locals_glossy_term():
    """specular=true adds exactly `local`'s specular AOV (the Phong lobe under the delta lights)."""
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box-point", resolution=24, box_specular=0.5,
                                              box_exponent=3, light_height=-0.1))
    with pytest.warns(UserWarning, match="non-diffuse materials as diffuse"):
        base = np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300}), spp=4))
    spec = np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300,
                                                              "specular": True}), spp=4))
    local = np.array(mi.render(scene, integrator=mi.load_dict({"type": "local", "aovs": "specular"}), spp=4))
    added = spec[:, :, :3] - base[:, :, :3]
    assert local[:, :, 3:6].max() > 0.02
    assert np.allclose(added, local[:, :, 3:6], atol=1e-5, rtol=1e-4)


def test_same_seed_same_image():
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    make = lambda: mi.load_dict({"type": "radiosity", "patches": 300, "rays": 32})   # noqa: E731
    a = np.array(mi.render(scene, integrator=make(), spp=2, seed=5))
    b = np.array(mi.render(scene, integrator=make(), spp=2, seed=5))
    c = np.array(mi.render(scene, integrator=make(), spp=2, seed=6))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_same_scene_in_another_shape_order_same_image():
    """Mitsuba's loader orders a scene's shapes differently from process to process (it merges the
    meshes of one material in a hash map): the same scene with its shapes listed in reverse must give
    the same patches and the same image, bit for bit."""
    scene_dict = mitsuba_scenes.build("cornell-box", resolution=16)
    shapes = [k for k, v in scene_dict.items() if isinstance(v, dict) and v.get("type") in ("rectangle", "cube")]
    others = {k: v for k, v in scene_dict.items() if k not in shapes}
    forward = mi.load_dict({**others, **{k: scene_dict[k] for k in shapes}}, optimize=False)
    backward = mi.load_dict({**others, **{k: scene_dict[k] for k in reversed(shapes)}}, optimize=False)
    assert [s.id() for s in forward.shapes()] != [s.id() for s in backward.shapes()]
    a, b = (np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300, "rays": 32}),
                               spp=2, seed=5)) for scene in (forward, backward))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("options, message", [
    ({"patch_size": 0.0}, "patch_size must be > 0"),
    ({"patch_size": -1.0}, "patch_size must be > 0"),
    ({"rays": 0}, "rays must lie in"),
    ({"solver": "newton"}, "unknown solver 'newton'"),
    ({"display": "phong"}, "unknown display"),
    ({"tolerance": 2.0}, "tolerance must lie in"),
])
def test_bad_options(options, message):
    from compare.engine import methods
    with pytest.raises(InputError, match=message):
        methods.parse({"name": "radiosity", **options})


def test_memory_refused_before_allocation():
    """A patch count whose F would not fit: the count and the memory it needs, before any allocation."""
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    with pytest.raises(InputError, match=r"radiosity: [\d,]+ patches × 256 rays needs [\d.e+]+ GiB"):
        radiosity.solve(scene, patch_size=1e-4)
    with pytest.raises(InputError, match="more than the"):
        radiosity.solve(scene, patches=20000, memory_limit=1 << 20)


def test_cli_bad_option_is_one_line(run_cli, tmp_path):
    code, out, err = run_cli("render", "cornell-box", "--method", "radiosity:patch_size=0", "--res", "16",
                             "-o", tmp_path / "x.exr")
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and lines == ["lightgap: error: radiosity: patch_size must be > 0, got 0.0"]
    assert not (tmp_path / "x.exr").exists()


def test_patch_curve_for_the_report(store):
    """The report's curve: one row per patch count and display, errors against compare's own reference,
    falling as patches shrink (Gouraud, 150 -> 2400 patches)."""
    from compare.studies.radiosity_curve import patch_curve
    from compare.engine.reference import reference
    from compare.engine.render import SceneSpec
    curve = patch_curve("cornell-box", patches=(150, 2400), displays=("gouraud", "flat"), rays=128, spp=4,
                        ref_spp=256, store=store, resolution=24, material="mitsuba")
    rows = curve["rows"]
    assert [(r["patches_asked"], r["display"]) for r in rows] == [(150, "gouraud"), (150, "flat"),
                                                                   (2400, "gouraud"), (2400, "flat")]
    assert rows[0]["patches"] < rows[2]["patches"] and rows[2]["residual"] <= 1e-4
    spec = SceneSpec.of("cornell-box", resolution=24, material="mitsuba")
    ref = reference(store, spec, 256, 0)
    again = store.render(spec, "radiosity:patches=150,rays=128,display=gouraud", 4, 0)
    assert rows[0]["relmse"] == pytest.approx(metrics.relmse(ref.image, again.image), rel=1e-9)
    assert rows[2]["relmse"] < rows[0]["relmse"] and rows[3]["relmse"] < rows[1]["relmse"]
