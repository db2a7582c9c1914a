r"""The multiple importance weight of one BDPT strategy (s, t): the power heuristic, β = 2.

A path x̄ of k = s + t − 1 segments can be built by the k + 1 strategies
(s', t') with s' + t' = s + t, t' ≥ 1. Its weight under (s, t) is

    w_{s,t}(x̄) = p_s^β / Σ_{s'} p_{s'}^β  =  1 / (1 + Σ_{s' ≠ s} (p_{s'} / p_s)^β),   β = ``BETA`` = 2,

and each ratio p_{s'}/p_s is a product of ratios p_rev / p_fwd of single vertices,
walked from the connection outwards along each subpath (Veach 1997, eq. 10.9;
pbrt-v3 ``MISWeight``). A delta vertex makes the strategies that would connect at it
impossible: its own ratio term and its neighbour's are skipped, and its zero pdfs
are remapped to 1 (pbrt's ``remap0``) so that they cancel in the product.

The four densities the connection itself changes (pbrt's ``pt->pdfRev``,
``ptMinus->pdfRev``, ``qs->pdfRev``, ``qsMinus->pdfRev``) are passed in, already in
the area measure; the connecting vertices count as non-delta.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

BETA = 2    # β, the power heuristic's exponent (Veach 1997, §9.2.4: 2 is his recommended choice)


def remap0(pdf):
    """pbrt's remap0: a zero (delta) density counts as 1 in the ratios."""
    return dr.select(pdf != 0, pdf, 1.0)


def power_weight(camera, light, s: int, t: int, pt_rev, ptm_rev, qs_rev, qsm_rev,
                 qs_fwd=None, qs_delta_light=None) -> mi.Float:
    """w_{s,t} for camera vertices ``camera[:t]`` and light vertices ``light[:s]``.

    Parameters
    ----------
    camera, light : list of Vertex
        The subpaths (``light[0]`` is replaced, for s = 1, by ``qs_fwd`` and
        ``qs_delta_light`` when the light vertex was sampled afresh by next-event estimation).
    s, t : int
        The strategy: number of light and camera vertices.
    pt_rev, ptm_rev, qs_rev, qsm_rev : mi.Float
        Area densities of z_{t−1}, z_{t−2}, y_{s−1}, y_{s−2} generated from the other side of
        the connection (ignored where the vertex does not exist or is the camera z₀).

    Returns
    -------
    mi.Float
        The weight in [0, 1]; 0 where the densities overflow.
    """
    fwd_z = [v.pdf_fwd for v in camera[:t]]
    rev_z = [v.pdf_rev for v in camera[:t]]
    delta_z = [v.delta for v in camera[:t]]
    fwd_y = [v.pdf_fwd for v in light[:s]]
    rev_y = [v.pdf_rev for v in light[:s]]
    delta_y = [v.delta for v in light[:s]]
    delta_light = light[0].delta_light if s > 0 else None
    if s == 1 and qs_fwd is not None:
        fwd_y[0], delta_light = qs_fwd, qs_delta_light
    # the connection: new reverse densities, and its two vertices are not delta
    rev_z[t - 1] = pt_rev
    delta_z[t - 1] = mi.Bool(False)
    if t >= 2:
        rev_z[t - 2] = ptm_rev
    if s >= 1:
        rev_y[s - 1] = qs_rev
        delta_y[s - 1] = mi.Bool(False)
    if s >= 2:
        rev_y[s - 2] = qsm_rev

    total = mi.Float(0.0)       # Σ_{s' ≠ s} (p_{s'} / p_s)^β
    ratio = mi.Float(1.0)
    for i in range(t - 1, 0, -1):         # moving z_i to the light subpath: strategy (s + t − i, i)
        r = remap0(rev_z[i]) / remap0(fwd_z[i])
        ratio = ratio * r ** BETA
        total += dr.select(~delta_z[i] & ~delta_z[i - 1], ratio, 0.0)
    ratio = mi.Float(1.0)
    for i in range(s - 1, -1, -1):        # moving y_i to the camera subpath: strategy (i, s + t − i)
        r = remap0(rev_y[i]) / remap0(fwd_y[i])
        ratio = ratio * r ** BETA
        before = delta_y[i - 1] if i > 0 else delta_light
        total += dr.select(~delta_y[i] & ~before, ratio, 0.0)
    weight = dr.rcp(1.0 + total)
    return dr.select(dr.isfinite(weight), weight, 0.0)
