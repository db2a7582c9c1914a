"""The phong BSDF, verified the way Mitsuba verifies its own BSDFs."""

import math
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

from local_shading.errors import InputError
from local_shading.phong import blinn_normalization

RNG = np.random.default_rng(7)


def phong(**params):
    return mi.load_dict({"type": "phong", **params})


def interaction(wi, n=1):
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = wi
    return si


def directions(count, rng=RNG):
    """Random directions in the upper hemisphere (local frame), numpy (N, 3)."""
    v = rng.normal(size=(count, 3))
    v[:, 2] = np.abs(v[:, 2]) + 1e-3
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def vec(a):
    return mi.Vector3f(*(mi.Float(np.ascontiguousarray(a[:, i])) for i in range(3)))


def closed_form(wi, wo, k_d, k_s, n, lobe, normalized):
    """f · cos θ of the docstring's formulas, in numpy."""
    cos_o = wo[:, 2]
    if lobe == "phong":
        reflected = wi * np.array([-1, -1, 1])
        cos_a = np.maximum(np.sum(reflected * wo, axis=1), 0)
    else:
        h = wi + wo
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        cos_a = np.maximum(h[:, 2], 0)
    if not normalized:
        return k_d * cos_o + k_s * cos_a ** n
    c = (n + 2) / (2 * math.pi) if lobe == "phong" else blinn_normalization(n)
    return (k_d / math.pi + k_s * c * cos_a ** n) * cos_o


# -- sampling matches pdf (chi²) ---------------------------------------------------------

MIXES = [(0.3, 0.6), (0.7, 0.2), (0.0, 1.0)]


@pytest.mark.parametrize("lobe", ["phong", "blinn"])
@pytest.mark.parametrize("exponent", [1, 10, 100, 1000])
@pytest.mark.parametrize("theta", [0, 45, 85])
def test_chi2_sampling_matches_pdf(lobe, exponent, theta):
    k_d, k_s = MIXES[(exponent + theta) % 3]
    t = math.radians(theta)
    sample, pdf = BSDFAdapter("phong", {"type": "phong", "diffuse_reflectance": k_d,
                                        "specular_reflectance": k_s, "exponent": exponent, "lobe": lobe},
                              wi=mi.Vector3f(math.sin(t), 0.0, math.cos(t)))
    # sharp lobes need fine bins and fine pdf quadrature, or the test measures its own error
    res = 401 if exponent >= 1000 else 201
    test = ChiSquareTest(domain=SphericalDomain(), sample_func=sample, pdf_func=pdf, sample_dim=3,
                         res=res, ires=16)
    assert test.run(), test.messages


# -- values ---------------------------------------------------------------------------------

@pytest.mark.parametrize("lobe", ["phong", "blinn"])
@pytest.mark.parametrize("normalized", [True, False])
def test_eval_equals_the_closed_form(lobe, normalized):
    k_d, k_s, n = (0.4, 0.5, 17.0) if normalized else (0.9, 0.8, 17.0)
    bsdf = phong(diffuse_reflectance=k_d, specular_reflectance=k_s, exponent=n, lobe=lobe,
                 normalized=normalized)
    wi, wo = directions(2000), directions(2000)
    # half of them near the mirror direction, where the lobe is large
    wo[:1000] = wi[:1000] * np.array([-1, -1, 1]) + RNG.normal(0, 0.05, (1000, 3))
    wo[:1000, 2] = np.abs(wo[:1000, 2])
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    value = np.array(bsdf.eval(mi.BSDFContext(), interaction(vec(wi), 2000), vec(wo)))[0]
    expected = closed_form(wi, wo, k_d, k_s, n, lobe, normalized)
    assert np.allclose(value, expected, rtol=1e-5, atol=1e-7)


def test_back_facing_directions_are_black():
    bsdf = phong(diffuse_reflectance=0.5, specular_reflectance=0.3)
    wi = directions(100)
    wo = directions(100) * np.array([1, 1, -1])
    ctx = mi.BSDFContext()
    assert np.all(np.array(bsdf.eval(ctx, interaction(vec(wi), 100), vec(wo))) == 0)
    assert np.all(np.array(bsdf.eval(ctx, interaction(vec(wo), 100), vec(wi))) == 0)


@pytest.mark.parametrize("lobe", ["phong", "blinn"])
def test_sample_weight_is_eval_over_pdf_and_eval_pdf_agrees(lobe):
    bsdf = phong(diffuse_reflectance=0.3, specular_reflectance=0.5, exponent=40, lobe=lobe)
    count = 5000
    wi = vec(directions(count))
    si = interaction(wi, count)
    ctx = mi.BSDFContext()
    s1 = mi.Float(RNG.random(count))
    s2 = mi.Point2f(mi.Float(RNG.random(count)), mi.Float(RNG.random(count)))
    bs, weight = bsdf.sample(ctx, si, s1, s2)
    value, pdf = bsdf.eval_pdf(ctx, si, bs.wo)
    value2, pdf2 = bsdf.eval(ctx, si, bs.wo), bsdf.pdf(ctx, si, bs.wo)
    weight, value, pdf = np.array(weight), np.array(value), np.array(pdf)
    assert np.array_equal(value, np.array(value2)) and np.array_equal(pdf, np.array(pdf2))
    assert np.allclose(np.array(bs.pdf), pdf, rtol=1e-6)
    ok = pdf > 0
    assert ok.mean() > 0.9
    assert np.allclose(weight[:, ok], value[:, ok] / pdf[ok], rtol=1e-4)
    assert np.all(weight[:, ~ok] == 0)


@pytest.mark.parametrize("lobe", ["phong", "blinn"])
def test_normalized_model_is_reciprocal(lobe):
    bsdf = phong(diffuse_reflectance=0.3, specular_reflectance=0.6, exponent=25, lobe=lobe)
    a, b = directions(3000), directions(3000)
    ctx = mi.BSDFContext()
    f_ab = np.array(bsdf.eval(ctx, interaction(vec(a), 3000), vec(b)))[0] / b[:, 2]
    f_ba = np.array(bsdf.eval(ctx, interaction(vec(b), 3000), vec(a)))[0] / a[:, 2]
    assert np.allclose(f_ab, f_ba, rtol=1e-5)


# -- white furnace ------------------------------------------------------------------------

def albedo(bsdf, theta_deg, count=400_000, seed=0):
    """Directional albedo ∫ f cos θ dω, estimated as the mean sample weight; and its std error."""
    rng = np.random.default_rng(seed)
    t = math.radians(theta_deg)
    si = interaction(mi.Vector3f(math.sin(t), 0.0, math.cos(t)), count)
    s1 = mi.Float(rng.random(count))
    s2 = mi.Point2f(mi.Float(rng.random(count)), mi.Float(rng.random(count)))
    _, weight = bsdf.sample(mi.BSDFContext(), si, s1, s2)
    w = np.array(weight)[0]
    return float(w.mean(dtype=np.float64)), float(w.std(dtype=np.float64)) / math.sqrt(count)


@pytest.mark.parametrize("lobe", ["phong", "blinn"])
@pytest.mark.parametrize("exponent", [1, 10, 100, 1000])
def test_normalized_albedo_never_exceeds_kd_plus_ks(lobe, exponent):
    k_d, k_s = 0.2, 0.8
    bsdf = phong(diffuse_reflectance=k_d, specular_reflectance=k_s, exponent=exponent, lobe=lobe)
    values = {theta: albedo(bsdf, theta) for theta in (0, 20, 40, 60, 75, 89)}
    for theta, (a, err) in values.items():
        assert a <= k_d + k_s + 4 * err + 1e-4, (theta, a)
    # at normal incidence both normalizations are exact: the albedo is k_d + k_s
    a0, err0 = values[0]
    assert a0 == pytest.approx(k_d + k_s, abs=4 * err0 + 2e-3)


def test_blinn_normalization_closed_form_against_quadrature():
    for n in (1.0, 7.0, 64.0, 900.0):
        theta = np.linspace(0, math.pi / 2, 200_001)
        integrand = np.cos(theta / 2) ** n * np.cos(theta) * np.sin(theta)
        integral = 2 * math.pi * np.trapezoid(integrand, theta)
        assert blinn_normalization(n) * integral == pytest.approx(1.0, rel=1e-6)
    # the popular (n+8)/(8π) overshoots the exact constant at low n
    assert (1 + 8) / (8 * math.pi) > blinn_normalization(1.0)


def test_classic_albedo_exceeds_one():
    # the classic diffuse term k_d cos θ has albedo π k_d: above 1 for any k_d > 1/π
    a, err = albedo(phong(diffuse_reflectance=0.5, specular_reflectance=0.0, normalized=False), 30)
    assert a == pytest.approx(math.pi * 0.5, abs=4 * err + 1e-3) and a > 1


# -- in a scene ---------------------------------------------------------------------------------

@pytest.mark.parametrize("integrator", ["path", "direct"])
def test_kd_only_phong_renders_like_mitsuba_diffuse(integrator):
    from compare import render
    ours = render("cornell-box", integrator, spp=8, resolution=32, material="phong").image
    theirs = render("cornell-box", integrator, spp=8, resolution=32, material="mitsuba").image
    assert np.allclose(ours, theirs, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("normalized", [True, False])
@pytest.mark.parametrize("light", [(0.0, 0.0, 1.0), (0.8, -0.3, 1.0), (1.5, 1.0, 0.5)])
def test_plane_under_a_point_light_matches_the_closed_form(normalized, light):
    from compare import render
    from mitsuba_scenes.validation import lit_plane_radiance
    params = dict(resolution=16, albedo=0.6, intensity=5.0, light_x=light[0], light_y=light[1],
                  height=light[2], extent=0.0005, material="phong" if normalized else "phong-classic")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        image = render("lit-plane", "direct", spp=16, **params).image
    expected = lit_plane_radiance(normalized=normalized, **params)
    assert np.allclose(image, expected[:, :, None], rtol=1e-4)


def test_classic_phong_under_a_global_method_is_refused(store):
    from compare import render
    with pytest.raises(InputError, match="albedo π·k_d"):
        render("lit-plane", "path", spp=1, resolution=8, material="phong-classic", seed=11)
    with pytest.raises(InputError, match="normalized Phong"):          # a cached render neither
        store.render("lit-plane", "depth:2", spp=1, resolution=8, material="phong-classic", seed=12)
    render("lit-plane", "direct", spp=1, resolution=8, material="phong-classic", seed=12)


def test_material_sweeps_never_recompile():
    import mitsuba_scenes
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=16, box_specular=0.1))
    params = mi.traverse(scene)
    integrator = mi.load_dict({"type": "path"})
    np.array(mi.render(scene, integrator=integrator, spp=2))        # compiles once
    images = []
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        for i in range(5):
            params["box.exponent"] = 13.0 + 17.0 * i
            params["white.diffuse_reflectance.value"] = mi.Color3f(0.41 + 0.07 * i, 0.5, 0.5)
            params.update()
            images.append(np.array(mi.render(scene, integrator=integrator, spp=2)))
        history = dr.kernel_history()
    compiled = [k for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit")]
    launched = [k for k in history if k["type"] == dr.KernelType.JIT]
    assert launched and not compiled
    assert not np.array_equal(images[0], images[-1])     # the changes did reach the kernel


@pytest.mark.parametrize("params, message", [
    ({"exponent": -2.0}, "exponent must be a positive number"),
    ({"exponent": 0.0}, "exponent must be a positive number"),
    ({"diffuse_reflectance": 1.5}, "diffuse_reflectance must lie in"),
    ({"diffuse_reflectance": 0.7, "specular_reflectance": 0.5}, "not energy conserving"),
    ({"lobe": "cook-torrance"}, "unknown lobe 'cook-torrance'"),
])
def test_bad_parameters_name_the_parameter_and_the_object(params, message):
    with pytest.raises(Exception, match=message) as info:
        mi.load_dict({"type": "scene", "shiny-floor": {"type": "rectangle", "bsdf": {
            "type": "phong", "id": "shiny-floor-material", **params}}})
    assert "shiny-floor-material" in str(info.value)


def test_classic_mode_accepts_the_lecture_values():
    bsdf = phong(diffuse_reflectance=0.9, specular_reflectance=0.8, normalized=False)
    assert "classic" in str(bsdf)


def test_textures_work_and_their_maximum_is_energy_checked():
    checker = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.2] * 3},
               "color1": {"type": "rgb", "value": [0.8] * 3}}
    mi.load_dict({"type": "phong", "diffuse_reflectance": checker, "specular_reflectance": 0.15})
    with pytest.raises(Exception, match="not energy conserving"):
        mi.load_dict({"type": "phong", "diffuse_reflectance": checker, "specular_reflectance": 0.3})
    # a textured plane: local and Mitsuba's direct see the same texture (point light: no noise but jitter)
    import mitsuba_scenes
    scene = mitsuba_scenes.build("lit-plane", resolution=16)
    scene["plane"]["bsdf"] = {"type": "phong", "diffuse_reflectance": checker, "specular_reflectance": 0.1,
                              "exponent": 20.0}
    loaded = mi.load_dict(scene)
    images = [np.array(mi.render(loaded, integrator=mi.load_dict(i), spp=4, seed=1))
              for i in ({"type": "local"}, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0})]
    assert np.allclose(images[0], images[1], rtol=1e-5, atol=1e-7)
    assert images[0].max() / max(images[0].min(), 1e-9) > 2        # the checker shows
