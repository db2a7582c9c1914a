"""The scene library: every scene renders both ways; closed forms; users' XML; phongify."""

import math
import textwrap

import mitsuba as mi
import numpy as np
import pytest

import mitsuba_scenes
from compare import render
from local_shading.errors import InputError
from mitsuba_scenes.validation import lit_plane_radiance

ALL = mitsuba_scenes.names()


def test_the_library_has_the_teaching_scenes():
    for name in ("cornell-box", "cornell-box-point", "apple", "phong-spheres", "light-types",
                 "multiple-lights", "shading-modes", "mirror-and-glass", "indirect-room", "furnace",
                 "lit-plane"):
        assert name in ALL


# scenes whose camera sees only light that bounced at least once (door-ajar: the lamp next door faces away from
# the door): local shading, direct light only, renders them black, and must
INDIRECT_ONLY = {"door-ajar"}


@pytest.mark.parametrize("name", ALL)
def test_every_scene_renders_local_and_global(name):
    d = mitsuba_scenes.describe(name)
    assert d["title"] and len(d["look"]) > 80 and d["concepts"]
    assert {"resolution", "material"} <= {p["name"] for p in d["parameters"]}
    for method, spp in (("local", 4), ("path", 8)):
        image = render(name, method, spp=spp, resolution=32).image
        assert image.shape == (32, 32, 3)
        assert np.isfinite(image).all() and image.min() >= 0
        if method == "local" and name in INDIRECT_ONLY:
            assert image.max() == 0, (name, method, image.max())
        else:
            assert image.mean() > 1e-3, (name, method)


def test_global_illumination_adds_light_where_local_misses_it():
    local = render("indirect-room", "local", spp=4, resolution=32).image.mean()
    path = render("indirect-room", "path", spp=32, resolution=32).image.mean()
    assert path > 3 * local


@pytest.mark.parametrize("material", ["phong", "mitsuba"])
def test_furnace_closed_forms(material):
    rho, le = 0.6, 1.0
    # path tracing converges to L_e / (1 − ρ); max_depth k gives L_e (1 − ρ^k)/(1 − ρ)
    images = [render("furnace", "path", spp=64, seed=s, albedo=rho, material=material).image for s in range(4)]
    values = np.asarray(images).reshape(-1)
    stderr = values.std() / math.sqrt(values.size / 3)
    assert abs(values.mean() - le / (1 - rho)) < 4 * stderr + 1e-3
    for k in (1, 2, 3):
        image = render("furnace", f"depth:{k}", spp=16, albedo=rho, material=material).image
        expected = le * (1 - rho ** k) / (1 - rho)
        values = image.reshape(-1)
        # Mitsuba's bounded path is 0.10-0.15 % bright inside a sphere (seen with its own diffuse
        # too, at 256 spp × 3 seeds; our local integrator gives the closed form to 1e-5): allow 0.3 %
        tolerance = 4 * values.std() / math.sqrt(values.size / 3) + 3e-3 * expected
        assert abs(values.mean() - expected) < tolerance, (k, values.mean(), expected)
    # local illumination is emission + one bounce of the wall's own light: the k = 2 term, exactly
    local = render("furnace", "local", spp=4, albedo=rho, material=material).image
    assert np.allclose(local, le * (1 + rho), rtol=1e-3)


@pytest.mark.parametrize("method", ["local", "path"])
def test_lit_plane_closed_form(method):
    params = dict(resolution=16, albedo=0.5, intensity=3.0, height=1.0, light_x=0.2, light_y=0.1, extent=0.0005)
    image = render("lit-plane", method, spp=16, **params).image[:, :, 0]
    # nothing else in the scene: local and global agree with the closed form (path is noise-free here)
    assert np.allclose(image, lit_plane_radiance(**params), rtol=1e-4)


def test_parameter_validation_names_the_valid_ones():
    with pytest.raises(InputError, match="unknown parameter colour .*valid: resolution"):
        mitsuba_scenes.build("apple", colour="red")
    with pytest.raises(InputError, match="outside its range"):
        mitsuba_scenes.build("furnace", albedo=1.5)
    with pytest.raises(InputError, match="must be one of point, area"):
        mitsuba_scenes.build("apple", light="laser")
    with pytest.raises(InputError, match="unknown scene 'nope'"):
        mitsuba_scenes.build("nope")
    with pytest.raises(InputError, match="outside 1..8192"):
        mitsuba_scenes.build("apple", resolution="10x99999")


def test_materials_flavours():
    for flavour, bsdf in (("phong", "phong"), ("phong-classic", "phong"), ("mitsuba", "diffuse")):
        scene = mitsuba_scenes.build("cornell-box", material=flavour)
        assert scene["white"]["type"] == bsdf
        if flavour != "mitsuba":
            assert scene["white"]["normalized"] == (flavour == "phong")


# -- users' own scenes -------------------------------------------------------------------------

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 4//1\nf 1//1 4//1 3//1\n"


@pytest.fixture
def user_scene(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "quad.obj").write_text(OBJ)
    xml = textwrap.dedent("""\
        <scene version="3.0.0">
            <default name="spp" value="4"/>
            <default name="albedo" value="0.6"/>
            <sensor type="perspective">
                <float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0.5, 0.5, 3" target="0.5, 0.5, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/></film>
                <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
            </sensor>
            <bsdf type="roughplastic" id="shiny">
                <rgb name="diffuse_reflectance" value="$albedo, 0.3, 0.2"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
            <shape type="obj">
                <string name="filename" value="meshes/quad.obj"/>
                <ref id="shiny"/>
            </shape>
            <shape type="sphere">
                <point name="center" x="0.5" y="0.5" z="0.4"/><float name="radius" value="0.2"/>
                <bsdf type="conductor"/>
            </shape>
            <shape type="rectangle">
                <transform name="to_world"><scale value="0.3"/><lookat origin="0.5, 2.5, 2" target="0.5, 0.5, 0" up="0, 0, 1"/></transform>
                <emitter type="area"><rgb name="radiance" value="20"/></emitter>
            </shape>
            <shape type="sphere">
                <point name="center" x="-0.6" y="0.5" z="0.3"/><float name="radius" value="0.2"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.7, 0.2"/></bsdf>
            </shape>
        </scene>
    """)
    path = tmp_path / "user.xml"
    path.write_text(xml)
    return path


def test_user_xml_loads_with_params_phongifies_and_renders(user_scene):
    scene = mitsuba_scenes.load(user_scene, albedo=0.4)
    assert len(scene.shapes()) >= 3
    result = mitsuba_scenes.phongify(user_scene)
    assert any("roughplastic -> phong" in c and "n=48" in c for c in result.converted)   # 2/0.2² − 2
    assert any("diffuse -> phong" in c for c in result.converted)
    assert any("conductor" in k for k in result.kept)
    phongified = mitsuba_scenes.load(user_scene, phongify=True)
    types = {type(s.bsdf()).__name__ for s in phongified.shapes()}
    assert "Phong" in types
    for method in ("local", "path", "whitted"):
        image = render(str(user_scene), method, spp=4, phongify=True).image
        assert np.isfinite(image).all() and image.mean() > 1e-3


def test_phongify_dict_keeps_delta_materials_and_conserves_energy():
    scene = mitsuba_scenes.build("mirror-and-glass", material="mitsuba")
    scene["plastic-thing"] = {"type": "sphere", "bsdf": {"type": "plastic",
                                                         "diffuse_reflectance": {"type": "rgb", "value": [1, 1, 1]}}}
    result = mitsuba_scenes.phongify(scene)
    converted = result.scene
    assert converted["floor"]["bsdf"]["type"] == "phong"
    assert converted["mirror-ball"]["bsdf"]["type"] == "conductor"
    assert converted["glass-ball"]["bsdf"]["type"] == "dielectric"
    plastic = converted["plastic-thing"]["bsdf"]
    ks = plastic["specular_reflectance"]
    assert ks == pytest.approx(((1.49 - 1.000277) / (1.49 + 1.000277)) ** 2)
    assert max(plastic["diffuse_reflectance"]["value"]) + ks <= 1 + 1e-9
    mi.load_dict(converted)        # loads: every converted phong passes its energy check


def test_bad_user_scenes_are_one_clear_line(tmp_path, user_scene):
    broken = tmp_path / "broken.xml"
    broken.write_text("<scene version='3.0.0'>\n  <shape type='sphere'>\n</scene>\n")
    with pytest.raises(InputError) as info:
        mitsuba_scenes.load(broken)
    assert str(broken) in str(info.value) and "\n" not in str(info.value)

    missing = tmp_path / "missing.xml"
    missing.write_text(user_scene.read_text().replace("meshes/quad.obj", "meshes/nope.obj"))
    with pytest.raises(InputError, match="nope.obj") as info:
        mitsuba_scenes.load(missing)
    assert "\n" not in str(info.value)

    unknown = tmp_path / "unknown.xml"
    unknown.write_text(user_scene.read_text().replace('type="conductor"', 'type="unobtainium"'))
    with pytest.raises(InputError, match="unobtainium") as info:
        mitsuba_scenes.load(unknown)
    assert "\n" not in str(info.value)

    with pytest.raises(InputError, match="no such scene file"):
        mitsuba_scenes.load(tmp_path / "absent.xml")


def test_scenes_command_lists_and_describes(capsys):
    from compare.cli import main
    assert main(["scenes"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in ALL)
    assert main(["scenes", "apple"]) == 0
    text = capsys.readouterr().out
    assert "colour bleeding" in text and "light_colour" in text
    assert main(["scenes", "nope"]) == 2


def test_the_scene_catalogue_is_the_registry():
    """`lightgap scenes` reads mitsuba_scenes/data/scenes.json without importing Mitsuba: it must say
    what the live registry says, scene for scene (regenerate: python -m mitsuba_scenes.catalogue)."""
    from mitsuba_scenes import catalogue
    assert catalogue.CATALOGUE.read_text(encoding="utf-8") == catalogue.text(), \
        "mitsuba_scenes/data/scenes.json is stale: run python -m mitsuba_scenes.catalogue"


def test_scenes_command_describes_from_the_registry_too(capsys):
    """Each scene's description and parameter lines as the registry itself gives them (the catalogue's reader)."""
    from compare.cli import main
    for name in ("why-red", "cornell-box"):
        assert main(["scenes", name]) == 0
        lines = capsys.readouterr().out.splitlines()
        expected = ["  " + p.describe() for p in mitsuba_scenes.get(name).parameters]
        assert lines[-len(expected):] == expected
        assert lines[0] == f"{name}: {mitsuba_scenes.describe(name)['title']}"


def test_no_shipped_mesh_is_over_1_mb():
    from pathlib import Path
    for path in (Path(mitsuba_scenes.__file__).parent / "data").iterdir():
        assert path.stat().st_size < 1_000_000, path


def test_phongify_converts_inside_twosided_once(tmp_path):
    converted = mitsuba_scenes.phongify({"type": "scene", "s": {"type": "sphere", "bsdf": {
        "type": "twosided", "material": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.3] * 3}}}}})
    bsdf = converted.scene["s"]["bsdf"]
    assert bsdf["type"] == "twosided" and bsdf["material"]["type"] == "phong"
    assert len(converted.converted) == 1
    xml = tmp_path / "two.xml"
    xml.write_text('<scene version="3.0.0"><bsdf type="twosided" id="cloth"><bsdf type="roughplastic"/></bsdf>'
                   '<bsdf type="twosided" id="metal"><bsdf type="conductor"/></bsdf></scene>')
    result = mitsuba_scenes.phongify(xml)
    assert len(result.converted) == 1 and "cloth/twosided: roughplastic -> phong" in result.converted[0]
    assert result.kept == ["metal/twosided: conductor (perfectly specular: Whitted ray tracing follows it)"]
    assert mi.load_string(result.scene) is not None


def test_shapes_and_lights_load_in_the_order_they_are_written():
    """Mitsuba's default loader orders merged shapes and area lights by address (it changed from
    process to process: 2 images of one seed); mitsuba_scenes.load_dict keeps the written order, on
    which a path tracer's choice of light and radiosity's patch ids depend."""
    scene_dict = mitsuba_scenes.build("cornell-box", resolution=16)
    for k, colour in (("light2", [1, 0, 0]), ("light3", [0, 1, 0])):
        emitter = {"type": "area", "radiance": {"type": "rgb", "value": colour}}
        scene_dict[k] = {**scene_dict["light"], "emitter": emitter}
    written = [k for k, v in scene_dict.items() if isinstance(v, dict) and v.get("type") in ("rectangle", "cube")]
    scenes = [mitsuba_scenes.load_dict(scene_dict) for _ in range(3)]
    for scene in scenes:
        assert [shape.id() for shape in scene.shapes()] == written
        assert [emitter.get_shape().id() for emitter in scene.emitters()] == ["light", "light2", "light3"]


# -- phongify on the scenes users bring (issue 30, item 3) ------------------------------------------

def _scene_with_included_materials(tmp_path):
    """scenes/s.xml with <path value="../common"/> and an included file holding its materials
    (as Mitsuba's cbox-rgb.xml and docs scenes are written)."""
    (tmp_path / "common" / "meshes").mkdir(parents=True)
    (tmp_path / "scenes" / "fragments").mkdir(parents=True)
    (tmp_path / "common" / "meshes" / "quad.obj").write_text(
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n")
    (tmp_path / "scenes" / "fragments" / "materials.xml").write_text(textwrap.dedent("""\
        <scene version="3.0.0">
          <bsdf type="diffuse" id="wall"><rgb name="reflectance" value="0.5, 0.4, 0.3"/></bsdf>
          <bsdf type="roughconductor" id="carbon"><string name="material" value="a-C"/>
            <float name="alpha" value="0.2"/></bsdf>
        </scene>"""))
    xml = tmp_path / "scenes" / "s.xml"
    xml.write_text(textwrap.dedent("""\
        <scene version="3.0.0">
          <path value="../common"/>
          <include filename="fragments/materials.xml"/>
          <sensor type="perspective">
            <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
          </sensor>
          <shape type="obj"><string name="filename" value="meshes/quad.obj"/><ref id="wall"/></shape>
          <shape type="sphere"><float name="radius" value="0.3"/><ref id="carbon"/></shape>
          <emitter type="point"><point name="position" x="0" y="0" z="3"/><rgb name="intensity" value="5"/></emitter>
        </scene>"""))
    return xml


def test_phongify_converts_the_materials_of_included_files(tmp_path, monkeypatch):
    """materials in an <include>d file -> converted and listed (they were silently kept); the scene
    loads phongified from another folder, its <path> and mesh found."""
    xml = _scene_with_included_materials(tmp_path)
    result = mitsuba_scenes.phongify(xml)
    assert [line.split(" -> ")[0] for line in result.converted] == ["wall: diffuse", "carbon: roughconductor"]
    monkeypatch.chdir("/")
    scene = mitsuba_scenes.load(xml, phongify=True)
    assert sorted(type(s.bsdf()).__name__ for s in scene.shapes()) == ["Phong", "Phong"]


def test_phongify_takes_a_rough_conductors_k_s_from_its_own_fresnel_reflectance(tmp_path):
    """a-C (amorphous carbon) reflects about 0.28/0.19/0.17 at normal incidence (issue 30), not a
    generic 0.9; a conductor of η = 0.2, k = 3 reflects ((η−1)² + k²)/((η+1)² + k²) = 0.92337."""
    result = mitsuba_scenes.phongify(_scene_with_included_materials(tmp_path))
    carbon = next(line for line in result.converted if line.startswith("carbon"))
    r, g, b = (float(v) for v in carbon.split("k_s=(")[1].split(")")[0].split(","))
    assert (round(r, 2), round(g, 2), round(b, 2)) == (0.28, 0.19, 0.17)
    metal = mitsuba_scenes.phongify({"type": "scene", "s": {"type": "sphere", "bsdf": {
        "type": "roughconductor", "eta": 0.2, "k": 3.0, "alpha": 0.1}}})
    ks = metal.scene["s"]["bsdf"]["specular_reflectance"]["value"]
    assert ks == pytest.approx([9.64 / 10.44] * 3, abs=1e-4)


def test_phongify_looks_named_indices_of_refraction_up_in_mitsubas_table(tmp_path):
    """roughplastic with int_ior="bk7" (Mitsuba's table: 1.5046) -> k_s = F0(1.5046, 1.000277), not plastic's 1.49 default."""
    from mitsuba_scenes.phongify import fresnel_f0
    xml = tmp_path / "p.xml"
    xml.write_text('<scene version="3.0.0"><bsdf type="roughplastic" id="p"><string name="int_ior" value="bk7"/>'
                   '</bsdf></scene>')
    expected = fresnel_f0(1.5046, 1.000277)
    assert f"k_s={expected:.3g}" in mitsuba_scenes.phongify(xml).converted[0]
    as_dict = mitsuba_scenes.phongify({"type": "scene", "s": {"type": "sphere", "bsdf": {
        "type": "plastic", "int_ior": "bk7"}}})
    assert as_dict.scene["s"]["bsdf"]["specular_reflectance"] == pytest.approx(expected, rel=1e-4)
    xml.write_text(xml.read_text().replace("bk7", "banana"))
    with pytest.raises(InputError, match="'banana' is not an index of refraction"):
        mitsuba_scenes.phongify(xml)
