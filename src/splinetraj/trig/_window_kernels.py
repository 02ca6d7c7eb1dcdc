"""Compiled core of the online window (numba; ``replace_via_point``, ``Replanner``):
two trigonometric segments of order m over a window normalised by eq (7) on its own
(``theta_1 + theta_2 = 2 pi / m``), or one segment for the final knot, built, solved and
tabulated in one call (`WINDOW_BY_ORDER`); and the rigorous search for the window's
extremes against limits (`window_limits`).
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import inline, kernel
from .._kernels import _jacobi_spd_solve, _poly_state_impl
from ._eval_kernels import _nb_point
from ._kernels import (
    _derivative_sets_impl,
    _nb_dparams,
    _nb_factor,
    _nb_form,
    _nb_inverse_column,
    _nb_workspace,
)


@inline
def _series_at(series, theta, m, ne, out, w):  # pragma: no cover - compiled
    """``out[e]`` = the Chebyshev series ``series[k ne + e]`` (`N_CHEBYSHEV` terms k,
    `ne` entries e; `series` flat) in ``x = 2 (theta / theta_w)**2 - 1`` (``theta_w =
    2 pi / m``), all entries at once by Clenshaw's recurrence, entry by entry in the
    innermost loop over contiguous rows: `out` holds the sums ``b_{k+1}`` until the
    last step, `w` (scratch) the sums ``b_{k+2}``. The loop bounds are the constants
    `ne` and `N_CHEBYSHEV`, not the views' shapes (which the compiler reloads after
    every store, and then does not vectorise the loop: twice the time)."""
    tw = 2.0 * math.pi / m
    r = theta / tw
    x = 2.0 * r * r - 1.0
    x2 = 2.0 * x
    top = N_CHEBYSHEV - 1
    for e in range(ne):
        out[e] = 0.0
        w[e] = 0.0
    for k in range(top, 0, -1):
        for e in range(ne):
            u = out[e]
            out[e] = series[k * ne + e] + x2 * u - w[e]
            w[e] = u
    for e in range(ne):
        out[e] = series[e] + x * out[e] - w[e]


@kernel("void(i8, f8, f8[:, :, ::1])")
def hermite_inverses(m, theta, out):  # pragma: no cover - compiled
    """``out`` (2, m, m): the inverses of the even and odd Hermite matrices of a
    segment of length `theta` (`_nb_factor`), as `_coefficients_impl` applies them."""
    ws = _nb_workspace(m)
    me, mo, piv_e, piv_o, xe, xo = ws
    _nb_factor(m, theta, ws)
    for col in range(m):
        _nb_inverse_column(m, col, me, mo, piv_e, piv_o, xe, xo)
        for r in range(m):
            out[0, r, col] = xe[r]
            out[1, r, col] = xo[r]


@inline
def _pair_solve(m, vals, u1, u2, kd, a, b, p1, p2, sc):  # pragma: no cover - compiled
    """Derivatives 1..m-1 at the junction of two trigonometric segments, minimising
    the sum of their squared jerks ``u**-5 x^T G x`` (scaled data ``x_r = u**r y^(r)``,
    ``u = h/2``); written into ``kd[1, 1:]``.

    ``vals[0, :(m-1) 2m]``, ``vals[1, :(m-1) 2m]``: rows 1..m-1 (start derivatives) of
    the two Gram matrices (m-1, 2m), flat. Segment 1's free data are its end
    derivatives, whose rows follow by the reflection ``u -> -u`` that swaps the ends:
    ``G[m+a, c] = (-1)**(a + r_c) G[a, refl(c)]``. In real-time data the normal
    equations have entries ``G[a, b] u**(r_a + r_b - 5)``; Jacobi-scaled SPD
    elimination (no pivoting needed). Scratch, flat: `a` (m-1, m-1), `b` (m-1, nj),
    `p1`, `p2` (2m-1: ``u**e`` for e = -5 .. 2m-6 at index e + 5), `sc`. (Views of the
    workspace are made by reshaping only where an index would otherwise need the
    number of joints: each reshape is a call, and `nj`-strided flat indices defeat
    the compiler's vectorisation.)"""
    nu = m - 1
    nj = kd.shape[2]
    for e in range(nu * nj):
        b[e] = 0.0
    i1 = 1.0 / u1
    i2 = 1.0 / u2
    p1[0] = i1 * i1 * i1 * i1 * i1
    p2[0] = i2 * i2 * i2 * i2 * i2
    for e in range(1, 2 * m - 1):
        p1[e] = p1[e - 1] * u1
        p2[e] = p2[e - 1] * u2
    for i in range(nu):
        ri = i + 1
        si = 1.0 if ri % 2 == 0 else -1.0
        for k in range(nu):
            rk = k + 1
            sk = 1.0 if rk % 2 == 0 else -1.0
            a[i * nu + k] = (si * sk * vals[0, i * 2 * m + rk] * p1[ri + rk]
                             + vals[1, i * 2 * m + rk] * p2[ri + rk])
        # segment 1 fixed data: start derivatives 0..m-1, then the knot position
        for k in range(m + 1):
            rk = k if k < m else 0
            sk = 1.0 if rk % 2 == 0 else -1.0
            w = si * sk * vals[0, i * 2 * m + (m + k if k < m else 0)] * p1[ri + rk]
            for j in range(nj):
                b[i * nj + j] -= w * (kd[0, k, j] if k < m else kd[1, 0, j])
        # segment 2 fixed data: the knot position, then end derivatives 0..m-1
        for k in range(m + 1):
            rk = 0 if k == 0 else k - 1
            w = vals[1, i * 2 * m + (0 if k == 0 else m + k - 1)] * p2[ri + rk]
            for j in range(nj):
                b[i * nj + j] -= w * (kd[1, 0, j] if k == 0 else kd[2, k - 1, j])
    _jacobi_spd_solve(a, b, sc, nu, nj)
    for r in range(nu):
        for j in range(nj):
            kd[1, 1 + r, j] = b[r * nj + j]


#: Chebyshev terms of the window's series (online.trig_window builds them).
N_CHEBYSHEV = 16


@inline
def window_layout(m, nj, n, r_max):  # pragma: no cover - compiled
    """Offsets in the window kernel's output of theta (n), scale (n), breakpoints
    (n+1), coefficients (n, 2m, nj), evaluation constants (7, n), derivative stack
    (n, r_max+1, 2m+1, nj; none if ``r_max < 0``) and the new knot's derivatives
    (m, nj); and its size."""
    o_s = n
    o_b = 2 * n
    o_c = 3 * n + 1
    o_p = o_c + n * 2 * m * nj
    o_st = o_p + 7 * n
    o_kd = o_st + n * (r_max + 1) * (2 * m + 1) * nj if r_max >= 0 else o_st
    return o_s, o_b, o_c, o_p, o_st, o_kd, o_kd + m * nj


@inline
def _workspace_layout(m, nj):  # pragma: no cover - compiled
    """Offsets in the window's workspace: the series (N_CHEBYSHEV, ne) with ``ne =
    (m-1) 2m + 2 m**2`` (rows 1..m-1 of the jerk Gram matrix, the inverse even and
    odd Hermite matrices), then scratch: Hermite data (3, m, nj), the series' values
    and Clenshaw sums (4, ne), the pair solve's (m-1)(m-1+nj+1) + 2(2m-1), the end
    data (2, m, nj), the derivative recursion (2, 2m+1, nj); and the size."""
    ne = (m - 1) * 2 * m + 2 * m * m
    o_kd = N_CHEBYSHEV * ne
    o_val = o_kd + 3 * m * nj
    o_pair = o_val + 4 * ne
    o_end = o_pair + (m - 1) * (m - 1 + nj + 1) + 2 * (2 * m - 1)
    o_v = o_end + 2 * m * nj
    return o_kd, o_val, o_pair, o_end, o_v, o_v + 2 * (2 * m + 1) * nj


@inline
def window_workspace_size(m, nj):  # pragma: no cover - compiled
    """Size of the window kernel's workspace (`_workspace_layout`)."""
    return _workspace_layout(m, nj)[-1]


@inline
def _window_impl(m, ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px):  # pragma: no cover
    """The whole window in one call; returns 0, or 1 (data not finite) or 2 (times
    not increasing): then `out` is undefined. Allocates nothing.

    ``ws``: the workspace (`_workspace_layout`), whose head holds the Chebyshev series
    (in theta**2, theta < 2 pi / m) of the jerk Gram rows and of the Hermite
    inverses. ``data`` (3m, nj): rows ``[L_0..L_{m-1}, -, R_0..R_{m-1}, d_1..d_{m-1}]``
    (window start's derivatives, unused, the window end's derivatives, the knot's
    derivatives); `q` (nj,): the new knot's position. If ``px >= 0`` the window
    start's derivatives are first evaluated into ``data[:m]`` from polynomial segment
    `prow` of the coefficients `pc` at local time `px` (a window starting inside an
    old polynomial segment: the old trajectory's state, in the same call). Mode 0:
    the knot's derivatives minimise the squared jerk (`_pair_solve`); mode 1: given
    (``d``); mode 2: the final knot, one segment ending at ``q`` with derivatives
    ``d``. Times: window start, new knot (unused in mode 2), window end. Fills `out`
    (`window_layout`): the segments' (E, O) coefficients (the Hermite inverses
    applied to the scaled end data, as
    `_coefficients_impl` does), their evaluation constants (those of `_nb_setup`: the
    window's segments are shorter than pi, all "front"), the derivative stack of
    `_nb_derivative_sets` up to `r_max` (none if ``r_max < 0``: the block then builds
    it on first use), and the knot's derivatives 0..m-1.
    """
    nj = data.shape[1]
    n = 1 if mode == 2 else 2
    if px >= 0.0:
        _poly_state_impl(pc, prow, px, data[0:m])
    if _not_finite(m, data, q, mode):
        return 1
    if not (t0 < t1 and t1 < t2) and not (mode == 2 and t0 < t2):
        return 2
    o_kd, o_val, o_pair, o_end, o_v, _ = _workspace_layout(m, nj)
    nu = m - 1
    size = 2 * m
    ng = nu * size
    ne = ng + 2 * m * m
    kd = ws[o_kd:o_val].reshape((3, m, nj))
    vals = ws[o_val:o_pair].reshape((4, ne))  # the series' values, then Clenshaw sums
    o = o_pair
    pa = ws[o : o + nu * nu]  # (nu, nu), flat
    o += nu * nu
    pb = ws[o : o + nu * nj]  # (nu, nj), flat
    o += nu * nj
    psc = ws[o : o + nu]
    o += nu
    p1 = ws[o : o + 2 * m - 1]
    p2 = ws[o + 2 * m - 1 : o + 4 * m - 2]
    dd = ws[o_end:o_v].reshape((2, m, nj))  # even and odd end data
    v = ws[o_v : o_v + 2 * (2 * m + 1) * nj].reshape((2, 2 * m + 1, nj))
    o_s, o_b, o_c, o_p, o_st, o_kdo, _ = window_layout(m, nj, n, r_max)
    theta = out[0:n]
    scale = out[o_s : o_s + n]
    breaks = out[o_b : o_b + n + 1]
    coef = out[o_c:o_p].reshape((n, size, nj))
    par = out[o_p:o_st].reshape((7, n))
    s = n * math.pi / (m * (t2 - t0))
    breaks[0] = t0
    breaks[n] = t2
    if n == 2:
        breaks[1] = t1
        theta[0] = s * (t1 - t0)
        theta[1] = s * (t2 - t1)
    else:
        theta[0] = s * (t2 - t0)
    for i in range(n):
        scale[i] = s
        _, eff, inv_c, inv_sh = _nb_form(theta[i])
        da, db, dc = _nb_dparams(eff)
        par[0, i] = 0.5 * theta[i]
        par[1, i] = inv_c
        par[2, i] = inv_sh
        par[3, i] = 2.0 * s / eff
        par[4, i] = da
        par[5, i] = db
        par[6, i] = dc
    for i in range(n):
        _series_at(ws, theta[i], m, ne, vals[i], vals[2 + i])
    for r in range(m):
        for j in range(nj):
            kd[0, r, j] = data[r, j]
    for j in range(nj):
        kd[1, 0, j] = q[j]
    if mode != 0:
        for r in range(1, m):
            for j in range(nj):
                kd[1, r, j] = data[2 * m + r, j]
    if n == 2:
        for r in range(m):
            for j in range(nj):
                kd[2, r, j] = data[m + 1 + r, j]
    if mode == 0:
        _pair_solve(m, vals, 0.5 * (t1 - t0), 0.5 * (t2 - t1), kd, pa, pb, p1, p2, psc)
    for i in range(n):
        hh = theta[i] / (2.0 * s)
        f = 0.5
        for r in range(m):
            for j in range(nj):
                dl = kd[i, r, j] * f
                dr = kd[i + 1, r, j] * f
                if r % 2:
                    dd[0, r, j] = dr - dl
                    dd[1, r, j] = dr + dl
                else:
                    dd[0, r, j] = dr + dl
                    dd[1, r, j] = dr - dl
            f *= hh
        for r in range(m):  # sums from 0.0 in the order of k
            for j in range(nj):
                acc_e = 0.0
                acc_o = 0.0
                for k in range(m):
                    acc_e += vals[i, ng + r * m + k] * dd[0, k, j]
                    acc_o += vals[i, ng + m * m + r * m + k] * dd[1, k, j]
                coef[i, r, j] = acc_e
                coef[i, m + r, j] = acc_o
    if r_max >= 0:
        stack = out[o_st:o_kdo].reshape((n, r_max + 1, size + 1, nj))
        _derivative_sets_impl(coef, par, r_max, stack, v, m)
    kdo = out[o_kdo : o_kdo + m * nj]
    knot = ws[o_kd + m * nj : o_kd + 2 * m * nj]
    for e in range(m * nj):
        kdo[e] = knot[e]
    return 0


@inline
def _not_finite(m, data, q, mode):  # pragma: no cover - compiled
    """Whether a datum the window uses is NaN or infinite (rows of `data` as
    `_window_impl` reads them in `mode`, and `q`)."""
    for j in range(q.shape[0]):
        if not (q[j] - q[j] == 0.0):
            return True
    for i in range(data.shape[0]):
        if i == m or (mode == 0 and i > 2 * m) or (mode == 2 and m < i <= 2 * m):
            continue
        for j in range(data.shape[1]):
            if not (data[i, j] - data[i, j] == 0.0):
                return True
    return False


@kernel("i8(f8[::1], f8[:, ::1], f8[::1], f8[::1], i8, f8, f8, f8, i8, f8[:, :, ::1], i8, f8)")
def _nb_window_m4(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px):  # pragma: no cover
    return _window_impl(4, ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px)


@kernel("i8(f8[::1], f8[:, ::1], f8[::1], f8[::1], i8, f8, f8, f8, i8, f8[:, :, ::1], i8, f8)")
def _nb_window_m3(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px):  # pragma: no cover
    return _window_impl(3, ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px)


#: The online window with the order a compile-time constant (its loops unroll).
WINDOW_BY_ORDER = {3: _nb_window_m3, 4: _nb_window_m4}


# ----------------------------------------------------------------------------
# Limits of the online window (Replanner(limits=...)): a rigorous bound search.
# ----------------------------------------------------------------------------
#: Points per segment the bound search may place before it gives up (conservatively).
_BOUND_POINTS = 160


@inline
def _quad_max(f, g, c, w):  # pragma: no cover - compiled
    """Maximum of ``f + g t + c t**2`` over ``0 <= t <= w``."""
    end = f + (g + c * w) * w
    best = f if f > end else end
    if c < 0.0:
        t = -0.5 * g / c
        if 0.0 < t < w:
            v = f - 0.25 * g * g / c
            if v > best:
                best = v
    return best


@kernel(
    "i8(f8[:, :, :, ::1], f8[::1], f8[:, ::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1],"
    " b1[::1], f8[::1])"
)
def window_limits(stack, s, par, breaks, lim, wide, active, rep):  # pragma: no cover
    """0 if every limited derivative of the window's segments stays within its
    limits, else 1 with ``rep`` = (kind, derivative, joint, segment, time, value,
    limit): kind 1 a value beyond a limit, 2 a bound that could not be brought
    within it down to the resolution (the value is then the bound).

    ``lim`` (4, 2, nj): lower and upper limit of derivatives 0..3 (+-inf: none), `wide`
    the same widened by the rounding allowed (what values are compared with);
    ``active`` (4,): which are limited. The segments are "front" ones (theta < pi).

    Branch and bound on each segment, all joints and derivatives at once: on a
    cell ``[a, b]`` of width ``w`` Taylor's formula with remainder gives
    ``f(a + t) <= f(a) + f'(a) t + (f''(a)/2 + M w/6) t**2`` for ``0 <= t <= w``,
    with ``M`` a bound of ``|f'''|`` on the segment (the (E, O) coefficients'
    absolute sum, `TrigonometricBlock.derivative_bound`); its maximum over the cell
    (`_quad_max`), and the mirror image from ``b``, bound f above (and likewise
    below). Cells whose bounds cross a limit are halved; values at the points are
    true values, so one beyond a limit ends the search. Near an interior maximum
    the bound's excess is ``O(M w**3)``, so a few halvings settle a cell.
    """
    n = stack.shape[0]
    big_m = (stack.shape[2] - 1) // 2
    nj = stack.shape[3]
    back = np.zeros(n, dtype=np.bool_)
    r_lo = 4
    r_hi = -1
    for r in range(4):
        if active[r]:
            r_lo = min(r_lo, r)
            r_hi = max(r_hi, r)
    if r_hi < 0:
        return 0
    derivs = np.arange(r_lo, r_hi + 3)
    pts = np.empty((derivs.shape[0], _BOUND_POINTS, nj))
    xs = np.empty(_BOUND_POINTS)
    big = np.empty((4, nj))
    lo_tol = wide[:, 0, :]
    hi_tol = wide[:, 1, :]
    cells = np.empty((_BOUND_POINTS, 2), dtype=np.intp)
    for i in range(n):
        h = breaks[i + 1] - breaks[i]
        for r in range(r_lo, r_hi + 1):
            for j in range(nj):
                acc = 0.0
                for k in range(2 * big_m + 1):
                    acc += abs(stack[i, r + 3, k, j])
                big[r, j] = acc * (1.0 + 1e-12)
        npts = 0
        nc = 0
        for k in range(3):
            xs[k] = 0.5 * h * k
            _nb_point(stack, s, par, back, i, xs[k], derivs, pts, k, big_m)
            npts += 1
            if k:
                cells[nc, 0] = k - 1
                cells[nc, 1] = k
                nc += 1
        for k in range(3):
            if _beyond(pts, k, r_lo, r_hi, active, lim, hi_tol, lo_tol, i,
                       breaks[i] + xs[k], rep):
                return 1
        while nc > 0:
            nc -= 1
            pa = cells[nc, 0]
            pb = cells[nc, 1]
            w = xs[pb] - xs[pa]
            fail = False
            for r in range(r_lo, r_hi + 1):
                if not active[r]:
                    continue
                d = r - r_lo
                for j in range(nj):
                    rem = big[r, j] * w / 6.0
                    fa = pts[d, pa, j]
                    ga = pts[d + 1, pa, j]
                    qa = 0.5 * pts[d + 2, pa, j]
                    fb = pts[d, pb, j]
                    gb = -pts[d + 1, pb, j]
                    qb = 0.5 * pts[d + 2, pb, j]
                    up = min(_quad_max(fa, ga, qa + rem, w), _quad_max(fb, gb, qb + rem, w))
                    low = -min(_quad_max(-fa, -ga, rem - qa, w), _quad_max(-fb, -gb, rem - qb, w))
                    if up > hi_tol[r, j] or low < lo_tol[r, j]:
                        if npts == _BOUND_POINTS or nc + 2 > _BOUND_POINTS or w <= 1e-12 * h:
                            high = up > hi_tol[r, j]
                            rep[0] = 2.0
                            rep[1] = r
                            rep[2] = j
                            rep[3] = i
                            rep[4] = breaks[i] + 0.5 * (xs[pa] + xs[pb])
                            rep[5] = up if high else low
                            rep[6] = lim[r, 1, j] if high else lim[r, 0, j]
                            return 1
                        fail = True
                        break
                if fail:
                    break
            if not fail:
                continue
            xs[npts] = 0.5 * (xs[pa] + xs[pb])
            _nb_point(stack, s, par, back, i, xs[npts], derivs, pts, npts, big_m)
            if _beyond(pts, npts, r_lo, r_hi, active, lim, hi_tol, lo_tol, i,
                       breaks[i] + xs[npts], rep):
                return 1
            cells[nc, 0] = pa
            cells[nc, 1] = npts
            cells[nc + 1, 0] = npts
            cells[nc + 1, 1] = pb
            nc += 2
            npts += 1
    return 0


@inline
def _beyond(pts, k, r_lo, r_hi, active, lim, hi_tol, lo_tol, i, t, rep):  # pragma: no cover
    """Whether a value at point k is beyond a limit (then reported in `rep`)."""
    for r in range(r_lo, r_hi + 1):
        if not active[r]:
            continue
        for j in range(pts.shape[2]):
            v = pts[r - r_lo, k, j]
            if v > hi_tol[r, j] or v < lo_tol[r, j]:
                rep[0] = 1.0
                rep[1] = r
                rep[2] = j
                rep[3] = i
                rep[4] = t
                rep[5] = v
                rep[6] = lim[r, 1, j] if v > hi_tol[r, j] else lim[r, 0, j]
                return True
    return False
