"""The film of bdpt: camera-side samples averaged per pixel, light-tracing splats summed where they land.

Two accumulations make one image: the camera strategies (t ≥ 2) belong to the sample's own
pixel and are averaged there with the reconstruction filter's weights, as Mitsuba's
``path`` does; the t = 1 strategies land anywhere and are summed unnormalised, each
already divided by the samples per pixel, as Mitsuba's ``ptracer`` does.

With a box filter (every lightgap scene) both sums are done by ``np.bincount``, in a
fixed order, so the same seed gives the same image bit for bit; atomic float additions
on an ``ImageBlock`` land in a thread-dependent order. Other filters use Mitsuba's
``ImageBlock`` (the filter footprint), deterministic only up to that order.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np


class Film:
    """Accumulates ``n_camera`` channels per camera sample (the last of the first four: the weight 1)
    and ``n_splat`` channels per light splat, for a film of ``width`` × ``height`` pixels."""

    def __init__(self, film, n_camera: int, n_splat: int):
        self.width, self.height = (int(v) for v in film.crop_size())
        self.box = film.rfilter().is_box_filter()
        self.offset = film.crop_offset()
        if self.box:
            pixels = self.width * self.height
            self.camera = np.zeros((n_camera, pixels))
            self.splat = np.zeros((n_splat, pixels))
        else:
            size, rfilter = film.crop_size(), film.rfilter()
            self.camera_block = mi.ImageBlock(size, self.offset, n_camera, rfilter, border=False, normalize=True)
            self.splat_block = mi.ImageBlock(size, self.offset, n_splat, rfilter, border=False, normalize=True)
            self.splat_block.set_coalesce(False)

    def put_camera(self, pixel: mi.UInt32, position: mi.Vector2f, values: list) -> None:
        """Camera-side values of each sample; ``pixel`` its pixel index, ``position`` its film position."""
        if self.box:
            self._bincount(self.camera, pixel, values, None)
        else:
            self.camera_block.put(position + mi.Vector2f(self.offset), values)

    def landing(self, uv: mi.Vector2f):
        """Where a splat at film position ``uv`` (pixels) lands, in the form :meth:`put_splat` takes: with a box
        filter its pixel's index (traced into the caller's kernel), otherwise ``uv`` itself."""
        if not self.box:
            return uv
        x = dr.clip(mi.Int32(dr.floor(uv.x)), 0, self.width - 1)
        y = dr.clip(mi.Int32(dr.floor(uv.y)), 0, self.height - 1)
        return mi.UInt32(y * self.width + x)

    def put_splat(self, where, values: list, active=None) -> None:
        """Light-tracing values landing at ``where`` (from :meth:`landing`) where ``active``; ``active=None``:
        every entry, the values being 0 where nothing lands (adding 0 changes no sum, and no mask is copied)."""
        if self.box:
            self._bincount(self.splat, where, values, active)
        else:
            self.splat_block.put(where + mi.Vector2f(self.offset), values, True if active is None else active)
            dr.eval(self.splat_block.tensor())

    def _bincount(self, target, pixel, values, active):
        dr.eval(pixel, values, active)
        index = np.array(pixel, dtype=np.int64)
        keep = None
        if active is not None:
            keep = np.broadcast_to(np.array(active, dtype=bool).reshape(-1), index.shape)
            index = index[keep]
        for channel, value in enumerate(values):
            v = np.array(value, dtype=np.float64).reshape(-1)
            if v.size == 1:                       # a literal (0 for other strategies' channels, 1 = weight)
                if v[0] == 0.0:
                    continue
                v = np.full(index.size if keep is None else keep.shape, v[0])
            target[channel] += np.bincount(index, weights=v if keep is None else v[keep], minlength=target.shape[1])

    def develop(self) -> tuple[np.ndarray, np.ndarray]:
        """(camera side divided by its weight channel 3, splats): float64 arrays H × W × channels."""
        if self.box:
            camera = self.camera.T.reshape(self.height, self.width, -1)
            splat = self.splat.T.reshape(self.height, self.width, -1)
        else:
            camera = np.array(self.camera_block.tensor(), dtype=np.float64).reshape(self.height, self.width, -1)
            splat = np.array(self.splat_block.tensor(), dtype=np.float64).reshape(self.height, self.width, -1)
        weight = camera[..., 3:4]
        with np.errstate(invalid="ignore", divide="ignore"):
            camera = np.where(weight > 0, camera / np.where(weight > 0, weight, 1.0), 0.0)
        return camera, splat
