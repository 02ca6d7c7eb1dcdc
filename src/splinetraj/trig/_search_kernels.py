"""Compiled parts of :func:`~splinetraj.min_time_spline`'s search (numba): every
segment's extremes of every limited derivative, from samples refined by Newton steps.

A segment of the search's family (:mod:`splinetraj.trig._slp`) has, in unit local time
``u``, derivative ``r`` equal to ``E_r(z) + S O_r(z)`` of its Hermite data (the unit
block's form, :mod:`splinetraj.trig.block`), with ``z = sin(w)**2 / c`` and
``S = 2 sin(w) cos(w) / sh``, ``w = (theta u - half) / 2``.
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import inline, kernel


@inline
def _nb_derivative_coefficients(stack, r, yp, m, coef):  # pragma: no cover
    """Coefficients ``coef`` (2m+1,) of derivative `r` of the Hermite data `yp` (2m,)."""
    for k in range(2 * m + 1):
        acc = 0.0
        for c in range(2 * m):
            acc += stack[r, k, c] * yp[c]
        coef[k] = acc


@inline
def _nb_form_value(coef, m, z, sv):  # pragma: no cover
    """``E(z) + S O(z)`` of :func:`_nb_derivative_coefficients`'s coefficients (Horner's rule)."""
    e = coef[m]
    o = coef[2 * m]
    for k in range(m - 1, -1, -1):
        e = e * z + coef[k]
        if k < m - 1:
            o = o * z + coef[m + 1 + k]
    return e + sv * o


@kernel(
    "void(f8[:, :, ::1], f8[::1], f8[::1], f8[::1], f8[:, :, ::1], f8[::1], i8[::1], i8, "
    "f8[::1], f8[:, :, :, ::1], f8[:, :, :, ::1])"
)
def search_extremes(stack, u_s, z_s, sv_s, y, h, orders, n_newton, par, u_out, v_out
                    ):  # pragma: no cover
    """Per order ``orders[a]``, sign ``g`` (0: largest, 1: smallest), segment and joint:
    where (``u_out[a, g, s, j]``) and the value (``v_out``, in time units: times
    ``h[s]**-r``) of the segment's extreme. From the best of the samples ``u_s`` (with
    ``z_s``, ``sv_s`` there), `n_newton` Newton steps on derivative ``r + 1`` (a step
    is taken only where derivative ``r + 2`` curves the right way; ``u`` is kept in
    [0, 1]); the result never falls below the best sample. ``par``: theta, half,
    1 / c, 1 / sh of the unit block. `y` (S, 2m, J): the segments' scaled Hermite
    data."""
    n_seg, two_m, nj = y.shape
    m = two_m // 2
    theta, half, inv_c, inv_sh = par[0], par[1], par[2], par[3]
    n_k = u_s.size
    yp = np.empty(two_m)
    c0 = np.empty(two_m + 1)
    c1 = np.empty(two_m + 1)
    c2 = np.empty(two_m + 1)
    for a in range(orders.size):
        r = orders[a]
        for s in range(n_seg):
            scale = h[s] ** -r
            for j in range(nj):
                for c in range(two_m):
                    yp[c] = y[s, c, j]
                _nb_derivative_coefficients(stack, r, yp, m, c0)
                _nb_derivative_coefficients(stack, r + 1, yp, m, c1)
                _nb_derivative_coefficients(stack, r + 2, yp, m, c2)
                k_hi = 0
                k_lo = 0
                v_hi = -np.inf
                v_lo = np.inf
                for k in range(n_k):
                    val = _nb_form_value(c0, m, z_s[k], sv_s[k])
                    if val > v_hi:
                        v_hi = val
                        k_hi = k
                    if val < v_lo:
                        v_lo = val
                        k_lo = k
                for g in range(2):
                    sign = 1.0 if g == 0 else -1.0
                    u0 = u_s[k_hi] if g == 0 else u_s[k_lo]
                    best = sign * (v_hi if g == 0 else v_lo) * scale
                    u = u0
                    for _ in range(n_newton):
                        w = 0.5 * (theta * u - half)
                        sh = math.sin(w)
                        z = sh * sh * inv_c
                        sv = (2.0 * inv_sh) * sh * math.cos(w)
                        f1 = _nb_form_value(c1, m, z, sv)
                        f2 = _nb_form_value(c2, m, z, sv)
                        if sign * f2 < 0.0:
                            u = min(max(u - f1 / f2, 0.0), 1.0)
                    w = 0.5 * (theta * u - half)
                    sh = math.sin(w)
                    z = sh * sh * inv_c
                    sv = (2.0 * inv_sh) * sh * math.cos(w)
                    val = _nb_form_value(c0, m, z, sv) * scale
                    if sign * val > best:
                        u_out[a, g, s, j] = u
                        v_out[a, g, s, j] = val
                    else:
                        u_out[a, g, s, j] = u0
                        v_out[a, g, s, j] = sign * best


@kernel(
    "i8(f8[:, :, ::1], f8[::1], i8, f8[:, :, ::1], f8[::1], i8[::1], f8[::1], f8[:, ::1], "
    "i8[::1], i8[::1], i8[:, ::1], f8[:, ::1], f8[::1], i8[::1], f8[:, ::1], b1[:, ::1], "
    "f8[::1], f8, f8, b1, i8, f8[:, ::1], i8[:, ::1], f8[:, ::1], f8[::1])"
)
def search_rows(stack, par, r, y, h, s_i, u, basis, k_b, j_i, col, sig, rho, c_of, tight,
                finite, inv_scl, trust_h, box, with_h, slack_col, work, cols, vals,
                rhs):  # pragma: no cover
    """The search's linearised rows of derivative `r` at points ``(s_i, u, j_i)``
    (segment, unit local time, joint), each normalised by its limit (``inv_scl``).
    With `k_b` (size P; else size 0), the unit basis of derivative `r` at point ``p``
    is row ``k_b[p]`` of `basis` (its values at a few fixed unit times, the samples),
    not computed from ``u[p]``.

    The linearisation in ``(dh/h, data)``, ``gd dh/h + sum coef x_data - slack <=
    (tight - v)``, with ``v`` the value, ``gd`` its derivative in ``dh/h`` (``rho``: the
    data's derivative orders) and ``coef`` its coefficients on the scaled free data
    (``col``: their columns or -1, ``sig``: their scale). Upper side (``tight[0]``,
    where ``finite[0]``) first, then the lower one (signs flipped). A row whose slack
    exceeds what the trust region can change (``trust_h`` on its interval, `box` on
    the data) is left out, and so is one no step can change. Writes rows ``0..n-1`` of
    `cols` and `vals` (width 2m+2: the own interval column if `with_h`, else -1; the 2m
    data; the slack column `slack_col`, -1: none) and `rhs`, and returns n. `work`
    (P, 2m+3): scratch."""
    n_pt = s_i.size
    two_m = y.shape[1]
    m = two_m // 2
    theta, half, inv_c, inv_sh = par[0], par[1], par[2], par[3]
    design = np.empty(two_m + 1)
    n_seg = h.size
    h_pow = np.empty((n_seg, two_m + 1))  # h**(c - r) for the data columns, h**-r last
    for s in range(n_seg):
        for c in range(two_m):
            h_pow[s, c] = h[s] ** (c_of[c] - r)
        h_pow[s, two_m] = h[s] ** -r
    tabled = k_b.size > 0
    bvec = np.empty(two_m)
    for p in range(n_pt):
        if tabled:
            for c in range(two_m):
                bvec[c] = basis[k_b[p], c]
        else:
            w = 0.5 * (theta * u[p] - half)
            sh = math.sin(w)
            z = sh * sh * inv_c
            sv = (2.0 * inv_sh) * sh * math.cos(w)
            design[0] = 1.0
            design[m + 1] = sv
            for k in range(1, m + 1):
                design[k] = design[k - 1] * z
                if k < m:
                    design[m + 1 + k] = design[m + k] * z
            for c in range(two_m):
                b = 0.0
                for k in range(two_m + 1):
                    b += design[k] * stack[r, k, c]
                bvec[c] = b
        s = s_i[p]
        j = j_i[p]
        hr = h_pow[s, two_m]
        val = 0.0
        g_own = 0.0
        reach_d = 0.0
        for c in range(two_m):
            b = bvec[c]
            yc = y[s, c, j]
            val += b * yc
            g_own += b * (rho[c] - r) * yc
            cf = b * h_pow[s, c] * sig[p, c]
            work[p, 3 + c] = cf
            reach_d += abs(cf)
        work[p, 0] = val * hr
        work[p, 1] = g_own * hr
        work[p, 2] = reach_d * box
    n = 0
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        for p in range(n_pt):
            if not finite[side, p]:
                continue
            g0 = work[p, 1]
            reach = (abs(g0) * trust_h + work[p, 2]) * inv_scl[p]
            if not reach > 1e-12:
                continue
            slack = sgn * (tight[side, p] - work[p, 0]) * inv_scl[p]
            if not slack <= reach:
                continue
            inv = sgn * inv_scl[p]
            cols[n, 0] = s_i[p] if with_h else -1
            vals[n, 0] = g0 * inv
            for c in range(two_m):
                cols[n, 1 + c] = col[p, c]
                vals[n, 1 + c] = work[p, 3 + c] * inv
            cols[n, two_m + 1] = slack_col
            vals[n, two_m + 1] = -1.0
            rhs[n] = slack
            n += 1
    return n
