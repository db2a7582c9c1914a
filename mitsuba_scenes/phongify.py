"""``phongify``: turn a user's materials into the closest ``phong``, so local and global share one.

=================  =============================================================================
Mitsuba BSDF       becomes
=================  =============================================================================
``diffuse``        phong, k_d = reflectance, k_s = 0
``plastic``        phong, k_d = diffuse_reflectance · (1 − F0), k_s = F0 · specular_reflectance,
                   n = 1000 (a smooth coat)
``roughplastic``   as plastic, with n = 2/α² − 2 (the Phong exponent whose lobe matches a
                   Beckmann lobe of roughness α: Walter et al., EGSR 2007, eq. 30)
``roughconductor`` phong, k_d = 0, k_s = the conductor's own reflectance at normal incidence
                   (its η, k or named ``material``, times specular_reflectance: Mitsuba's
                   smooth ``conductor`` with those values, sampled at θ = 0), n from α
``twosided``       its nested BSDF is converted, the wrapper kept
``conductor``,     kept: perfectly specular, so Whitted ray tracing still sees them
``dielectric``,
``thindielectric``
anything else      kept, and listed as having no phong equivalent
=================  =============================================================================

F0 = ((η_int − η_ext)/(η_int + η_ext))², the Fresnel reflectance at normal incidence; plastic's
default η_int = 1.49 gives F0 ≈ 0.039. A named index of refraction (``bk7``, ``water``, …) is
looked up in Mitsuba's own table. The BSDFs of included files are converted too (the scene
is read through :mod:`mitsuba_scenes.xmlfiles`).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import xml.etree.ElementTree as ET
from pathlib import Path

import drjit as dr
import mitsuba as mi
import numpy as np

from local_shading.errors import InputError

from . import xmlfiles

__all__ = ["BSDF_TYPES", "convert_bsdf", "CONVERTED", "exponent_from_alpha", "fresnel_f0", "ior", "KEPT",
           "normal_reflectance", "phong_rule", "Phongified", "phongify", "phongify_dict", "phongify_xml",
           "RGB_WAVELENGTHS", "ROUGH_ONLY", "SMOOTH_EXPONENT"]

KEPT = ("conductor", "dielectric", "thindielectric")
CONVERTED = ("diffuse", "plastic", "roughplastic", "roughconductor")
SMOOTH_EXPONENT = 1000.0


@dataclasses.dataclass(frozen=True)
class Phongified:
    scene: object                   # the converted dict, or the converted XML text
    converted: list                 # "where: from -> phong(...)"
    kept: list                      # "where: type (why)"


def exponent_from_alpha(alpha: float) -> float:
    """Phong exponent n = 2/α² − 2 equivalent to Beckmann roughness α (≥ 1, capped at 10000)."""
    if alpha <= 0:
        return SMOOTH_EXPONENT
    return float(min(10000.0, max(1.0, 2.0 / alpha ** 2 - 2.0)))


def fresnel_f0(int_ior: float = 1.49, ext_ior: float = 1.000277) -> float:
    """F0 = ((η_int − η_ext)/(η_int + η_ext))², a dielectric's reflectance at normal incidence."""
    return ((int_ior - ext_ior) / (int_ior + ext_ior)) ** 2


@functools.lru_cache(maxsize=64)
def ior(value) -> float:
    """An index of refraction: a number, or a name from Mitsuba's table (``"bk7"`` → 1.5046).

    Examples
    --------
    >>> round(ior("bk7"), 4), ior(1.33)
    (1.5046, 1.33)
    """
    try:
        return float(value)
    except (TypeError, ValueError):
        pass
    try:
        bsdf = mi.load_dict({"type": "dielectric", "int_ior": str(value), "ext_ior": 1.0})
    except Exception:
        raise InputError(f"phongify: '{value}' is not an index of refraction Mitsuba knows") from None
    return float(np.ravel(np.asarray(mi.traverse(bsdf)["eta"]))[0])   # a Float array, or a float in scalar variants


# the wavelengths (nm) that stand for R, G, B when a spectral variant evaluates a conductor
RGB_WAVELENGTHS = (602.0, 549.0, 448.0, 549.0)


def normal_reflectance(bsdf) -> tuple[float, float, float]:
    """The reflectance (R, G, B) of a loaded smooth BSDF at normal incidence: its sample's weight at θ = 0."""
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.wi = mi.Vector3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    if mi.is_spectral:
        si.wavelengths = mi.Spectrum(*RGB_WAVELENGTHS)
    _, weight = bsdf.sample(mi.BSDFContext(), si, 0.5, mi.Point2f(0.5, 0.5))
    values = np.asarray(weight, dtype=np.float64).reshape(-1)[:3]     # (channels, 1 lane) → 3 values
    return tuple(float(min(1.0, max(0.0, v))) for v in values)


def _number(value, default, name=""):
    if value is None:
        return default
    if name.endswith("_ior") and isinstance(value, str):
        return ior(value)
    if isinstance(value, dict) and value.get("type") in ("rgb", "spectrum"):
        v = value.get("value", default)
        return sum(v) / len(v) if isinstance(v, (list, tuple)) else float(v)
    try:
        return float(value)
    except (TypeError, ValueError):
        return default


def _scaled(texture, factor):
    """A reflectance scaled by ``factor``: numbers and rgb values are scaled, textures kept."""
    if isinstance(texture, (int, float)):
        return float(texture) * factor
    if isinstance(texture, dict) and texture.get("type") == "rgb":
        value = texture["value"]
        value = [v * factor for v in value] if isinstance(value, (list, tuple)) else value * factor
        return {"type": "rgb", "value": value}
    return texture


def phong_rule(kind: str, get, metal=None) -> tuple[float, object, float]:
    """(scale of the diffuse reflectance, k_s, n) of the phong that replaces a BSDF of ``kind``.

    ``get(name, default)`` reads one scalar parameter of the original BSDF (its mean over
    channels; an index of refraction by name too), whether it came from a dict or from XML;
    ``metal()`` gives a conductor's (R, G, B) reflectance at normal incidence, the k_s of a
    roughconductor. This is the table in the module doc."""
    if kind == "diffuse":
        return 1.0, 0.0, 30.0
    if kind in ("plastic", "roughplastic"):
        ks = min(1.0, fresnel_f0(get("int_ior", 1.49), get("ext_ior", 1.000277)) * get("specular_reflectance", 1.0))
        n = SMOOTH_EXPONENT if kind == "plastic" else exponent_from_alpha(get("alpha", 0.1))
        return 1.0 - ks, ks, n
    if kind == "roughconductor":
        return 0.0, metal(), exponent_from_alpha(get("alpha", 0.1))
    raise ValueError(kind)


# a rough conductor's properties that its smooth twin (for the normal reflectance) does not take
ROUGH_ONLY = ("alpha", "alpha_u", "alpha_v", "distribution", "sample_visible", "id")


def _ks_text(ks) -> str:
    return f"{ks:.3g}" if isinstance(ks, float) else "(" + ", ".join(f"{v:.3g}" for v in ks) + ")"


def _diffuse_name(kind: str) -> str:
    return "reflectance" if kind == "diffuse" else "diffuse_reflectance"


def _record(converted: list, where: str, kind: str, ks, n: float) -> None:
    converted.append(f"{where}: {kind} -> phong(k_s={_ks_text(ks)}, n={n:g})")


def _kept(kept: list, where: str, kind: str) -> None:
    why = "perfectly specular: Whitted ray tracing follows it" if kind in KEPT else "no phong equivalent"
    kept.append(f"{where}: {kind} ({why})")


def convert_bsdf(bsdf: dict, where: str, converted: list, kept: list) -> dict:
    """The phong equivalent of one BSDF dict (or the BSDF itself when it is kept)."""
    kind = bsdf.get("type")
    if kind == "twosided":
        inner_key = next((k for k, v in bsdf.items() if isinstance(v, dict) and "type" in v), None)
        if inner_key is None:
            kept.append(f"{where}: twosided (no nested BSDF)")
            return bsdf
        return {**bsdf, inner_key: convert_bsdf(bsdf[inner_key], f"{where}/{inner_key}", converted, kept)}
    if kind not in CONVERTED:
        _kept(kept, where, kind)
        return bsdf
    def metal():
        smooth = {k: v for k, v in bsdf.items() if k not in ROUGH_ONLY and k != "type"}
        return normal_reflectance(mi.load_dict({"type": "conductor", **smooth}))

    scale, ks, n = phong_rule(kind, lambda name, default: _number(bsdf.get(name), default, name), metal)
    diffuse = _scaled(bsdf.get(_diffuse_name(kind), 0.5), scale) if scale > 0 else 0.0
    specular = ks if isinstance(ks, float) else {"type": "rgb", "value": list(ks)}
    result = {"type": "phong", "diffuse_reflectance": diffuse, "specular_reflectance": specular, "exponent": n}
    if "id" in bsdf:
        result["id"] = bsdf["id"]
    _record(converted, where, kind, ks, n)
    return result


BSDF_TYPES = CONVERTED + KEPT + ("twosided", "principled", "blendbsdf", "mask", "bumpmap", "normalmap",
                                 "roughdielectric", "hair", "measured", "null", "pplastic")


def _walk(node, where, converted, kept):
    if isinstance(node, dict):
        if node.get("type") in BSDF_TYPES:
            return convert_bsdf(node, where, converted, kept)
        return {k: _walk(v, f"{where}/{k}" if where else k, converted, kept) for k, v in node.items()}
    return node


def phongify_dict(scene: dict) -> Phongified:
    converted, kept = [], []
    return Phongified(_walk(copy.copy(scene), "", converted, kept), converted, kept)


# -- XML files ------------------------------------------------------------------------------

def _xml_value(element, name):
    for child in element:
        if child.get("name") == name:
            if child.tag in ("float", "integer"):
                return float(child.get("value"))
            if child.tag in ("rgb", "spectrum"):
                values = [float(v) for v in child.get("value").replace(",", " ").split()]
                return sum(values) / len(values)
            return child
    return None


def _convert_xml_bsdf(element, where, converted, kept):
    kind = element.get("type")
    if kind == "twosided":
        for child in element:
            if child.tag == "bsdf":
                _convert_xml_bsdf(child, f"{where}/twosided", converted, kept)
        return
    if kind not in CONVERTED:
        _kept(kept, where, kind)
        return

    def get(name, default):
        value = _xml_value(element, name)
        if name.endswith("_ior") and getattr(value, "tag", None) == "string":
            return ior(value.get("value"))
        return value if isinstance(value, float) else default

    def metal():
        smooth = ET.Element("bsdf", version="3.0.0", type="conductor")
        smooth.extend(copy.deepcopy(c) for c in element if c.get("name") not in ROUGH_ONLY)
        return normal_reflectance(mi.load_string(ET.tostring(smooth, encoding="unicode")))

    scale, ks, n = phong_rule(kind, get, metal)
    diffuse = next((c for c in element if c.get("name") == _diffuse_name(kind)), None)
    for child in list(element):
        element.remove(child)
    element.set("type", "phong")
    if diffuse is None or scale == 0:
        ET.SubElement(element, "float", name="diffuse_reflectance", value=f"{0.5 * scale:g}")
    else:
        diffuse.set("name", "diffuse_reflectance")
        if diffuse.tag in ("rgb", "float") and scale != 1:
            try:
                values = [float(v) * scale for v in diffuse.get("value").replace(",", " ").split()]
                diffuse.set("value", ", ".join(f"{v:g}" for v in values))
            except ValueError:
                pass   # a $parameter: left as it is (phong's energy check still applies at load)
        element.append(diffuse)
    if isinstance(ks, float):
        ET.SubElement(element, "float", name="specular_reflectance", value=f"{ks:g}")
    else:
        ET.SubElement(element, "rgb", name="specular_reflectance", value=", ".join(f"{v:g}" for v in ks))
    ET.SubElement(element, "float", name="exponent", value=f"{n:g}")
    _record(converted, where, kind, ks, n)


def phongify_xml(path, params: dict | None = None) -> Phongified:
    """The XML scene's materials, its included files' too, made phong; converted once per content
    of its files (the loader and the comparison's report of what was converted share one result)."""
    try:
        files = xmlfiles.read_scene(path, params)
    except xmlfiles.Unresolved as exc:
        raise InputError(str(exc)) from None
    stamps = tuple((f.path, f.path.stat().st_mtime_ns, f.path.stat().st_size) for f in files)
    return _phongify_xml(Path(path).resolve(), stamps, tuple(sorted((params or {}).items())))


@functools.lru_cache(maxsize=16)
def _phongify_xml(path: Path, stamps: tuple, params: tuple) -> Phongified:
    root = xmlfiles.inlined(path, dict(params))
    converted, kept = [], []
    nested = {child for parent in root.iter("bsdf") for child in parent if child.tag == "bsdf"}
    for index, element in enumerate(root.iter("bsdf")):
        if element in nested or element.get("type") == "phong":
            continue          # a twosided converts its own nested BSDF
        label = element.get("id") or element.get("name") or f"bsdf #{index + 1}"
        _convert_xml_bsdf(element, label, converted, kept)
    return Phongified(ET.tostring(root, encoding="unicode"), converted, kept)


def phongify(scene) -> Phongified:
    """Replace each diffuse / plastic / roughplastic / roughconductor BSDF by the closest phong.

    ``scene``: a Mitsuba scene dict, or the path of a Mitsuba 3 XML file.
    Returns a :class:`Phongified`: the converted dict (or XML text) and the lists of
    what was converted and what was kept."""
    if isinstance(scene, dict):
        return phongify_dict(scene)
    return phongify_xml(scene)
