"""lightpaths: expressions compiled right, classes partition the light, the image is path's, the classes
are the light they name (against local, depth:2, diffuse-only scenes, a caustic).

Statistics as tests/test_bdpt.py: ``RUNS`` independent renders a side, per-pixel Welch t-tests
(tests/stats.py) at family-wise α = 0.01 (Šidák), ≥ 99.5 % of channels passing, and 4×4 block means
(all passing) whose power is stated: the same test with one side scaled by ``POWER`` must fail.
"""

import itertools
import re

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy.ndimage import binary_erosion

import global_shading  # noqa: F401  (registers lightpaths)
import mitsuba_scenes
from compare.engine import methods
from global_shading.lightpaths import classes as lc
from global_shading.lightpaths.expressions import SCATTERING, SYMBOLS, compile_expression, events
from global_shading.lightpaths.tables import pack
from local_shading.errors import InputError

from stats import pixel_welch_test

ALPHA = 0.01
RES = 32
RUNS = 8
POWER = 1.03
NAMES = lc.names()


# -- the language -------------------------------------------------------------------

@pytest.mark.parametrize("expression, matching, other", [
    ("LE", ["LE"], ["LDE", "E", "L", "LSE"]),
    ("L[DG]E", ["LDE", "LGE", "LDTE", "LGTE"], ["LE", "LSE", "LDDE", "LDGE"]),
    ("LD+E", ["LDE", "LDDDE", "LDTDE"], ["LE", "LGE", "LDGDE", "LDSE"]),
    ("L.*S.*[DG]E", ["LSDE", "LDSGE", "LSTSTDE", "LSDDE"], ["LDE", "LSE", "LDSE", "LDDE"]),
    ("L(D|G)+DE", ["LDDE", "LGDE", "LGGDE"], ["LDE", "LGGE", "LSDE", "LDGE"]),
    ("L D ? E", ["LE", "LDE"], ["LDDE", "LGE"]),                 # spaces are ignored
    ("L<DT>E", ["LDTE"], ["LDE", "LDRE", "LGTE"]),
    ("LT+E", ["LDTE", "LSTE", "LSTGTE"], ["LSE", "LDTDE"]),
    ("L[^S]*E", ["LE", "LDGE", "LDTGE"], ["LSE", "LDSDE"]),
    ("L.*SE", ["LSE", "LDSE", "LSTSE"], ["LSDE", "LE"]),
    ("L(S|DG)*E", ["LE", "LSDGE", "LDGDGE"], ["LDE", "LGDE"]),
])
def test_dfa_matches_exactly_its_paths(expression, matching, other):
    dfa = compile_expression(expression)
    assert all(dfa.matches(p) for p in matching), [p for p in matching if not dfa.matches(p)]
    assert not any(dfa.matches(p) for p in other), [p for p in other if dfa.matches(p)]


def test_dfa_is_minimal_and_reads_eye_first():
    # L[DG]E reversed reads E, then one of D/G, then L: start, after E, after E[DG], accepting, dead
    dfa = compile_expression("L[DG]E")
    assert dfa.states == 5
    assert dfa.run(reversed(events("LDE"))) in dfa.accepting
    assert dfa.run(events("LDE")) not in dfa.accepting      # "EDL" read light first is no path


@pytest.mark.parametrize("text, message", [
    ("L(DE", "'(' is never closed at position 2"),
    ("LD)E", "')' without '(' at position 3"),
    ("L [D G E", "'[' is never closed at position 3"),
    ("LXE", "unknown event 'X' at position 2"),
    ("L*+?|E", "matches no light path"),
    ("*LE", "'*' repeats nothing at position 1"),
    ("L||E", "an empty alternative at position 3"),
    ("L[]E", "an empty [] at position 2"),
    ("L<DS>E", "<> matches no event at position 2"),
    ("", "the expression is empty"),
    ("D+", "matches no light path"),
    ("L" + "." * 14 + "D.*E", "more than 4096 states"),      # the 15th event before L is D: 2^15 eye first
])
def test_malformed_expressions_name_the_position(text, message):
    with pytest.raises(InputError, match=re.escape(message)):
        compile_expression(text)


def test_default_classes_partition_every_path():
    """Every L w E with |w| <= 5 (7 events) over the six scattering events, by brute force, and the product
    automaton for every length."""
    dfas = [compile_expression(e) for e in lc.expressions()]
    scattering = [SYMBOLS[k] for k in sorted(SCATTERING)]
    for length in range(6):
        for w in itertools.product(scattering, repeat=length):
            path = "L" + "".join(w) + "E"
            accepted = [c.name for c, d in zip(lc.DEFAULT, dfas) if d.matches(path)]
            assert len(accepted) == 1, (path, accepted)
    assert lc.partition_failures(dfas) == []


def test_partition_check_finds_the_gaps_and_overlaps():
    gaps = lc.partition_failures([compile_expression(e) for e in ("LE", "L[DG]E")])
    assert gaps and gaps[0] == ("LSRE", 0)                   # the shortest path no class has
    overlap = lc.partition_failures([compile_expression(e) for e in ("L.*E", "LD+E")])
    assert ("LDRE", 2) in overlap


def test_classes_option_text():
    assert lc.parse_classes("default") == lc.DEFAULT
    parsed = lc.parse_classes("seen=LE; L(D|G)+E")
    assert lc.names(parsed) == ["seen", "lpe2"] and lc.expressions(parsed) == ["LE", "L(D|G)+E"]
    assert lc.parse_classes(lc.format_classes(parsed)) == parsed
    assert lc.names(lc.parse_classes("default; whitted=L[DG]S*E")) == NAMES + ["whitted"]
    with pytest.raises(InputError, match="given twice"):
        lc.parse_classes("a=LE; a=LDE")
    with pytest.raises(InputError, match="class name '2x'"):
        lc.parse_classes("2x=LE")


def test_tables_split_only_what_an_expression_tells_apart():
    split = lambda *e: pack([compile_expression(x) for x in e])[2:]       # noqa: E731
    assert split(*lc.expressions()) == (False, False)       # the default classes: [DG] and S only
    assert split("LD+E") == (True, False)
    assert split("L<DT>E") == (True, True)
    assert split("LT*E") == (False, True)


def test_method_option_carries_expressions():
    method = methods.parse("lightpaths:classes=seen=LE;bleeding=L(D|G)(D|G)+E,max_depth=5")
    assert method.integrator() == {"type": "lightpaths", "max_depth": 5,
                                   "classes": "seen=LE;bleeding=L(D|G)(D|G)+E"}
    assert [m.name for m in methods.parse_list("path,lightpaths:classes=LE;LD+E,depth:2")] == \
        ["path", "lightpaths", "depth"]
    with pytest.raises(InputError, match="at position 3"):
        methods.parse("lightpaths:classes=LD(E")
    assert methods.parse("lightpaths").integrator() == {"type": "lightpaths", "max_depth": -1}


# -- renders ------------------------------------------------------------------------

def renders(scene, integrator, spp, seed=0, runs=RUNS):
    integ = mi.load_dict(integrator)
    return np.stack([np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed + i)) for i in range(runs)])


def split(images, names=NAMES):
    """(beauty K×H×W×3, {class: K×H×W×3}) of lightpaths renders."""
    return images[..., :3], {n: images[..., 3 + 3 * i:6 + 3 * i] for i, n in enumerate(names)}


def blocks(images, n=4):
    k, h, w, c = images.shape
    return images[:, :h - h % n, :w - w % n].reshape(k, n, h // n, n, w // n, c).mean(axis=(2, 4))


def assert_agree(a, b, what, power=POWER):
    pixels, _ = pixel_welch_test(a, b, alpha=ALPHA)
    block, _ = pixel_welch_test(blocks(a), blocks(b), alpha=ALPHA)
    scaled, _ = pixel_welch_test(blocks(a) * power, blocks(b), alpha=ALPHA)
    assert pixels >= 0.995, f"{what}: only {pixels:.2%} of pixel channels agree"
    assert block == 1.0, f"{what}: only {block:.2%} of block means agree"
    assert scaled < 1.0, f"{what}: no power: a {power - 1:.0%} scale still passes"


def load(name, **params):
    return mi.load_dict(mitsuba_scenes.build(name, **{"resolution": RES, **params}))


# key: (scene, parameters, max_depth, spp, power of the path test)
SCENES = {
    "cornell": ("cornell-box", {}, -1, 16, POWER),
    "glossy": ("phong-grid", {}, 5, 16, 1.05),      # phong highlights under a point light: spiky pixels, 5 %
    "mirrors": ("mirror-and-glass", {"light": "area"}, 6, 64, 1.10),     # caustics: noisier, 10 % power
}


@pytest.fixture(scope="module")
def rendered():
    """{key: (scene, lightpaths renders, path renders at twice the spp)} for SCENES, rendered once."""
    out = {}
    for key, (name, params, depth, spp, _) in SCENES.items():
        scene = load(name, **params)
        out[key] = (scene, renders(scene, {"type": "lightpaths", "max_depth": depth}, spp),
                    renders(scene, {"type": "path", "max_depth": depth}, 2 * spp, seed=100))
    return out


@pytest.mark.parametrize("key", list(SCENES))
def test_classes_sum_to_the_image(rendered, key):
    beauty, classes = split(rendered[key][1])
    total = sum(classes.values())
    np.testing.assert_allclose(total, beauty, rtol=1e-6, atol=1e-7)
    assert beauty.max() > 0


@pytest.mark.parametrize("key", list(SCENES))
def test_image_agrees_with_path(rendered, key):
    _, lightpaths, path = rendered[key]
    assert_agree(split(lightpaths)[0], path[..., :3], f"lightpaths vs path on {key}", SCENES[key][4])


def test_same_samples_as_path():
    """The estimator is path's, draw for draw: the same seed gives the same mean to float rounding."""
    scene = load("cornell-box", resolution=16)
    ours = renders(scene, {"type": "lightpaths", "max_depth": 5}, 16, runs=1)[0, ..., :3]
    theirs = renders(scene, {"type": "path", "max_depth": 5}, 16, runs=1)[0]
    assert abs(ours.mean() / theirs.mean() - 1) < 1e-5


@pytest.mark.parametrize("key", ["cornell", "glossy"])
def test_direct_class_is_the_local_model(rendered, key):
    """L[DG]E is what ray casting with the lecture's model computes (shadows on, no ambient);
    LE + L[DG]E is path at max_depth 2."""
    scene, lightpaths, _ = rendered[key]
    _, classes = split(lightpaths)
    local = renders(scene, {"type": "local", "shadows": True, "ambient": 0.0, "hide_emitters": True}, 16, seed=200)
    power = SCENES[key][4]
    assert_agree(classes["direct"], local, f"L[DG]E vs local on {key}", power)
    depth2 = renders(scene, {"type": "path", "max_depth": 2}, 16, seed=300)
    assert_agree(classes["emitters"] + classes["direct"], depth2, f"LE + L[DG]E vs depth:2 on {key}", power)


def test_diffuse_and_glossy_lobes_split_by_value():
    """With classes that tell D from G on phong spheres (k_d and k_s), LDE and LGE are local's diffuse
    and specular AOVs (the direct light through each lobe), and the image is still path's (the sampled
    lobe is drawn by the lobes' values and weighted: another estimator)."""
    scene = load("phong-grid")
    names = ["e", "d", "g", "other"]
    integ = {"type": "lightpaths", "max_depth": 4, "classes": "e=LE; d=LDE; g=LGE; other=L..+E|LSE"}
    beauty, classes = split(renders(scene, integ, 32), names)
    np.testing.assert_allclose(sum(classes.values()), beauty, rtol=1e-6, atol=1e-7)
    local = renders(scene, {"type": "local", "hide_emitters": True, "aovs": "diffuse,specular"}, 32, seed=400)
    assert_agree(classes["d"], local[..., 3:6], "LDE vs local's diffuse AOV", 1.05)
    assert_agree(classes["g"], local[..., 6:9], "LGE vs local's specular AOV", 1.10)   # highlights: spiky
    path = renders(scene, {"type": "path", "max_depth": 4}, 32, seed=500)
    assert_agree(beauty, path, "lightpaths with a D/G split vs path", 1.05)


def test_sampled_lobe_split_by_value():
    """A phong plane (k_d 0.3, k_s 0.6, n 8) under a large area light, seen near the mirror angle: much
    of the direct light comes by BSDF sampling (MIS), where the lobe is drawn by value and weighted.
    LDE and LGE are local's diffuse and specular AOVs. (Labelled by Mitsuba's sampled lobe instead, the
    lobe chosen by k_s : k_d, LDE came out 4.6 % low and failed the block test: measured.)"""
    T = mi.ScalarTransform4f
    phong = {"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": 0.3},
             "specular_reflectance": {"type": "rgb", "value": 0.6}, "exponent": 8.0}
    scene = mi.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": T().look_at(origin=[0, 0.8, 2.5], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": RES, "height": RES, "rfilter": {"type": "box"}}},
        "floor": {"type": "rectangle", "to_world": T().rotate([1, 0, 0], -90).scale(3), "bsdf": phong},
        "light": {"type": "rectangle", "to_world": T().translate([0, 1.5, -2]).rotate([1, 0, 0], 90).scale(3),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 1.0}}}})
    names = ["e", "d", "g", "other"]
    integ = {"type": "lightpaths", "max_depth": 3, "classes": "e=LE; d=LDE; g=LGE; other=L..+E|LSE"}
    _, classes = split(renders(scene, integ, 32), names)
    local = renders(scene, {"type": "local", "hide_emitters": True, "aovs": "diffuse,specular"}, 32, seed=400)
    assert_agree(classes["d"], local[..., 3:6], "LDE vs local's diffuse AOV", 1.05)
    assert_agree(classes["g"], local[..., 6:9], "LGE vs local's specular AOV", 1.05)


@pytest.mark.parametrize("material", ["mitsuba", "phong"])
def test_all_diffuse_scene_is_all_LDE(material):
    """Diffuse walls only (Mitsuba's diffuse, or phong with k_s = 0): LD*E is the whole image."""
    scene = load("cornell-box", material=material, resolution=16)
    beauty, classes = split(renders(scene, {"type": "lightpaths", "max_depth": 6, "classes": "LD*E"}, 8, runs=2),
                            ["lpe1"])
    np.testing.assert_allclose(classes["lpe1"], beauty, rtol=1e-6, atol=1e-7)
    assert beauty.mean() > 0.05


def test_furnace_bounce_by_bounce():
    """Inside a closed sphere of albedo ρ glowing L_e = 1 every path is L D^n E and carries ρ^n: the classes
    LE, LDE, LDDE and LDDD+E (max_depth 6: n <= 5) are 1, ρ, ρ², ρ³ (1 − ρ³)/(1 − ρ), every pixel's mean."""
    rho = 0.5
    scene = load("furnace", albedo=rho, resolution=16)
    names = ["zero", "one", "two", "more"]
    integ = {"type": "lightpaths", "max_depth": 6, "classes": "zero=LE; one=LDE; two=LDDE; more=LDDD+E"}
    beauty, classes = split(renders(scene, integ, 16, runs=1), names)
    expected = {"zero": 1.0, "one": rho, "two": rho ** 2, "more": rho ** 3 * (1 - rho ** 3) / (1 - rho)}
    for name, value in expected.items():
        assert abs(classes[name].mean() / value - 1) < 0.01, (name, classes[name].mean(), value)
    assert abs(beauty.mean() / ((1 - rho ** 6) / (1 - rho)) - 1) < 0.01


def test_sphere_under_the_sky_closed_form():
    """A convex diffuse sphere (ρ = 0.5) under a uniform environment of radiance 1: the sky seen is LE = 1,
    the sphere is L = ρ, all of it direct (L[DG]E: a convex object never lights itself)."""
    rho = 0.5
    scene = mi.load_dict({
        "type": "scene", "env": {"type": "constant", "radiance": 1.0},
        "sensor": {"type": "perspective", "fov": 40, "film": {"type": "hdrfilm", "width": 16, "height": 16,
                                                             "rfilter": {"type": "box"}},
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0])},
        "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rho}}}})
    beauty, classes = split(renders(scene, {"type": "lightpaths", "max_depth": 5}, 256, runs=1))
    sky, ball = classes["emitters"][0], classes["direct"][0]
    assert sky.max() <= 1 + 1e-6
    outside = (sky > 1 - 1e-6).all(axis=-1)              # all samples saw the sky: nothing of the ball
    assert outside.sum() > 50 and not ball[outside].any()
    inside = (sky == 0).all(axis=-1)
    assert inside.sum() > 50
    assert abs(ball[inside].mean() / rho - 1) < 0.01, ball[inside].mean()
    assert not (classes["indirect"].any() or classes["mirrors"].any() or classes["caustics"].any())


def test_no_specular_surfaces_no_caustics(rendered):
    _, classes = split(rendered["cornell"][1])
    for name in ("caustics", "mirrors", "rest"):
        assert not classes[name].any(), name
    assert classes["indirect"].mean() > 0.1 * classes["direct"].mean()        # colour bleeding is there


def _first_hits(scene, width, height):
    """First-hit positions (H×W×3) and hit mask at the pixel centres."""
    sensor = scene.sensors()[0]
    idx = dr.arange(mi.UInt32, width * height)
    uv = mi.Point2f((mi.Float(idx % width) + 0.5) / width, (mi.Float(idx // width) + 0.5) / height)
    ray, _ = sensor.sample_ray(0.0, 0.5, uv, mi.Point2f(0.5))
    si = scene.ray_intersect(ray)
    return np.array(si.p).reshape(3, -1).T.reshape(height, width, 3), np.array(si.is_valid()).reshape(height, width)


def _on_sphere(p, valid, centre, radius):
    """Pixels that see the sphere, 2 pixels in from its outline (the film's filter spreads samples)."""
    return binary_erosion(valid & (np.abs(np.linalg.norm(p - np.asarray(centre), axis=-1) - radius) < 1e-3),
                          iterations=2)


def test_reflection_and_transmission_events():
    """Classes that tell R from T on mirror-and-glass: what the eye sees last through a specular
    transmission (L.*<ST>E) or reflection (L.*<SR>E). Pixels of the silver ball see only reflection
    (a conductor has no T lobe): exactly zero through-light; pixels of the glass ball see mostly
    refracted light (Fresnel at n = 1.5 reflects ~4-10 %, more at grazing angles) and some reflected."""
    scene = load("mirror-and-glass", light="area")
    names = ["through", "reflected", "other"]
    integ = {"type": "lightpaths", "max_depth": 6, "classes": "through=L.*<ST>E; reflected=L.*<SR>E; other=L(.*[DG])?E"}
    beauty, classes = split(renders(scene, integ, 32, runs=2), names)
    np.testing.assert_allclose(sum(classes.values()), beauty, rtol=1e-6, atol=1e-7)
    p, valid = _first_hits(scene, RES, RES)
    mirror, glass = _on_sphere(p, valid, (-1.0, 0.8, 0.0), 0.8), _on_sphere(p, valid, (1.0, 0.8, 0.4), 0.8)
    assert mirror.sum() >= 10 and glass.sum() >= 10
    assert not classes["through"][:, mirror].any() and classes["reflected"][:, mirror].mean() > 0
    through = classes["through"][:, glass].sum() / beauty[:, glass].sum()
    reflected = classes["reflected"][:, glass].sum() / beauty[:, glass].sum()
    assert through > 0.7 and 0 < reflected < 0.3, (through, reflected)


def _in_ball_shadow(scene, width, height, light, centre, radius):
    """Pixels whose first hit (at the pixel centre) is on the floor (y = 0) and hidden from the point
    ``light`` by the sphere (centre, radius), where a glass ball can focus a caustic, and at least 3 pixels
    away from any pixel that sees something else (the film's filter spreads a pixel's samples)."""
    p, valid = _first_hits(scene, width, height)
    floor = valid & (np.abs(p[..., 1]) < 1e-3)
    d = np.asarray(light) - p
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    to_centre = np.asarray(centre) - p
    along = np.sum(to_centre * d, axis=-1)
    miss = np.sum(to_centre ** 2, axis=-1) - along ** 2
    return binary_erosion(floor, iterations=3, border_value=1) & (along > 0) & (miss < radius ** 2)


def test_caustic_class_carries_the_caustic():
    """The `caustic` scene (a small sphere light behind a glass ball): in the ball's shadow on the floor,
    most light is the caustic class (measured: 98 %; the rest is the light's penumbra), and the image
    there is ptracer's (region means, Welch). (In ``glass-caustic`` the point light's own caustic is
    out of a path tracer's reach; its caustic class holds only the back wall's light focused by the ball.)"""
    width, height = 48, 36
    scene = mi.load_dict(mitsuba_scenes.build("caustic", resolution=f"{width}x{height}"))
    region = _in_ball_shadow(scene, width, height, (0.0, 2.0, -3.0), (0.0, 0.5, 0.0), 0.5)
    assert region.sum() >= 20
    beauty, classes = split(renders(scene, {"type": "lightpaths"}, 128, runs=4))
    share = classes["caustics"][:, region].sum() / beauty[:, region].sum()
    assert share > 0.9, share
    ptracer = renders(scene, {"type": "ptracer"}, 32, seed=600, runs=4)      # it renders caustics well
    ours, theirs = beauty[:, region].mean(axis=(1, 2)), ptracer[:, region].mean(axis=(1, 2))
    result, _ = pixel_welch_test(ours[:, None, None, None], theirs[:, None, None, None], alpha=ALPHA)
    assert result == 1.0, (ours, theirs)


def test_scene_parameter_change_compiles_no_kernel():
    scene = load("cornell-box", resolution=16, box_specular=0.1)
    params = mi.traverse(scene)
    integrator = mi.load_dict({"type": "lightpaths", "max_depth": 5})
    np.array(mi.render(scene, integrator=integrator, spp=2))        # compiles once
    images = []
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        for i in range(3):
            params["white.diffuse_reflectance.value"] = mi.Color3f(0.41 + 0.07 * i, 0.5, 0.5)
            params.update()
            images.append(np.array(mi.render(scene, integrator=integrator, spp=2)))
        history = dr.kernel_history()
    compiled = [k for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit")]
    assert [k for k in history if k["type"] == dr.KernelType.JIT] and not compiled
    assert not np.array_equal(images[0], images[-1])


def test_method_render_carries_the_classes_as_aovs():
    """compare.render with the method: one RGB AOV per class (name.R, name.G, name.B), and the shares
    of a partition sum to 1."""
    from compare.engine.render import render
    result = render("cornell-box", "lightpaths:max_depth=4", spp=4, seed=1, resolution=16)
    assert sorted(result.aovs) == sorted(f"{n}.{c}" for n in NAMES for c in "RGB")
    shares = lc.shares(result.aovs, image=result.image)
    assert abs(sum(shares.values()) - 1) < 1e-5 and shares["caustics"] == 0 and shares["indirect"] > 0
    images = lc.class_images(result.aovs)
    np.testing.assert_allclose(sum(images.values()), result.image, rtol=1e-6, atol=1e-7)


def test_deterministic():
    scene = load("cornell-box", resolution=16)
    a, b = (renders(scene, {"type": "lightpaths", "max_depth": 4}, 4, seed=3, runs=1) for _ in range(2))
    assert np.array_equal(a, b)


def test_bad_options_are_one_line():
    with pytest.raises(Exception, match="rr_depth must be >= 1"):
        mi.load_dict({"type": "lightpaths", "rr_depth": 0})
    with pytest.raises(Exception, match="at position 2"):
        mi.load_dict({"type": "lightpaths", "classes": "a=L[DE"})


def test_on_the_diffuse_box_ld_star_e_agrees_with_radiosity_within_its_stated_error():
    """Radiosity computes L D* E: on the all-diffuse Cornell box the lightpaths classes of that form
    (emitters, direct, indirect) hold all the light (the S classes are exactly 0), and radiosity at its
    defaults (its display at the same spp, so lamp-edge pixels are averaged alike) is within the
    discretisation error radiosity states for this scene, relMSE ≤ 0.005 (issue 26's bound; measured here
    0.0020 at 32²), plus three times the Monte Carlo noise of the lightpaths image (its two halves)."""
    from compare import metrics
    from compare.engine.render import render
    classes = lc
    spec = dict(resolution=32, material="mitsuba")
    rad = render("cornell-box", "radiosity", 64, 0, **spec).image
    halves = [classes.class_images(render("cornell-box", "lightpaths", 256, seed, **spec).aovs) for seed in (0, 1)]
    ld = [sum(h[c] for c in ("emitters", "direct", "indirect")) for h in halves]
    assert all(float(np.abs(h[c]).max()) == 0.0 for h in halves for c in ("caustics", "mirrors", "rest"))
    noise = metrics.relmse(ld[0], ld[1]) / 4          # the mean of two halves: half the variance of one
    assert metrics.relmse((ld[0] + ld[1]) / 2, rad) <= 0.005 + 3 * noise


def test_whitted_is_the_class_l_dg_s_star_e_on_mirror_and_glass():
    """Whitted's recursive ray tracing (both rays at glass, local shading at the end) computes L[DG]?S*E:
    on mirror-and-glass the lightpaths class of that expression equals the whitted image — relMSE no
    larger than 3x the class image's own Monte Carlo noise (two halves; measured 2.1e-4 against a noise
    of 2.6e-4 at 32², 256 spp) and image means within 1 %."""
    from compare import metrics
    from compare.engine.render import render
    spec = dict(resolution=32)
    whitted = render("mirror-and-glass", "whitted", 256, 0, **spec).image
    halves = [render("mirror-and-glass", "lightpaths:classes=w=L[DG]?S*E", 256, seed, **spec).aovs
              for seed in (0, 1)]
    images = [np.stack([h[f"w.{c}"] for c in "RGB"], -1).reshape(whitted.shape) for h in halves]
    mean = (images[0] + images[1]) / 2
    noise = metrics.relmse(images[0], images[1]) / 4
    assert metrics.relmse(mean, whitted) <= 3 * noise
    assert abs(float(mean.mean()) / float(whitted.mean()) - 1) < 0.01
