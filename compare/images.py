"""Image files: EXR (lossless float32) and PNG previews (shown through :mod:`compare.display`).

Every image crossing a lightgap boundary is a float32, linear, HxWx3,
C-contiguous numpy array (:func:`as_image` makes and checks one). Files are
written atomically (:mod:`compare.atomic`): a killed process never leaves a
half-written file under the final name.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from local_shading.errors import InputError

from . import atomic

def as_image(array, name: str = "image", allow_negative: bool = False) -> np.ndarray:
    """Return ``array`` as a float32 HxWx3 C-contiguous linear image, or raise :class:`InputError`.

    Rejects other shapes, NaN and ±Inf (which would average silently into any
    metric) and, unless ``allow_negative``, negative values (signed maps are the
    only images that may hold them)."""
    img = np.asarray(array)
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise InputError(f"{name}: expected an HxWx3 RGB image, got shape {img.shape}")
    img = np.ascontiguousarray(img[:, :, :3], dtype=np.float32)
    bad = ~np.isfinite(img)
    if bad.any():
        raise InputError(f"{name}: {int(bad.any(axis=2).sum())} pixel(s) are NaN or infinite")
    if not allow_negative and (img < 0).any():
        raise InputError(f"{name}: {int((img < 0).any(axis=2).sum())} pixel(s) are negative "
                         f"(minimum {img.min():g}); radiance images must be >= 0")
    return img


def write_exr(path, image, allow_negative: bool = False) -> Path:
    """Write a linear float32 RGB image as a ZIP-compressed (lossless) OpenEXR file, atomically."""
    import OpenEXR
    path = Path(path)
    img = as_image(image, str(path), allow_negative=allow_negative)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic.target(path) as tmp, OpenEXR.File(header, {"RGB": img}) as f:
        f.write(tmp)
    return path


def read_exr(path) -> np.ndarray:
    """Read an RGB (or single-channel) OpenEXR file as a float32 HxWx3 array, bit-exact."""
    import OpenEXR
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        with OpenEXR.File(str(path)) as f:
            channels = f.channels()
            if "RGB" in channels:
                pixels = channels["RGB"].pixels
            elif "RGBA" in channels:
                pixels = channels["RGBA"].pixels[:, :, :3]
            elif all(c in channels for c in "RGB"):
                pixels = np.stack([channels[c].pixels for c in "RGB"], axis=2)
            elif "Y" in channels:
                pixels = channels["Y"].pixels
            else:
                raise InputError(f"{path}: no RGB or Y channels (found {', '.join(channels)})")
            pixels = np.array(pixels, dtype=np.float32)
    except InputError:
        raise
    except Exception as exc:  # OpenEXR raises plain exceptions for corrupt files
        raise InputError(f"{path}: not a readable OpenEXR file ({str(exc).splitlines()[0][:120]})") from None
    if pixels.ndim == 3 and pixels.shape[2] == 1:
        pixels = pixels[:, :, 0]
    return as_image(pixels, str(path), allow_negative=True)


def srgb(image: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """The fixed display of the metrics: scale by 2^exposure, clip to [0, 1], sRGB OETF
    (IEC 61966-2-1). Input linear RGB, output non-linear sRGB in [0, 1], float32.
    What PNGs show is :mod:`compare.display`'s (exposure and tone curve chosen by the user)."""
    from . import display
    return display.encode(image, display.Display(exposure, "clip"))


def write_png(path, image, exposure: float | None = None, encoded: bool = False, shown=None) -> Path:
    """Write an 8-bit PNG: ``image`` (linear) through the display (``shown``, else
    :func:`compare.display.current`, with ``exposure`` stops added), or ``encoded`` values
    in [0, 1] as they are."""
    import matplotlib.image
    from . import display
    path = Path(path)
    if encoded:
        values = np.clip(np.asarray(image, dtype=np.float32), 0, 1)
    else:
        d = shown or display.current()
        if exposure:
            d = display.Display(d.exposure + exposure, d.tonemap)
        values = display.encode(image, d)
    with atomic.target(path) as tmp:
        matplotlib.image.imsave(tmp, (values * 255.0 + 0.5).astype(np.uint8), format="png")
    return path


def read_image(path) -> np.ndarray:
    """Read an EXR (linear) or PNG/JPEG (sRGB-decoded to linear) as a float32 HxWx3 array."""
    path = Path(path)
    if path.suffix.lower() == ".exr":
        return read_exr(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    import colour
    import matplotlib.image
    try:
        pixels = matplotlib.image.imread(str(path))
    except Exception as exc:
        raise InputError(f"{path}: not a readable image ({str(exc).splitlines()[0][:120]})") from None
    if pixels.dtype == np.uint8:
        pixels = pixels / 255.0
    if pixels.ndim == 3:
        pixels = pixels[:, :, :3]
    linear = colour.cctf_decoding(np.asarray(pixels, dtype=np.float64), function="sRGB")
    return as_image(linear, str(path))
