"""Build presets: ``draft`` for tests, ``standard`` for ``make report``, ``final`` for slides.

A preset sets the long side of every image (the scene's own aspect ratio is kept, never
forced square; every figure of the page at this one size), the samples per pixel of the local
methods, the path-traced reference's first spp and the cap its doubling stops at (each reference
is doubled until its own noise is at most 1 % of the gap it measures:
:func:`compare.engine.reference.converge_reference`), and the Monte Carlo budgets of the figures
that sweep spp. ``standard`` and ``final`` are sized for a projector (384 and 768 px).
"""

from __future__ import annotations

import dataclasses

import mitsuba_scenes

from local_shading.errors import InputError

__all__ = ["get", "PRESETS", "Quality"]


@dataclasses.dataclass(frozen=True)
class Quality:
    name: str
    long_side: int        # pixels on the image's long side
    spp: int              # samples per pixel of the local methods
    ref_spp: int          # samples per pixel a path-traced reference starts from (two halves)
    ref_cap: int          # the most a reference's spp is doubled to, its noise still above 1 % of its gap
    ladder_spp: int       # samples per pixel of each rung of the bounce ladder
    tradeoff_spps: tuple  # spp values of the error-vs-time figure

    def resolution(self, scene: str, long_side: int | None = None) -> tuple[int, int]:
        """The scene's default resolution scaled so that its long side is ``long_side``."""
        default = next(p["default"] for p in mitsuba_scenes.describe(scene)["parameters"]
                       if p["name"] == "resolution")
        width, height = mitsuba_scenes.parse_resolution(default)
        target = long_side or self.long_side
        scale = target / max(width, height)
        return max(1, round(width * scale)), max(1, round(height * scale))


PRESETS = {
    "draft": Quality("draft", 40, 4, 32, 512, 8, (1, 4, 16)),
    "standard": Quality("standard", 384, 8, 128, 512, 16, (1, 4, 16, 64)),
    "final": Quality("final", 768, 16, 256, 8192, 32, (1, 4, 16, 64, 256)),
}


def get(name) -> Quality:
    if isinstance(name, Quality):
        return name
    if name not in PRESETS:
        raise InputError(f"unknown quality '{name}' (valid: {', '.join(PRESETS)})")
    return PRESETS[name]
