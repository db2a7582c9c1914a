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
from global_shading.radiosity import adaptive, albedo, analytic, form_factors, integrator as radiosity
from global_shading.radiosity import patches as patches_mod, study
from local_shading.errors import InputError, plugin_error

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
    """Random-ray F (form_factors="rays")."""
    scene = mi.load_dict({"type": "scene", **scene_dict})
    p = patches_mod.build(scene, patch_size=patch_size)
    F, _ = form_factors.estimate(form_factors.Tracer(p), rays, seed)
    return p, F


def analytic_factors(scene_dict, patch_size=0.1, rays=16, seed=1):
    """Analytic F (the default): point-to-triangle contour integrals × shadow rays."""
    scene = mi.load_dict({"type": "scene", **scene_dict})
    p = patches_mod.build(scene, patch_size=patch_size)
    return p, analytic.matrix(p, form_factors.Tracer(p).scene, rays=rays, seed=seed)


def group_factor_dense(p, F, a, b):
    shape = p.shape[p.triangle]
    a, b = p.shape_names.index(a), p.shape_names.index(b)
    A = p.patch_areas
    rows = F[shape == a][:, shape == b].astype(np.float64).sum(axis=1)
    return float((A[shape == a] * rows).sum() / A[shape == a].sum())


PARALLEL = [(1.0, 0.199825), (0.5, 0.415253), (2.0, 0.068590)]


def parallel_squares(distance):
    return {"a": square(T().scale([0.5, 0.5, 1])),
            "b": square(T().translate([0, 0, distance]).rotate([1, 0, 0], 180).scale([0.5, 0.5, 1]))}


def perpendicular_squares():
    # a in z = 0 (normal +z), b in x = 0 (normal +x), sharing the edge x = z = 0
    return {"a": square(T().translate([0.5, 0.5, 0]).scale([0.5, 0.5, 1])),
            "b": square(T().translate([0, 0.5, 0.5]).rotate([0, 1, 0], 90).scale([0.5, 0.5, 1]))}


@pytest.mark.parametrize("distance, exact", PARALLEL)
def test_analytic_parallel_unit_squares(distance, exact):
    """The contour integral is exact per point; 16 midpoint-quadrature points on each of ~900 patches
    leave 2e-5 (measured: +5e-6, +2e-5, +3e-7): both directions within 1e-4, reciprocity included."""
    p, F = analytic_factors(parallel_squares(distance))
    assert group_factor_dense(p, F, "a", "b") == pytest.approx(exact, abs=1e-4)
    assert group_factor_dense(p, F, "b", "a") == pytest.approx(exact, abs=1e-4)


def test_analytic_perpendicular_unit_squares_sharing_an_edge():
    """Measured -1.6e-6 at patch_size 0.1, 16 points: to 1e-4 in both directions."""
    p, F = analytic_factors(perpendicular_squares())
    assert group_factor_dense(p, F, "a", "b") == pytest.approx(0.200044, abs=1e-4)
    assert group_factor_dense(p, F, "b", "a") == pytest.approx(0.200044, abs=1e-4)


def test_analytic_coaxial_disks():
    """Exact for the tessellated disks (polygons); a 56-gon's missing area costs ~3e-4 of F at patch
    size 0.15, so 1e-4 holds only at a fine tessellation (patch size 0.05: -1.6e-5 measured); 5e-4 here."""
    p, F = analytic_factors({"a": {"type": "disk"},
                             "b": {"type": "disk", "to_world": T().translate([0, 0, 1]).rotate([1, 0, 0], 180)}},
                            patch_size=0.15, rays=4)
    assert group_factor_dense(p, F, "a", "b") == pytest.approx(0.381966, abs=5e-4)


def _point_factor(x, n, triangle):
    x, n = mi.Point3f(*map(float, x)), mi.Vector3f(*map(float, n))
    corners = [mi.Point3f(*map(float, c)) for c in triangle]
    return float(analytic.point_to_triangle(x, n, *corners)[0])


def test_point_to_triangle_clipped_at_the_horizon():
    """A triangle that dips below the point's tangent plane: its factor equals the sum over the pieces
    of it above the plane (cut by hand here into triangles wholly above, where no clipping happens),
    to float32 precision; and a point below a unit square's corner matches the closed form."""
    A, B, C = np.array([0.3, -0.2, 0.5]), np.array([-0.4, 0.1, -0.3]), np.array([0.2, 0.6, 0.2])
    # the plane z = 0 cuts edges AB and BC; above it: the quad A, P_ab, P_bc, C
    cut = lambda p, q: p + (q - p) * p[2] / (p[2] - q[2])       # noqa: E731
    P, Q = cut(A, B), cut(C, B)
    up = (0, 0, 1)
    pieces = _point_factor((0, 0, 0), up, (A, P, Q)) + _point_factor((0, 0, 0), up, (A, Q, C))
    assert _point_factor((0, 0, 0), up, (A, B, C)) == pytest.approx(pieces, rel=2e-6)
    # point under the corner of an a x b rectangle at height c: the textbook closed form
    a, b, c = 0.8, 0.4, 0.5
    X, Y = a / c, b / c
    exact = (X / math.hypot(1, X) * math.atan(Y / math.hypot(1, X))
             + Y / math.hypot(1, Y) * math.atan(X / math.hypot(1, Y))) / (2 * math.pi)
    quad = [np.array(v) for v in ((0, 0, c), (a, 0, c), (a, b, c), (0, b, c))]
    both = _point_factor((0, 0, 0), up, quad[:3]) + _point_factor((0, 0, 0), up, (quad[0], quad[2], quad[3]))
    assert both == pytest.approx(exact, rel=1e-6)


def test_analytic_rows_sum_to_one_in_a_closed_box():
    """Without occluders the quadrature points of a patch see the box's walls tile their hemisphere:
    every row sums to 1 (float32 sums: 1e-5), whatever the seed."""
    p = patches_mod.build(closed_box(), patch_size=0.5)
    F = analytic.matrix(p, form_factors.Tracer(p).scene, rays=4, seed=3)
    assert np.allclose(F.astype(np.float64).sum(axis=1), 1.0, atol=1e-5)
    assert np.all(F.diagonal() == 0.0)


RAYS = 400_000       # per patch: 4 sigma of F = 0.0686 is 0.27 %, below the 1 % asked


@pytest.mark.parametrize("distance, exact", PARALLEL)
def test_random_rays_parallel_unit_squares(distance, exact):
    p, F = estimate(parallel_squares(distance), RAYS)
    assert group_factor(p, F, "a", "b") == pytest.approx(exact, rel=0.01)
    assert group_factor(p, F, "b", "a") == pytest.approx(exact, rel=0.01)


def test_random_rays_perpendicular_unit_squares_sharing_an_edge():
    p, F = estimate(perpendicular_squares(), RAYS)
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
    full = radiosity.solve(scene, patch_size=0.15, rays=4, tolerance=1e-6, adaptive=0)
    direct = radiosity.solve(scene, patch_size=0.15, rays=4, tolerance=0.0, iterations=1, adaptive=0)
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
        {"type": "radiosity", "patches": 2000, "iterations": k, "tolerance": 0.0, "adaptive": 0}),
        spp=16))[:, :, :3].mean() for k in range(4)]
    assert np.allclose(np.diff(ours), np.diff(path), rtol=0.08), (np.diff(ours), np.diff(path))


def test_convergence_with_patch_size(cornell, cornell_reference):
    """relMSE(radiosity, path) falls over three uniform refinements, flat and Gouraud."""
    for display in ("flat", "gouraud"):
        errors = []
        for size in (0.5, 0.3, 0.2):
            integrator = mi.load_dict({"type": "radiosity", "patch_size": size, "display": display, "adaptive": 0})
            image = np.array(mi.render(cornell, integrator=integrator, spp=16))[:, :, :3]
            errors.append(metrics.relmse(cornell_reference, image))
        assert errors[0] > errors[1] > errors[2], (display, errors)


def test_solvers_agree(cornell):
    """Gauss-Seidel reaches Jacobi's solution of the same F in fewer sweeps; shooting (its own rays) agrees
    on the power in the box within Monte Carlo error: Welch t over 4 seeds each, |t| < 4."""
    from scipy import stats
    kwargs = dict(patches=500, rays=128, tolerance=1e-6, form_factors="rays", adaptive=0)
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
    integrator = mi.load_dict({"type": "radiosity", "patches": 300, "display": "flat", "adaptive": 0})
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

    integrator = mi.load_dict({"type": "radiosity", "patch_size": 0.25, "display": "gouraud", "adaptive": 0})
    flat = mi.load_dict({"type": "radiosity", "patch_size": 0.25, "display": "flat", "adaptive": 0})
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
    solution = radiosity.solve(scene, patches=400, rays=1, iterations=0, tolerance=0.0, adaptive=0)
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
    with pytest.warns(UserWarning, match="stands in a diffuse material"):
        base = np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300,
                                                                  "adaptive": 0}), spp=4))
    spec = np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300, "adaptive": 0,
                                                              "specular": True}), spp=4))
    local = np.array(mi.render(scene, integrator=mi.load_dict({"type": "local", "aovs": "specular"}), spp=4))
    added = spec[:, :, :3] - base[:, :, :3]
    assert local[:, :, 3:6].max() > 0.02
    assert np.allclose(added, local[:, :, 3:6], atol=1e-5, rtol=1e-4)


def test_same_seed_same_image():
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    make = lambda: mi.load_dict({"type": "radiosity", "patches": 300, "adaptive": 1})   # noqa: E731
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
    a, b = (np.array(mi.render(scene, integrator=mi.load_dict({"type": "radiosity", "patches": 300, "adaptive": 1}),
                               spp=2, seed=5)) for scene in (forward, backward))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("options, message", [
    ({"patch_size": 0.0}, r"'patch_size' = 0.0 is outside its range \[1e-06, "),
    ({"patch_size": -1.0}, r"'patch_size' = -1.0 is outside its range \[1e-06, "),
    ({"rays": 0}, r"'rays' = 0 is outside its range \[1, "),
    ({"solver": "newton"}, "unknown solver 'newton'"),
    ({"display": "phong"}, "unknown display"),
    ({"tolerance": 2.0}, r"'tolerance' = 2.0 is outside its range \[0, 1\]"),
    ({"patches": 0}, r"'patches' = 0 is outside its range \[1, "),
    ({"rays": 8}, "must be one of 1, 4, 16, 64"),
    ({"display": "banana"}, r"unknown display 'banana' \(valid: gouraud, flat\)"),
    ({"adaptive": 9}, r"'adaptive' = 9 is outside its range \[0, 6\]"),
    ({"threshold": 0.0}, "threshold must be > 0"),
    ({"form_factors": "hemicube"}, "unknown form_factors 'hemicube'"),
])
def test_bad_options(options, message):
    from compare.engine import methods
    with pytest.raises(InputError, match=message):
        methods.parse({"name": "radiosity", **options})


def test_memory_refused_before_allocation():
    """A patch count whose F would not fit: the count and the memory it needs, before any allocation."""
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    with pytest.raises(InputError, match=r"radiosity: [\d,]+ patches × 4 rays per pair needs [\d.e+]+ GiB"):
        radiosity.solve(scene, patch_size=1e-4)
    with pytest.raises(InputError, match=r"radiosity: [\d,]+ patches × 256 rays per patch needs"):
        radiosity.solve(scene, patch_size=1e-4, solver="shooting")
    with pytest.raises(InputError, match="more than the"):
        radiosity.solve(scene, patches=20000, memory_limit=1 << 20)
    # the adaptive passes' ceiling (max_patches) is what is checked, before the first mesh is built
    with pytest.raises(InputError, match=r"radiosity: 1,000,000 patches × 4 rays per pair needs 3.7"):
        radiosity.solve(scene, patches=200, max_patches=1_000_000, memory_limit=1 << 30)


def test_cli_bad_option_is_one_line(run_cli, tmp_path):
    code, out, err = run_cli("render", "cornell-box", "--method", "radiosity:patch_size=0", "--res", "16",
                             "-o", tmp_path / "x.exr")
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and lines == ["lightgap: error: method 'radiosity': option 'patch_size' = 0.0 is outside its "
                                   "range [1e-06, 1e+06]"]
    assert not (tmp_path / "x.exr").exists()


def test_patch_curve_for_the_report(store):
    """The report's curve: one row per patch count and display, errors against compare's own reference,
    falling as patches shrink (Gouraud, 150 -> 2400 patches)."""
    from compare.studies.radiosity_curve import patch_curve
    from compare.engine.reference import reference as path_reference
    from compare.engine.render import SceneSpec
    # the reference's own noise must stay below the gap between the two meshes (at 256 spp it is ~0.01)
    curve = patch_curve("cornell-box", patches=(150, 2400), displays=("gouraud", "flat"), rays=4, spp=16,
                        ref_spp=2048, store=store, resolution=24, material="mitsuba")
    rows = curve["rows"]
    assert [(r["patches_asked"], r["display"]) for r in rows] == [(150, "gouraud"), (150, "flat"),
                                                                   (2400, "gouraud"), (2400, "flat")]
    assert rows[0]["patches"] < rows[2]["patches"] and rows[2]["residual"] <= 1e-4
    spec = SceneSpec.of("cornell-box", resolution=24, material="mitsuba")
    reference = path_reference(store, spec, 2048, 0)
    again = store.render(spec, "radiosity:patches=150,rays=4,display=gouraud", 16, 0)
    assert rows[0]["relmse"] == pytest.approx(metrics.relmse(reference.image, again.image), rel=1e-9)
    assert rows[2]["relmse"] < rows[0]["relmse"] and rows[3]["relmse"] < rows[1]["relmse"]


# -- noise of the form factors against the discretisation ------------------------------------------

@pytest.fixture(scope="module")
def cornell_defaults(cornell, cornell_reference):
    """The default method on the box, two seeds of the form factors under one camera (seed 0)."""
    return study.noise_and_discretisation(cornell, cornell_reference, {}, seeds=(0, 1), spp=16)


def test_noise_below_discretisation_at_the_defaults(cornell_defaults):
    """Two solves with two seeds differ (relMSE / 2: the form factors' noise) by less than a tenth of
    what either differs from path (measured at 64 px: noise 1e-5, error 0.004; random rays at 256 per
    patch: noise 0.008, error 0.013 — the noise dominated, issue 26)."""
    r = cornell_defaults
    assert r["noise"] < 0.1 * min(r["relmse"]), r
    assert r["noise"] < 1e-3


# -- adaptive subdivision ----------------------------------------------------------------------------

def _t_vertices(p) -> int:
    """Vertices lying inside an edge of a triangle of the same surface that does not use them."""
    v = p.vertices.astype(np.float64)
    edges_, tri_edges = adaptive.edges(p)
    a, b = v[edges_[:, 0]], v[edges_[:, 1]]
    count = 0
    for k in range(len(v)):
        d = b - a
        t = np.einsum("ij,ij->i", v[k] - a, d) / np.einsum("ij,ij->i", d, d)
        inside = (t > 1e-6) & (t < 1 - 1e-6)
        off = np.linalg.norm(a + t[:, None] * d - v[k], axis=1)
        count += int((inside & (off < 1e-6) & (edges_[:, 0] != k) & (edges_[:, 1] != k)).sum())
    return count


def _lit_plane():
    """A plane lit by a low point light: a sharp peak under the light, dark far away."""
    return mi.load_dict({"type": "scene",
                         "plane": square(T().scale([1, 1, 1]), bsdf={"type": "diffuse"}),
                         "light": {"type": "point", "position": [0.3, 0.2, 0.25],
                                   "intensity": {"type": "rgb", "value": 1.0}},
                         "sensor": mitsuba_scenes.parts.sensor((64, 64), origin=(0, 0, 3), target=(0, 0, 0),
                                                              fov=45)})


def test_adaptive_mesh_is_conforming():
    """Refinement splits where the light's peak is, red and green: no vertex lies inside another
    triangle's edge (a T-vertex), every edge has at most two triangles, and the area is kept."""
    scene = _lit_plane()
    solution = radiosity.solve(scene, patch_size=0.5, adaptive=2, threshold=0.1)
    p = solution.patches
    assert solution.passes[-1]["patches"] > 2 * solution.passes[0]["patches"]
    assert p.areas.sum() == pytest.approx(4.0, rel=1e-6)
    edges_, tri_edges = adaptive.edges(p)
    assert np.bincount(tri_edges.reshape(-1)).max() <= 2
    assert _t_vertices(p) == 0


def test_no_crack_along_a_pixel_row_across_split_edges():
    """Gouraud radiance along a row of 2001 camera rays crossing the refined region (red and green
    triangles, split edges): every step between neighbouring samples is at most 3x the steepest step of
    the row smoothed over 21 samples. Linear interpolation is continuous on a conforming mesh, so steps
    are ~1e-3 of L; a T-vertex would jump at one sample by the difference between its value and the
    unsplit neighbour's edge interpolation (~10 % of L here), far above the bound."""
    scene = _lit_plane()
    integrator = mi.load_dict({"type": "radiosity", "patch_size": 0.5, "adaptive": 2, "threshold": 0.1})
    mi.render(scene, integrator=integrator, spp=1)
    x = np.linspace(-0.9, 0.9, 2001)
    points = np.stack([x, np.full_like(x, 0.2013), np.zeros_like(x)], 1)
    ray, _, _ = camera_rays(points, origin=(0.0, 0.0, 3.0))
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(0, len(x))
    L = np.array(integrator.sample(scene, sampler, ray)[0], dtype=np.float64).reshape(3, -1)[0]
    steps = np.abs(np.diff(L))
    smooth = np.abs(np.diff(np.convolve(L, np.ones(21) / 21, mode="same")))[20:-20]
    assert L.max() > 1.5 * L.min() and steps.max() <= 3 * smooth.max() + 1e-6, (steps.max(), smooth.max())


@pytest.fixture(scope="module")
def adaptive_passes(cornell, cornell_reference):
    """relMSE after each of three meshes of one adaptive solve (0, 1, 2 refinements) and of uniform
    meshes, on the 32 px box."""
    rows = []
    for passes in (0, 1, 2):
        image, info, _ = study.render(cornell, {"patches": 300, "adaptive": passes}, 0, 0, 16)
        rows.append({"mesh": "adaptive" if passes else "uniform", "patches": info["patches"],
                     "relmse": study.relmse(cornell_reference, image)})
    for count in (1200, 2400):
        image, info, _ = study.render(cornell, {"patches": count, "adaptive": 0}, 0, 0, 16)
        rows.append({"mesh": "uniform", "patches": info["patches"], "relmse": study.relmse(cornell_reference, image)})
    return rows


def test_adaptive_error_falls_over_three_meshes(adaptive_passes):
    errors = [r["relmse"] for r in adaptive_passes[:3]]
    patches = [r["patches"] for r in adaptive_passes[:3]]
    assert patches[0] < patches[1] < patches[2]
    assert errors[0] > errors[1] > errors[2], adaptive_passes


def test_adaptive_reaches_the_uniform_error_with_fewer_patches(adaptive_passes):
    """The two-pass adaptive mesh is at least as close to path as a uniform mesh with more patches."""
    best = adaptive_passes[2]
    uniform = [r for r in adaptive_passes[3:] if r["relmse"] >= best["relmse"]]
    assert uniform and min(r["patches"] for r in uniform) > best["patches"], adaptive_passes
    match = study.patches_to_match(adaptive_passes[:1] + adaptive_passes[2:])
    assert match["ratio"] > 1.0, match


# -- the diffuse stand-in of non-diffuse materials -------------------------------------------------------

def _eval_albedo(bsdf, ni=16, no=256):
    """(1/π) ∫∫ f cos θ_i cos θ_o dω_o dω_i by a midpoint rule over (μ_i) and (μ_o, φ_o) with bsdf.eval
    (isotropic: φ_i = 0): an oracle that does not sample the BSDF."""
    mu_i = (np.arange(ni) + 0.5) / ni
    mu_o, phi = (np.arange(no) + 0.5) / no, (np.arange(2 * no) + 0.5) / (2 * no) * 2 * np.pi
    M, P = np.meshgrid(mu_o, phi, indexing="ij")
    s = np.sqrt(1 - M ** 2)
    wo = np.stack([s * np.cos(P), s * np.sin(P), M], -1).reshape(-1, 3)
    wi = np.repeat(np.stack([np.sqrt(1 - mu_i ** 2), 0 * mu_i, mu_i], 1), len(wo), 0)
    si = dr.zeros(mi.SurfaceInteraction3f, len(wi))
    si.n, si.sh_frame = mi.Normal3f(0, 0, 1), mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(*wi.T.astype(np.float32))
    f = np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*np.tile(wo, (ni, 1)).T.astype(np.float32))),
                 dtype=np.float64).reshape(3, ni, -1)
    directional = f.sum(axis=2) / no * (np.pi / no)
    return (directional * 2 * mu_i / ni).sum(axis=1)


@pytest.mark.parametrize("bsdf", [{"type": "roughconductor", "material": "Au", "alpha": 0.3},
                                  {"type": "roughdielectric", "alpha": 0.2},
                                  {"type": "roughplastic"}])
def test_sampled_albedo_matches_a_quadrature_of_eval(bsdf):
    """Measured: Au 0.924/0.772/0.338 sampled vs 0.925/0.772/0.338 by quadrature; 0.005 allowed."""
    material = mi.load_dict(bsdf)
    stand_in = albedo.stand_in(material)
    assert stand_in.kind == "sampled"
    assert np.allclose(stand_in.albedo, _eval_albedo(material), atol=5e-3)


def test_delta_materials_are_black_and_diffuse_keep_their_albedo():
    assert albedo.stand_in(mi.load_dict({"type": "conductor"})) == albedo.StandIn("delta", (0.0, 0.0, 0.0))
    assert albedo.stand_in(mi.load_dict({"type": "dielectric"})).kind == "delta"
    assert albedo.stand_in(mi.load_dict({"type": "diffuse"})).kind == "diffuse"
    # Mitsuba's own "diffuse reflectance" of a rough conductor is no albedo at all (issue 30)
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.n, si.sh_frame, si.wi = mi.Normal3f(0, 0, 1), mi.Frame3f(mi.Vector3f(0, 0, 1)), mi.Vector3f(0, 0, 1)
    assert np.array(mi.load_dict({"type": "roughconductor"}).eval_diffuse_reflectance(si)).max() > 1


def test_furnace_with_a_rough_conductor_floor():
    """A roughconductor floor in a closed box of black walls that emit L_e: the floor's radiosity is
    exactly ρ π L_e with ρ the floor's measured albedo (the rows of F sum to 1), and the solve's info
    says which material was measured and which kept its own albedo."""
    floor_bsdf = {"type": "roughconductor", "material": "Au", "alpha": 0.3}
    scene = mi.load_dict({"type": "scene",
                          "walls": {"type": "cube", "flip_normals": True, "bsdf": {"type": "diffuse", "reflectance": {
                              "type": "rgb", "value": 0.0}}, "emitter": {"type": "area", "radiance": {
                                  "type": "rgb", "value": 2.0}}},
                          "floor": square(T().translate([0, 0, -0.999]).scale([0.99, 0.99, 1]), bsdf=floor_bsdf)})
    with pytest.warns(UserWarning, match=r"floor \(RoughConductor, front\): sampled albedo 0.924"):
        solution = radiosity.solve(scene, patch_size=0.5, adaptive=0)
    p = solution.patches
    floor = p.shape[p.triangle] == p.shape_names.index("floor")
    rho = np.array(albedo.stand_in(mi.load_dict(floor_bsdf)).albedo)
    assert np.allclose(solution.radiosity[floor], rho * math.pi * 2.0, rtol=1e-5)
    kinds = {(m["shape"], m["kind"]) for m in solution.info()["materials"]}
    assert kinds == {("floor", "sampled"), ("walls", "diffuse")}


# -- plugin properties, variants -------------------------------------------------------------------------

def _from_xml(properties: str):
    return mi.load_string(f'<integrator version="3.0.0" type="radiosity">{properties}</integrator>')


def test_xml_strings_are_parsed_by_name():
    integrator = _from_xml('<string name="specular" value="false"/><string name="display" value="flat"/>'
                           '<string name="patches" value="300"/><integer name="adaptive" value="0"/>')
    assert integrator.specular is False and integrator.display == "flat"
    assert integrator.options["patches"] == 300 and integrator.options["adaptive"] == 0
    with pytest.raises(RuntimeError) as error:
        _from_xml('<string name="specular" value="banana"/>')
    assert str(plugin_error(error.value)) == "radiosity: specular must be true or false, got 'banana'"


def test_spectral_variant_is_refused_before_rendering(run_cli, tmp_path):
    code, out, err = run_cli("render", "cornell-box", "--method", "radiosity", "--res", "16", "--spectral",
                             "-o", tmp_path / "x.exr")
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1 and "radiosity renders RGB variants only" in lines[0], err
    assert not (tmp_path / "x.exr").exists()


def test_textured_phong_keeps_its_texture_and_adds_its_glossy_albedo():
    """phong's eval_diffuse_reflectance is its k_d (it agrees with its sampled diffuse lobe): the patches
    follow a checkerboard k_d (two values, 0.4 and 0.8 where a patch lies in one square) plus the sampled
    albedo of the Phong lobe (k_s = 0.1, n = 20: 0.067 measured, below k_s: the lobe is clipped by the
    horizon and weighted by cos); phong with k_s = 0 is plain diffuse."""
    checker = {"type": "checkerboard", "color0": {"type": "rgb", "value": 0.4},
               "color1": {"type": "rgb", "value": 0.8}, "to_uv": mi.ScalarTransform4f().scale([4, 4, 1])}
    bsdf = {"type": "phong", "diffuse_reflectance": checker, "specular_reflectance": 0.1, "exponent": 20}
    stand_in = albedo.stand_in(mi.load_dict(bsdf))
    assert stand_in.kind == "sampled" and stand_in.textured and 0.03 < stand_in.albedo[0] < 0.1
    scene = mi.load_dict({"type": "scene", "plane": square(T().scale([1, 1, 1]), bsdf=bsdf)})
    with pytest.warns(UserWarning, match="its diffuse reflectance \\+ sampled albedo"):
        p = patches_mod.build(scene, patch_size=0.05)
    rho = p.reflectance[:, 0] - stand_in.albedo[0]
    assert np.isclose(rho, 0.4, atol=1e-6).sum() > 100 and np.isclose(rho, 0.8, atol=1e-6).sum() > 100
    plain = albedo.stand_in(mi.load_dict({"type": "phong", "diffuse_reflectance": 0.6,
                                          "specular_reflectance": 0.0}))
    assert plain == albedo.StandIn("diffuse")
