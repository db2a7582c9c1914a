"""Writes the small meshes shipped in mitsuba_scenes/data/ (run once; the outputs are committed).

uv_sphere_12.obj: a coarse unit sphere, 12 segments around, 6 rings, smooth vertex normals —
coarse enough that flat facets and Gouraud's missed highlights show.
uv_sphere_48.obj: the same at 48 x 24, a smooth reference.
"""

import math
from pathlib import Path


def uv_sphere(segments: int, rings: int) -> str:
    lines = [f"# unit UV sphere, {segments} segments x {rings} rings, written by tools/make_meshes.py"]
    vertices = []
    for r in range(rings + 1):
        theta = math.pi * r / rings
        for s in range(segments + 1):
            phi = 2 * math.pi * s / segments
            vertices.append((math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)))
    lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in vertices]
    lines += [f"vn {x:.7f} {y:.7f} {z:.7f}" for x, y, z in vertices]
    row = segments + 1
    for r in range(rings):
        for s in range(segments):
            a, b = r * row + s + 1, r * row + s + 2
            c, d = a + row, b + row
            # counter-clockwise seen from outside, so face normals point outwards
            if r != 0:
                lines.append(f"f {a}//{a} {b}//{b} {d}//{d}")
            if r != rings - 1:
                lines.append(f"f {a}//{a} {d}//{d} {c}//{c}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    data = Path(__file__).resolve().parents[1] / "mitsuba_scenes" / "data"
    data.mkdir(exist_ok=True)
    (data / "uv_sphere_12.obj").write_text(uv_sphere(12, 6))
    (data / "uv_sphere_48.obj").write_text(uv_sphere(48, 24))
