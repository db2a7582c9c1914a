r"""Form factors by Monte Carlo ray casting through Mitsuba's own ``ray_intersect``.

The form factor :math:`F_{ij}` is the fraction of the light leaving patch i
(Lambertian: cosine-distributed) that arrives at patch j unoccluded,

.. math:: F_{ij} = \frac{1}{A_i} \int_{A_i} \int_{A_j} \frac{\cos θ_i \cos θ_j}{π r^2} V \, dA_j \, dA_i .

Shooting ``rays`` rays from uniform points of patch i in cosine-weighted
directions and counting where they land estimates it without bias:
:math:`\hat F_{ij} = n_{ij} / n`, visibility included (Cohen & Wallace 1993,
§4.9; Sillion & Puech 1994, §3.4). All patches are traced at once, in one
vectorised drjit launch per few million rays, against one Mitsuba mesh of all
patch triangles (so a hit's ``prim_index`` is the triangle, its side the
patch); the counts are kept as one CSR entry per ray (scipy.sparse sums duplicates in every
product, so no sort is needed). A ray that hits a one-sided
patch from behind is absorbed; one that escapes the scene picks up the
environment's radiance, if there is one.

References
----------
M. F. Cohen, J. R. Wallace, *Radiosity and Realistic Image Synthesis*, 1993.
F. Sillion, C. Puech, *Radiosity and Global Illumination*, 1994.
"""

from __future__ import annotations

import math
import os

import drjit as dr
import mitsuba as mi
import numpy as np
import scipy.sparse as sp

from local_shading.errors import InputError

from . import patches as patches_mod

MAX_LANES = 1 << 22            # rays per drjit launch: bounds the memory of one launch
ESCAPED, ABSORBED = -2, -1     # a ray's target when it leaves the scene, or hits a patch's dark back
BYTES_PER_ENTRY = 12           # a stored F entry (one per ray): float64 value + int32 column


def available_memory() -> int:
    """Bytes this process may plan to use: half of what the machine has available now."""
    try:
        with open("/proc/meminfo") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024 // 2
    except OSError:
        pass
    return (os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")) // 2


def memory_needed(patch_count: int, rays: int, stored: bool = True) -> int:
    """Bytes a radiosity solve of ``patch_count`` patches needs (F stores one entry per ray)."""
    lanes = min(patch_count * rays, MAX_LANES)
    total = patch_count * patches_mod.BYTES_PER_PATCH + lanes * 64
    if stored:
        total += patch_count * rays * BYTES_PER_ENTRY + 8 * patch_count
    return total


def check_memory(patch_count: int, rays: int, stored: bool = True, limit: int | None = None) -> None:
    """Refuse (InputError) a solve whose memory would not fit, before anything is allocated."""
    need = memory_needed(patch_count, rays, stored)
    limit = available_memory() if limit is None else limit
    if need > limit:
        what = "its form factors" if stored else "its patches"
        hint = "fewer patches or rays, or solver=shooting" if stored else "fewer patches"
        raise InputError(f"radiosity: {patch_count:,} patches × {rays} rays needs {need / 2**30:.3g} GiB for "
                         f"{what}, more than the {limit / 2**30:.3g} GiB available; use {hint}")


class Tracer:
    """Casts cosine-distributed rays from patches into one Mitsuba scene made of all patch triangles.

    Parameters
    ----------
    patches : Patches
    environment : mi.Emitter, optional
        The scene's environment emitter: escaping rays gather its radiance.
    """

    def __init__(self, patches, environment=None):
        self.patches = patches
        self.mesh = patches_mod.mesh(patches)
        self.scene = mi.load_dict({"type": "scene", "patches": self.mesh})
        self.environment = environment
        corners = patches.vertices[patches.triangles[patches.triangle]].astype(np.float64)
        normal = patches.patch_normals
        self._p0 = mi.Point3f(*corners[:, 0].T.astype(np.float32))
        self._e1 = mi.Vector3f(*(corners[:, 1] - corners[:, 0]).T.astype(np.float32))
        self._e2 = mi.Vector3f(*(corners[:, 2] - corners[:, 0]).T.astype(np.float32))
        self._n = mi.Vector3f(*normal.T.astype(np.float32))
        self._tri_n = mi.Vector3f(*patches.normals.T.astype(np.float32))
        self._front = mi.Int32(patches.side_patch[:, 0])
        self._back = mi.Int32(patches.side_patch[:, 1])

    def rays(self, ids, rays: int, seed: int, offset: int):
        """The rays of one launch: ``rays`` per patch of ``ids`` (a mi.UInt32), and each ray's index in ``ids``."""
        lanes = len(ids) * rays
        lane = dr.arange(mi.UInt32, lanes)
        local = lane // dr.opaque(mi.UInt32, rays)
        patch = dr.gather(mi.UInt32, ids, local)
        rng = mi.PCG32(lanes, dr.opaque(mi.UInt64, (seed * 0x9E3779B97F4A7C15 + 1) % 2**64),
                       mi.UInt64(lane) + dr.opaque(mi.UInt64, offset))
        u1, u2, u3, u4 = (rng.next_float32() for _ in range(4))
        root = dr.sqrt(u1)                          # uniform point on the triangle
        b1, b2 = 1.0 - root, u2 * root
        p = (dr.gather(mi.Point3f, self._p0, patch) + b1 * dr.gather(mi.Vector3f, self._e1, patch)
             + b2 * dr.gather(mi.Vector3f, self._e2, patch))
        n = dr.gather(mi.Vector3f, self._n, patch)
        d = mi.Frame3f(n).to_world(mi.warp.square_to_cosine_hemisphere(mi.Point2f(u3, u4)))
        si = dr.zeros(mi.SurfaceInteraction3f, lanes)
        si.p, si.n = p, mi.Normal3f(n)
        return si.spawn_ray(d), local

    def land(self, ray):
        """Where each ray lands: the patch id (front or back side of the triangle hit), ESCAPED or
        ABSORBED, and the hit mask."""
        pi = self.scene.ray_intersect_preliminary(ray, coherent=False)
        hit = pi.is_valid()
        tri = dr.select(hit, pi.prim_index, 0)
        facing = dr.dot(ray.d, dr.gather(mi.Vector3f, self._tri_n, tri, hit)) < 0
        target = dr.select(facing, dr.gather(mi.Int32, self._front, tri, hit),
                           dr.gather(mi.Int32, self._back, tri, hit))
        return dr.select(hit, target, ESCAPED), hit

    def deposit(self, ids: np.ndarray, power: np.ndarray, rays: int, seed: int) -> np.ndarray:
        """Shoot ``power`` (len(ids), 3) from the patches ``ids`` with ``rays`` rays each; returns the
        power (N, 3) that lands on each patch. Summed by a sparse product in a fixed order, so the same
        seed gives the same sums (atomic float adds in drjit would not, and measured 2.4x slower here)."""
        targets, _ = self.shoot(ids, rays, seed)
        hit = targets >= 0
        np.maximum(targets, 0, out=targets)
        lands = sp.csr_matrix((hit.astype(np.float64), targets, np.arange(0, len(targets) + 1, rays)),
                              shape=(len(ids), self.patches.count), copy=False)
        return np.asarray(lands.T @ (np.asarray(power, dtype=np.float64) / rays))

    def shoot(self, ids: np.ndarray, rays: int, seed: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Targets of ``rays`` rays from each patch of ``ids``: (len(ids)*rays,) int32 patch ids
        (ESCAPED, ABSORBED for none), and the environment irradiance H (len(ids), 3) if there is one."""
        ids = np.asarray(ids, dtype=np.uint32)
        per_launch = max(1, MAX_LANES // rays)
        targets, env = [], []
        for start in range(0, len(ids), per_launch):
            chunk = ids[start:start + per_launch]
            ray, _ = self.rays(mi.UInt32(chunk), rays, seed, int(start) * rays)
            target, hit = self.land(ray)
            if self.environment is not None:
                miss = ~hit
                si = dr.zeros(mi.SurfaceInteraction3f, len(chunk) * rays)
                si.wi = -ray.d
                radiance = dr.select(miss, self.environment.eval(si, miss), 0.0)
                # cosine-weighted directions: H = π · mean of the radiance that comes in
                values = np.array(radiance, dtype=np.float64).reshape(3, -1).T
                values = np.broadcast_to(values, (len(chunk) * rays, 3)) if len(values) == 1 else values
                env.append(math.pi * values.reshape(len(chunk), rays, 3).mean(axis=1))
            targets.append(np.array(target, dtype=np.int32))
        return np.concatenate(targets), (np.concatenate(env) if env else None)


def estimate(tracer: Tracer, rays: int, seed: int = 0):
    """F̂ (N×N scipy.sparse CSR, row i = where patch i's light lands) and the environment irradiance H_env.

    Parameters
    ----------
    tracer : Tracer
    rays : int
        Rays per patch (≥ 1); the standard error of an entry is sqrt(F(1−F)/rays).
    seed : int
        Same seed, same F̂, bit for bit.

    Returns
    -------
    F : scipy.sparse.csr_matrix, (N, N) float64, one entry per ray (duplicates not summed)
    H_env : (N, 3) ndarray or None

    Examples
    --------
    >>> import mitsuba as mi, numpy as np
    >>> from global_shading.radiosity import patches
    >>> box = mi.load_dict({"type": "scene",      # seen from inside: every ray lands on a patch
    ...                     "box": {"type": "cube", "flip_normals": True, "bsdf": {"type": "diffuse"}}})
    >>> F, _ = estimate(Tracer(patches.build(box, patch_size=0.5)), rays=64)
    >>> F.shape, bool(np.allclose(F.sum(axis=1), 1))   # each row sums to 1 in a closed box
    ((432, 432), True)
    """
    if rays < 1:
        raise InputError(f"radiosity: rays must be >= 1, got {rays}")
    n = tracer.patches.count
    per_launch = max(1, MAX_LANES // rays)
    # one entry per ray, row i holding its rays in order: a CSR matrix without any sort.
    # Duplicates sum in every product; a ray that lands nowhere is an explicit zero.
    columns = np.empty(n * rays, dtype=np.int32)
    env = []
    for start in range(0, n, per_launch):
        ids = np.arange(start, min(n, start + per_launch))
        # the seed of a launch depends only on its first patch, so F̂ does not depend on memory limits
        targets, h_env = tracer.shoot(ids, rays, seed * 1_000_003 + start)
        columns[start * rays:(start + len(ids)) * rays] = targets
        if h_env is not None:
            env.append(h_env)
    values = (columns >= 0) * (1.0 / rays)
    np.maximum(columns, 0, out=columns)
    F = sp.csr_matrix((values, columns, np.arange(0, n * rays + 1, rays, dtype=np.int64 if n * rays >= 2**31
                                                  else np.int32)), shape=(n, n), copy=False)
    return F, (np.concatenate(env) if env else None)
