r"""Solvers of the radiosity system  B = S + ρ ⊙ (F B)  (per colour channel).

``S = B_e + ρ ⊙ H_0``: the emitted radiosity plus what the first shot of the
delta lights and the environment (irradiance H_0) leaves on each patch.

- :func:`jacobi`: ``B_k = S + ρ F B_{k−1}`` from ``B_0 = B_e``. Iterate k holds
  exactly the light paths of at most k diffuse bounces (the bounce ladder:
  ``depth:k+1`` of the path tracer).
- :func:`gauss_seidel`: the same sweep using each new value at once,
  (I − L) B_new = S + U B_old with ρF = L + U (L lower triangle with the diagonal),
  solved by sparse triangular substitution.
- :func:`shooting`: progressive refinement (Southwell): the patches with the most
  unshot power shoot it, by casting fresh rays (no stored F, memory O(N)); a batch
  of the largest shooters per launch.

Each returns a :class:`Result` with the iterations and the relative residual it
stopped at: the area-weighted L1 size of the last update over that of B for
Jacobi and Gauss-Seidel, the unshot over the total power for shooting.

References
----------
M. F. Cohen, S. E. Chen, J. R. Wallace, D. P. Greenberg, "A progressive refinement
approach to fast radiosity image generation", SIGGRAPH 1988.
M. F. Cohen, J. R. Wallace, *Radiosity and Realistic Image Synthesis*, 1993, ch. 5.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

SOLVERS = ("jacobi", "gauss-seidel", "shooting")
MAX_ITERATIONS = 10_000


@dataclasses.dataclass
class Result:
    """A solution: radiosity B (N, 3) in W/m², the iterations run and the residual reached."""
    radiosity: np.ndarray
    solver: str
    iterations: int
    residual: float
    residuals: list
    # the iterate before the last (Jacobi: light of one bounce fewer), None after no iteration; a gather
    # from it (:mod:`.vertex_gather`) adds that bounce back, so a vertex holds what the patches hold
    previous: np.ndarray | None = None


def product(F, B: np.ndarray) -> np.ndarray:
    """F B in float64; a dense float32 F is multiplied in float32 (no float64 copy of F per iteration)."""
    if isinstance(F, np.ndarray) and F.dtype == np.float32:
        return (F @ B.astype(np.float32)).astype(np.float64)
    return F @ B


def _size(values, areas) -> float:
    return float((np.abs(values) * areas[:, None]).sum())


def jacobi(F, rho, source, emission, areas, tolerance=1e-4, iterations=None) -> Result:
    """Jacobi iteration; ``iterations`` K caps it at K bounces (with ``tolerance`` 0: exactly K).

    Parameters
    ----------
    F : (N, N) scipy.sparse matrix or dense float32 ndarray
        Form factors (row i: where the light leaving i lands).
    rho, source, emission : (N, 3) ndarray
        ρ, S = B_e + ρ H_0 and B_e (the start, B_0).
    areas : (N,) ndarray
        Patch areas (the residual is area-weighted: a power).
    tolerance : float
        Stop when the last update is at most this fraction of B.
    iterations : int, optional
        At most this many iterations (default 10,000).

    Returns
    -------
    Result
    """
    limit = MAX_ITERATIONS if iterations is None else iterations
    return _iterate(lambda B: source + rho * product(F, B), emission.copy(), areas, tolerance, limit, "jacobi")


def _iterate(step, B, areas, tolerance, limit, name) -> Result:
    """B ← step(B) until the area-weighted update is at most ``tolerance`` of B, or ``limit`` times."""
    residuals, residual, previous = [], float("inf"), None
    k = 0
    while k < limit:
        new = step(B)
        k += 1
        residual = _size(new - B, areas) / max(_size(new, areas), 1e-300)
        residuals.append(residual)
        previous, B = B, new
        if residual <= tolerance:
            break
    return Result(B, name, k, residual if k else 0.0, residuals, previous)


def gauss_seidel(F, rho, source, emission, areas, tolerance=1e-4, iterations=None) -> Result:
    """Gauss-Seidel sweeps in patch order; one triangular solve per channel and sweep."""
    limit = MAX_ITERATIONS if iterations is None else iterations
    n = F.shape[0]
    F = sp.csr_matrix(F, dtype=np.float64) if isinstance(F, np.ndarray) else F
    identity = sp.identity(n, format="csr")
    parts = []
    for c in range(3):
        M = sp.diags(rho[:, c]) @ F
        lower = (identity - sp.tril(M, k=0)).tocsc()
        parts.append((spla.splu(lower, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                                options={"SymmetricMode": True}), sp.triu(M, k=1).tocsr()))

    def sweep(B):
        new = np.empty_like(B)
        for c, (lu, upper) in enumerate(parts):
            new[:, c] = lu.solve(source[:, c] + upper @ B[:, c])
        return new

    return _iterate(sweep, emission.copy(), areas, tolerance, limit, "gauss-seidel")


def shooting(tracer, rho, source, areas, rays: int, seed: int = 0, tolerance=1e-4, iterations=None,
             batch: int | None = None) -> Result:
    """Progressive shooting (Southwell) with rays cast on the fly: no F is stored.

    Each step the ``batch`` patches with the most unshot power A_i ΔB_i shoot it with
    ``rays`` rays each; a ray landing on patch j adds ρ_j (A_i ΔB_i / rays) / A_j to
    B_j and to its unshot ΔB_j. Stops when the unshot power is ``tolerance`` of the total.
    """
    n = len(areas)
    limit = MAX_ITERATIONS if iterations is None else iterations
    batch = max(min(n, 256), n // 8) if batch is None else batch
    B = source.copy()
    unshot = source.copy()
    residuals, residual = [], 0.0
    k = 0
    while k < limit:
        power = unshot.sum(axis=1) * areas
        residual = float(power.sum()) / max(_size(B, areas), 1e-300)
        if residual <= tolerance or not power.any():
            break
        m = min(batch, int(np.count_nonzero(power)))
        shooters = np.argpartition(-power, m - 1)[:m] if m < n else np.arange(n)
        shooters = np.sort(shooters[power[shooters] > 0])
        carried = unshot[shooters] * areas[shooters, None]
        unshot[shooters] = 0.0
        landed = tracer.deposit(shooters, carried, rays, seed * 1_000_003 + 7919 * (k + 1))
        received = rho * landed / areas[:, None]
        B += received
        unshot += received
        k += 1
        residuals.append(residual)
    residual = _size(unshot, areas) / max(_size(B, areas), 1e-300)
    return Result(B, "shooting", k, residual, residuals, B)
