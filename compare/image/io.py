"""Image files: EXR (lossless float32) and PNG previews (shown through :mod:`compare.image.display`).

Every image crossing a lightgap boundary is a float32, linear, HxWx3,
C-contiguous numpy array (:func:`as_image` makes and checks one). Files are
written atomically (:mod:`local_shading.atomic`): a killed process never leaves a
half-written file under the final name.

A render is one multi-channel EXR (:func:`write_render_exr`): the image as R, G, B,
each AOV channel under its own name (Mitsuba's ``diffuse.R``, ``depth``, ...), and
numbers such as spp, seed and seconds as header attributes (like pbrt's image
metadata), so one file is the whole render.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenEXR
from PIL import Image

from local_shading import atomic
from local_shading.backend import folded_output
from local_shading.errors import InputError

from . import display
from .pixels import as_image

__all__ = ["IMAGE_CHANNELS", "PNG_COMPRESS_LEVEL", "PNG_LEVELS", "png_levels", "QUOTED_CHARS", "read_exr", "read_image",
           "read_render_exr", "srgb", "write_exr", "write_png", "write_render_exr"]

IMAGE_CHANNELS = ("R", "G", "B")
PNG_LEVELS = 255              # 8-bit PNG: values 0..255
PNG_COMPRESS_LEVEL = 6        # zlib's level for PNGs (Pillow's default)
QUOTED_CHARS = 120            # how much of a library's own error message one error line quotes
# header attributes OpenEXR writes itself; everything else in a header is ours
_STANDARD_ATTRIBUTES = {"channels", "compression", "dataWindow", "displayWindow", "lineOrder",
                        "pixelAspectRatio", "screenWindowCenter", "screenWindowWidth", "type"}

def write_exr(path, image, allow_negative: bool = False) -> Path:
    """Write a linear float32 RGB image as a ZIP-compressed (lossless) OpenEXR file, atomically."""
    path = Path(path)
    img = as_image(image, str(path), allow_negative=allow_negative)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic.target(path) as tmp, OpenEXR.File(header, {"RGB": img}) as f:
        f.write(tmp)
    return path


def _open_exr(path: Path):
    """``OpenEXR.File(path)`` with every channel read, or one :class:`InputError` line.

    OpenEXR prints its own messages about a corrupt file on stdout/stderr before it
    raises; those are dropped, the error line says it instead."""
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        with folded_output(pattern=None, fds=(1, 2)):
            f = OpenEXR.File(str(path), separate_channels=True)
            header, channels = f.header(), {name: c.pixels for name, c in f.channels().items()}
    except Exception as exc:  # OpenEXR raises plain exceptions for corrupt files
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise InputError(f"{path}: not a readable OpenEXR file ({first[:QUOTED_CHARS]})") from None
    return header, channels


def read_exr(path) -> np.ndarray:
    """Read an RGB (or single-channel) OpenEXR file as a float32 HxWx3 array, bit-exact."""
    path = Path(path)
    _, channels = _open_exr(path)
    if all(c in channels for c in IMAGE_CHANNELS):
        pixels = np.stack([channels[c] for c in IMAGE_CHANNELS], axis=2)
    elif "Y" in channels:
        pixels = channels["Y"]
    else:
        raise InputError(f"{path}: no RGB or Y channels (found {', '.join(channels)})")
    return as_image(np.asarray(pixels, dtype=np.float32), str(path), allow_negative=True)


def write_render_exr(path, image, aovs: dict, attributes: dict, compression: str = "zip") -> Path:
    """Write one render as one multi-channel EXR, atomically: ``image`` (HxWx3, >= 0) as R, G, B,
    each of ``aovs`` (name -> HxW float32, any sign) as a channel of that name, and
    ``attributes`` (str -> int, float or str) in the header. ``compression``: ``zip`` or ``rle``
    (both lossless; on a noisy render RLE's file is ~3 % larger and written ~4x faster)."""
    path = Path(path)
    img = as_image(image, str(path))
    channels = {c: np.ascontiguousarray(img[:, :, i]) for i, c in enumerate(IMAGE_CHANNELS)}
    for name, values in aovs.items():
        values = np.ascontiguousarray(values, dtype=np.float32)
        if name in channels or name in ("A", "Y"):
            raise InputError(f"{path}: AOV name '{name}' collides with an image channel")
        if values.shape != img.shape[:2]:
            raise InputError(f"{path}: AOV '{name}' is {values.shape}, the image {img.shape[:2]}")
        channels[name] = values
    clash = _STANDARD_ATTRIBUTES & set(attributes)
    if clash:
        raise InputError(f"{path}: header attribute(s) {', '.join(sorted(clash))} are OpenEXR's own")
    codec = {"zip": OpenEXR.ZIP_COMPRESSION, "rle": OpenEXR.RLE_COMPRESSION}[compression]
    header = {"compression": codec, "type": OpenEXR.scanlineimage, **attributes}
    with atomic.target(path) as tmp, OpenEXR.File(header, channels) as f:
        f.write(tmp)
    return path


def read_render_exr(path) -> tuple[np.ndarray, dict, dict]:
    """Read a file of :func:`write_render_exr`: ``(image, aovs, attributes)``, bit-exact."""
    path = Path(path)
    header, channels = _open_exr(path)
    if not all(c in channels for c in IMAGE_CHANNELS):
        raise InputError(f"{path}: no R, G, B channels (found {', '.join(channels)})")
    image = np.stack([channels.pop(c) for c in IMAGE_CHANNELS], axis=2)
    image = as_image(np.asarray(image, dtype=np.float32), str(path), allow_negative=True)
    aovs = {name: np.ascontiguousarray(values, dtype=np.float32) for name, values in channels.items()}
    attributes = {k: v for k, v in header.items() if k not in _STANDARD_ATTRIBUTES}
    return image, aovs, attributes


def srgb(image: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """The fixed display of the metrics: scale by 2^exposure, clip to [0, 1], sRGB OETF
    (IEC 61966-2-1). Input linear RGB, output non-linear sRGB in [0, 1], float32.
    What PNGs show is :mod:`compare.image.display`'s (exposure and tone curve chosen by the user)."""
    return display.encode(image, display.Display(exposure, "clip"))


def png_levels(encoded) -> np.ndarray:
    """Display-encoded values in [0, 1] → the 8-bit levels :func:`write_png` writes (rounded to nearest)."""
    return (np.asarray(encoded, dtype=np.float32) * PNG_LEVELS + 0.5).astype(np.uint8)


def write_png(path, image, exposure: float | None = None, encoded: bool = False, shown=None,
              compress_level: int = PNG_COMPRESS_LEVEL) -> Path:
    """Write an 8-bit PNG: ``image`` (linear) through the display (``shown``, else
    :func:`compare.image.display.current`, with ``exposure`` stops added), or ``encoded`` values
    in [0, 1] as they are. An RGB image is written as RGB by Pillow (matplotlib's imsave
    adds an alpha channel: 2.5x the time for a larger file); ``compress_level`` 0-9 is
    zlib's (lossless at every level; 1 writes ~2x faster than 6 for a few % more bytes)."""
    path = Path(path)
    values = np.asarray(image, dtype=np.float32)
    if values.ndim < 2 or values.shape[0] == 0 or values.shape[1] == 0:
        raise InputError(f"{path}: the image is empty or not 2-D (shape {values.shape})")
    if encoded:
        values = np.clip(np.asarray(image, dtype=np.float32), 0, 1)
    else:
        d = shown or display.current()
        if exposure:
            d = display.Display(d.exposure + exposure, d.tonemap)
        values = display.encode(image, d)
    levels = png_levels(values)
    with atomic.target(path) as tmp:
        if levels.ndim == 3 and levels.shape[2] == 3:
            Image.fromarray(levels).save(tmp, format="png", compress_level=compress_level)
        else:
            import matplotlib.image     # heavy (~0.4 s to import): only for a grey or RGBA picture
            matplotlib.image.imsave(tmp, levels, format="png")
    return path


def read_image(path) -> np.ndarray:
    """Read an EXR (linear) or PNG/JPEG (sRGB-decoded to linear) as a float32 HxWx3 array."""
    path = Path(path)
    if path.suffix.lower() == ".exr":
        return read_exr(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    import colour     # heavy (colour-science, ~1 s to import): only when it is needed
    import matplotlib.image     # heavy (~0.4 s to import): only when a figure is drawn
    try:
        pixels = matplotlib.image.imread(str(path))
    except Exception as exc:
        raise InputError(f"{path}: not a readable image ({str(exc).splitlines()[0][:QUOTED_CHARS]})") from None
    if pixels.dtype == np.uint8:
        pixels = pixels / PNG_LEVELS
    if pixels.ndim == 3:
        pixels = pixels[:, :, :3]
    linear = colour.cctf_decoding(np.asarray(pixels, dtype=np.float64), function="sRGB")
    return as_image(linear, str(path))
