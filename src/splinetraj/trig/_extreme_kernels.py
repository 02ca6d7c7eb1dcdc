"""Compiled extremes of trigonometric blocks (numba): what
:func:`splinetraj._sampled.sampled_extremes` computes for a block without a closed form,
in one pass over every segment, joint and derivative (``TrigonometricBlock.extremes``).

The operations are those of the numpy code, in its order, on the same evaluation
(`_nb_point` and `_nb_horner1`, which give every joint the same bits): equally spaced
samples, safeguarded Newton refinement of every sign change of derivative ``r + 1``,
the candidates in the numpy code's order (samples, then the refined points by cell) so
that ties go the same way, and the sub-cells of the "suspect" cells: their sign changes
refined, Taylor bounds on the flat ones, tightened where a sub-cell is monotone up to a
small slope (a rest: ``_monotone_bounds``), then the cell's best refined point and sample. The
powers (``delta**3`` of the sub-cells, ``z_max**k`` of back segments) come from numpy,
as in the numpy code. ``tests/trig/test_extremes_kernel.py`` compares both on random
blocks (NaN and inf coefficients included).
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import inline, kernel
from ._eval_kernels import _nb_horner1, _nb_point
from ._kernels import _nb_zs

#: ``splinetraj._sampled.MONOTONE_ORDERS``, here so that the kernels' source hash holds it
#: (``tests/trig/test_extremes_kernel.py`` checks they agree).
MONOTONE_ORDERS = 6


@inline
def _np_max(a, b):  # pragma: no cover - compiled
    """``np.maximum``: NaN once either is NaN."""
    return a if (a >= b or a != a) else b


@inline
def _np_min(a, b):  # pragma: no cover - compiled
    """``np.minimum``: NaN once either is NaN."""
    return a if (a <= b or a != a) else b


@inline
def _one_joint(stack, s, par, back, i, x, r0, n_d, big_m, out, j):  # pragma: no cover
    """``out[d, 0, j]`` = derivative ``r0 + d`` (d < n_d) of segment i, joint j, at local
    time x (`_nb_point`'s operations for one joint)."""
    z, sv = _nb_zs(s[i] * x - par[0, i], back[i], par[1, i], par[2, i])
    for d in range(n_d):
        r = r0 + d
        top = big_m - 1 if r == 0 else big_m
        _nb_horner1(stack, i, r, top, big_m, z, sv, out, d, 0, j)


@inline
def _bound(stack, i, r, big_m, zpow, smax, q, j):  # pragma: no cover - compiled
    """``TrigonometricBlock.derivative_bound`` of derivative r of segment i, joint j
    (``zpow[q]``: ``z_max**k``, ``smax[q]``: ``S_max`` of the segment)."""
    even = abs(stack[i, r, 0, j]) * zpow[q, 0]
    for k in range(1, big_m + 1):
        even += abs(stack[i, r, k, j]) * zpow[q, k]
    odd = abs(stack[i, r, big_m + 1, j]) * zpow[q, 0]
    for k in range(1, big_m):
        odd += abs(stack[i, r, big_m + 1 + k, j]) * zpow[q, k]
    return (even + smax[q] * odd) * (1.0 + 1e-12)


_SIGNATURE = (
    "void(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], i8[::1], f8[::1], i8[::1], "
    "f8[::1], f8[::1], i8, f8[::1], f8[:, ::1], f8[::1], f8[:, :, :, ::1])"
)


@kernel(_SIGNATURE)
def trig_extremes(stack, s, par, back, rows, h, orders, grid, lin, n_refine, d3, zpow,
                  smax, out):  # pragma: no cover - compiled
    """``out[a, :, q, j]`` = (max value, its local time, min value, its local time,
    accuracy of the max, accuracy of the min) of derivative ``orders[a]`` on segment
    ``rows[q]`` of length ``h[q]``, joint j: :func:`splinetraj._sampled.sampled_extremes`
    (samples at ``h grid``, `n_refine` Newton steps, sub-cells at ``lin``, ``d3[q]`` the
    cube of a sub-cell's width)."""
    _extremes_impl(stack, s, par, back, rows, h, orders, grid, lin, n_refine, d3, zpow,
                   smax, out, (stack.shape[2] - 1) // 2)


@kernel(_SIGNATURE)
def trig_extremes_m4(stack, s, par, back, rows, h, orders, grid, lin, n_refine, d3, zpow,
                     smax, out):  # pragma: no cover - compiled
    """`trig_extremes` for ``M = 4`` (the Horner loops unrolled: the same operations)."""
    _extremes_impl(stack, s, par, back, rows, h, orders, grid, lin, n_refine, d3, zpow,
                   smax, out, 4)


@inline
def _left_sign(f, other):  # pragma: no cover - compiled
    """`f`, or ``-other`` where `f` is exactly 0 and `other` is not: a zero of
    derivative ``r + 1`` at a sample brackets the cells on both sides of it
    (:func:`splinetraj._sampled.bracket_ends`)."""
    if f == 0.0 and other != 0.0:
        return -other
    return f


@inline
def _refine(stack, s, par, back, i, lo_x, hi_x, fa, r, n_refine, big_m, pt,
            j):  # pragma: no cover - compiled
    """The stationary point of derivative r bracketed by ``[lo_x, hi_x]`` (segment i,
    joint j): :func:`splinetraj._sampled.refine`'s safeguarded Newton steps."""
    mid = 0.5 * (lo_x + hi_x)
    best_x = mid
    best_d = np.inf
    for _ in range(n_refine):
        _one_joint(stack, s, par, back, i, mid, r + 1, 2, big_m, pt, j)
        d1 = pt[0, 0, j]
        d2 = pt[1, 0, j]
        if abs(d1) < best_d:
            best_x = mid
            best_d = abs(d1)
        if np.signbit(d1) == np.signbit(fa):
            lo_x = mid
            fa = d1
        else:
            hi_x = mid
        inside = False
        newton = 0.0
        if d2 != 0.0:
            newton = mid - d1 / d2
            inside = math.isfinite(newton) and newton >= lo_x and newton <= hi_x
        mid = newton if inside else 0.5 * (lo_x + hi_x)
    return best_x


@inline
def _extremes_impl(stack, s, par, back, rows, h, orders, grid, lin, n_refine, d3, zpow,
                   smax, out, big_m):  # pragma: no cover - compiled
    nj = stack.shape[3]
    n_s = grid.shape[0]
    n_sub = lin.shape[0] - 1
    r_lo = orders[0]
    r_hi = orders[0]
    for a in range(orders.shape[0]):
        r_lo = min(r_lo, orders[a])
        r_hi = max(r_hi, orders[a])
    n_d = r_hi + 3 - r_lo  # derivatives r_lo .. r_hi + 2 at the samples
    derivs = np.arange(r_lo, r_hi + 3)
    vals = np.empty((n_d, n_s, nj))
    xs = np.empty(n_s)
    pt = np.empty((3, 1, nj))
    f_sub = np.empty((3, n_sub + 1))
    x_sub = np.empty(n_sub + 1)
    ptm = np.empty((MONOTONE_ORDERS, 1, nj))
    cm = np.empty(MONOTONE_ORDERS)
    mb = np.empty(MONOTONE_ORDERS)
    for q in range(rows.shape[0]):
        i = rows[q]
        hq = h[q]
        for k in range(n_s):
            xs[k] = hq * grid[k]
            _nb_point(stack, s, par, back, i, xs[k], derivs, vals, k, big_m)
        delta = hq / (n_s - 1)
        width = hq / (n_s - 1)
        d = width / n_sub
        rem_unit = d3[q]
        for a in range(orders.shape[0]):
            r = orders[a]
            o = r - r_lo
            for j in range(nj):
                m3 = _bound(stack, i, r + 3, big_m, zpow, smax, q, j)
                for k2 in range(MONOTONE_ORDERS):
                    mb[k2] = _bound(stack, i, r + k2 + 2, big_m, zpow, smax, q, j)
                # the best samples (non-finite ones never count), first one on ties
                v_hi = -np.inf
                v_lo = np.inf
                x_hi = xs[0]
                x_lo = xs[0]
                for k in range(n_s):
                    v = vals[o, k, j]
                    if math.isfinite(v):
                        if v > v_hi:
                            v_hi = v
                            x_hi = xs[k]
                        if v < v_lo:
                            v_lo = v
                            x_lo = xs[k]
                # every sign change of derivative r + 1, refined by safeguarded Newton
                for c in range(n_s - 1):
                    fa = _left_sign(vals[o + 1, c, j], vals[o + 1, c + 1, j])
                    fb = _left_sign(vals[o + 1, c + 1, j], vals[o + 1, c, j])
                    if np.signbit(fa) == np.signbit(fb):
                        continue
                    best_x = _refine(stack, s, par, back, i, xs[c], xs[c + 1], fa, r, n_refine,
                                     big_m, pt, j)
                    _one_joint(stack, s, par, back, i, best_x, r, 1, big_m, pt, j)
                    vm = pt[0, 0, j]
                    if math.isfinite(vm):
                        if vm > v_hi:
                            v_hi = vm
                            x_hi = best_x
                        if vm < v_lo:
                            v_lo = vm
                            x_lo = best_x
                # suspect cells (no sign change, slope and curvature small at both ends):
                # Taylor bounds on their sub-cells; their samples are attained values
                lim1 = m3 * (delta * delta) / 2.0
                lim2 = m3 * delta
                reach_hi = -np.inf
                reach_lo = np.inf
                # a sub-cell sample replaces the extreme where it exceeds the extreme so far
                rem = m3 * rem_unit / 6.0
                sub1 = m3 * (d * d) / 2.0
                sub2 = m3 * d
                for c in range(n_s - 1):
                    # a sign change does not clear a cell (three stationary points)
                    if not (abs(vals[o + 1, c, j]) <= lim1 and abs(vals[o + 2, c, j]) <= lim2
                            and abs(vals[o + 1, c + 1, j]) <= lim1
                            and abs(vals[o + 2, c + 1, j]) <= lim2):
                        continue
                    for k in range(n_sub + 1):
                        x_sub[k] = (c + lin[k]) * width
                        _one_joint(stack, s, par, back, i, x_sub[k], r, 3, big_m, pt, j)
                        f_sub[0, k] = pt[0, 0, j]
                        f_sub[1, k] = pt[1, 0, j]
                        f_sub[2, k] = pt[2, 0, j]
                    # Taylor bounds on the sub-cells that pass the Rolle test at their scale
                    up_max = -np.inf
                    down_min = np.inf
                    for k in range(n_sub):
                        if not (abs(f_sub[1, k]) <= sub1 and abs(f_sub[2, k]) <= sub2
                                and abs(f_sub[1, k + 1]) <= sub1
                                and abs(f_sub[2, k + 1]) <= sub2):
                            continue
                        a0 = f_sub[0, k]
                        a1 = f_sub[1, k]
                        a2 = f_sub[2, k]
                        end = a0 + a1 * d + 0.5 * a2 * d * d
                        vertex = 0.0
                        inside = False
                        if a2 != 0.0:
                            u = -a1 / a2
                            vertex = a0 - 0.5 * a1 * a1 / a2
                            inside = u > 0.0 and u < d
                        up = _np_max(_np_max(a0, end),
                                     vertex if (inside and a2 < 0.0) else -np.inf) + rem
                        down = _np_min(_np_min(a0, end),
                                       vertex if (inside and a2 > 0.0) else np.inf) - rem
                        # monotone up to a small slope (a rest): `_monotone_bounds`
                        e_best = np.inf
                        for side in range(2):
                            xe = x_sub[k] if side == 0 else x_sub[k + 1]
                            _one_joint(stack, s, par, back, i, xe, r + 1, MONOTONE_ORDERS,
                                       big_m, ptm, j)
                            for k2 in range(MONOTONE_ORDERS):
                                flip = side == 1 and k2 % 2 == 0  # (-1)**(k2 + 1)
                                cm[k2] = -ptm[k2, 0, j] if flip else ptm[k2, 0, j]
                            e_side = np.inf
                            for k2 in range(1, MONOTONE_ORDERS + 1):
                                if abs(cm[k2 - 1]) > mb[k2 - 1] * d:
                                    sg = 1.0 if cm[k2 - 1] > 0.0 else -1.0
                                    e = 0.0
                                    p = 1.0
                                    for j2 in range(1, k2):
                                        e = e + _np_max(-(sg * cm[j2 - 1]), 0.0) * p
                                        p = p * d / j2
                                    e_side = e
                                    break
                            e_best = _np_min(e_best, e_side)
                        f_l = f_sub[0, k]
                        f_r = f_sub[0, k + 1]
                        up = _np_min(up, _np_max(f_l, f_r) + e_best * d)
                        down = _np_max(down, _np_min(f_l, f_r) - e_best * d)
                        up_max = _np_max(up_max, up)
                        down_min = _np_min(down_min, down)
                    reach_hi = _np_max(reach_hi, up_max)
                    reach_lo = _np_min(reach_lo, down_min)
                    # the sign changes between sub-cell samples, refined: attained values
                    b_hi = -np.inf
                    b_lo = np.inf
                    bx_hi = 0.0
                    bx_lo = 0.0
                    for k in range(n_sub):
                        fa = _left_sign(f_sub[1, k], f_sub[1, k + 1])
                        fb = _left_sign(f_sub[1, k + 1], f_sub[1, k])
                        if np.signbit(fa) == np.signbit(fb):
                            continue
                        bx = _refine(stack, s, par, back, i, x_sub[k], x_sub[k + 1], fa, r,
                                     n_refine, big_m, pt, j)
                        _one_joint(stack, s, par, back, i, bx, r, 1, big_m, pt, j)
                        vm = pt[0, 0, j]
                        if math.isfinite(vm):
                            if vm > b_hi:
                                b_hi = vm
                                bx_hi = bx
                            if vm < b_lo:
                                b_lo = vm
                                bx_lo = bx
                    # the largest / smallest sub-cell sample (NaN once one is NaN)
                    k_hi = 0
                    k_lo = 0
                    s_hi = f_sub[0, 0]
                    s_lo = f_sub[0, 0]
                    for k in range(1, n_sub + 1):
                        v = f_sub[0, k]
                        if s_hi == s_hi and (v > s_hi or v != v):
                            s_hi = v
                            k_hi = k
                        if s_lo == s_lo and (v < s_lo or v != v):
                            s_lo = v
                            k_lo = k
                    # a sample counts where it exceeds the cell's refined points
                    if s_hi > b_hi:
                        b_hi = s_hi
                        bx_hi = x_sub[k_hi]
                    if s_lo < b_lo:
                        b_lo = s_lo
                        bx_lo = x_sub[k_lo]
                    if b_hi > v_hi:
                        v_hi = b_hi
                        x_hi = bx_hi
                    if b_lo < v_lo:
                        v_lo = b_lo
                        x_lo = bx_lo
                out[a, 0, q, j] = v_hi
                out[a, 1, q, j] = x_hi
                out[a, 2, q, j] = v_lo
                out[a, 3, q, j] = x_lo
                out[a, 4, q, j] = _np_max(reach_hi - v_hi, 0.0)
                out[a, 5, q, j] = _np_max(v_lo - reach_lo, 0.0)
