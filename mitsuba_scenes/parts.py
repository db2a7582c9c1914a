"""Building blocks every scene uses: the camera and film, materials, lights.

Materials come in three flavours (a scene's ``material`` parameter):
``phong`` (our normalized Phong BSDF, the fair basis for local vs global),
``phong-classic`` (the lecture's formula as written) and ``mitsuba`` (the
closest Mitsuba built-in: ``diffuse``, or ``roughplastic`` for a glossy one).
"""

from __future__ import annotations

import math

import mitsuba as mi

__all__ = ["material", "MATERIALS", "point_light", "rectangle", "rgb", "sensor"]

MATERIALS = ("phong", "phong-classic", "mitsuba")


def rgb(value) -> dict:
    return {"type": "rgb", "value": list(value) if isinstance(value, (list, tuple)) else [value] * 3}


def sensor(resolution, origin, target, up=(0, 1, 0), fov=39.3, spp=16) -> dict:
    """A perspective camera with an RGB float32 film, box reconstruction filter and
    the independent sampler (so Monte Carlo error falls exactly as spp^-1/2)."""
    width, height = resolution
    return {
        "type": "perspective",
        "fov": float(fov),
        "fov_axis": "smaller",
        "to_world": mi.ScalarTransform4f().look_at(origin=list(origin), target=list(target), up=list(up)),
        "film": {"type": "hdrfilm", "width": int(width), "height": int(height),
                 "pixel_format": "rgb", "component_format": "float32", "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": int(spp)},
    }


def material(kind: str, diffuse, specular=0.0, exponent=30.0, lobe="phong") -> dict:
    """A material of the given flavour with diffuse albedo k_d and specular k_s, exponent n."""
    diffuse = diffuse if isinstance(diffuse, (list, tuple)) else [diffuse] * 3
    specular = specular if isinstance(specular, (list, tuple)) else [specular] * 3
    if kind == "mitsuba":
        if max(specular) == 0:
            return {"type": "diffuse", "reflectance": rgb(diffuse)}
        # Beckmann roughness with the same lobe width as cos^n: alpha = sqrt(2 / (n + 2))
        return {"type": "roughplastic", "diffuse_reflectance": rgb(diffuse),
                "alpha": math.sqrt(2.0 / (exponent + 2.0)), "distribution": "beckmann",
                "nonlinear": True}
    return {"type": "phong", "diffuse_reflectance": rgb(diffuse),
            "specular_reflectance": rgb(specular), "exponent": float(exponent), "lobe": lobe,
            "normalized": kind == "phong"}


def rectangle(to_world, bsdf, emitter=None) -> dict:
    shape = {"type": "rectangle", "to_world": to_world, "bsdf": bsdf}
    if emitter is not None:
        shape["emitter"] = emitter
    return shape


def point_light(position, intensity) -> dict:
    return {"type": "point", "position": list(position), "intensity": rgb(intensity)}
