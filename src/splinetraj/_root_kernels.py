"""Compiled exact extremes of polynomial segments up to degree 3 (numba): what
:func:`splinetraj.segments._polynomial_extremes` computes for them (its roots are in
closed form there), in one pass over every segment, joint and derivative.

The operations are those of the numpy code, in its order: the coefficients in unit local
time, the effective degree of the next derivative (coefficients below ``_DEGREE_RTOL`` of
the largest do not count), its real roots in [0, 1] (linear, or the quadratic formula in
its stable form, with the vertex for complex roots), Horner's rule at the ends and the
roots, and the first largest (smallest) candidate, NaN once one is NaN (``np.argmax``).
The powers of the lengths come from numpy, as there. ``tests/trig/test_extremes_kernel.py``
compares both on random blocks (NaN and inf coefficients included).
"""

from __future__ import annotations

import math

import numpy as np

from ._compiled import inline, kernel


@inline
def _nan_max(a, b):  # pragma: no cover - compiled
    """``np.maximum``: NaN once either is NaN."""
    return a if (a >= b or a != a) else b


@inline
def _roots(gr, m, rtol, cand):  # pragma: no cover - compiled
    """`_unit_interval_roots` of the derivative ``d/ds`` of ``sum_k gr[k] s**k`` (its
    ``m`` coefficients ``gr[k + 1] (k + 1)``, ``2 <= m <= 3``) into ``cand[2:2 + m - 1]``
    (real parts of the roots in [0, 1], NaN where none)."""
    d0 = gr[1] * 1.0
    d1 = gr[2] * 2.0
    d2 = gr[3] * 3.0 if m > 2 else 0.0
    scale = _nan_max(abs(d0), abs(d1))
    if m > 2:
        scale = _nan_max(scale, abs(d2))
    lim = rtol * scale
    eff = 0  # the effective degree: the highest significant coefficient
    if abs(d1) > lim:
        eff = 1
    if m > 2 and abs(d2) > lim:
        eff = 2
    for q in range(2, m + 1):
        cand[q] = np.nan
    if eff == 1:
        root = -d0 / d1
        cand[2] = root if (root >= 0.0 and root <= 1.0) else np.nan
    elif eff == 2:
        disc = d1 * d1 - 4.0 * d2 * d0
        sq = math.sqrt(_nan_max(disc, 0.0))
        qq = -0.5 * (d1 + (sq if d1 >= 0 else -sq))
        r1 = qq / d2
        r2 = d0 / qq if qq != 0 else r1
        if not disc >= 0:  # complex roots: the vertex's real part
            r1 = -d1 / (2.0 * d2)
            r2 = np.nan
        cand[2] = r1 if (r1 >= 0.0 and r1 <= 1.0) else np.nan
        cand[3] = r2 if (r2 >= 0.0 and r2 <= 1.0) else np.nan


@kernel(
    "void(f8[:, :, ::1], f8[::1], f8[:, ::1], f8[:, ::1], f8[:, ::1], i8[::1], f8, b1, "
    "f8[:, :, :, ::1])"
)
def cubic_extremes(c, h, hp, hr, factors, orders, rtol, times, out):  # pragma: no cover
    """``out[a, :, i, j]`` = (max, its local time, min, its local time) of derivative
    ``orders[a]`` on segment i of length ``h[i]`` (coefficients ``c[i, :, j]`` ascending
    in local time, degree <= 3), joint j; ``hp[i, k] = h_i**k``, ``hr[a, i] =
    h_i**orders[a]`` (all > 0: the caller checks) and ``factors[a]`` the derivative's
    multipliers (`derivative_factors`, zero-padded), from numpy; times 0 unless
    `times`."""
    n_seg, d1, nj = c.shape
    deg = d1 - 1
    gr = np.zeros(4)
    cand = np.empty(4)
    for a in range(orders.shape[0]):
        r = orders[a]
        for i in range(n_seg):
            for j in range(nj):
                if r > deg:
                    for f in range(4):
                        out[a, f, i, j] = 0.0
                    continue
                m = deg - r  # degree of derivative r
                for k in range(m + 1):  # derivative r in unit local time s = x / h
                    gr[k] = c[i, r + k, j] * hp[i, r + k] * factors[a, k]
                cand[0] = 0.0
                cand[1] = 1.0
                if m >= 2:
                    _roots(gr, m, rtol, cand)
                n_cand = 2 + max(m - 1, 0)
                v_hi = v_lo = 0.0
                s_hi = s_lo = 0.0
                for q in range(n_cand):
                    s = cand[q]
                    if s != s:  # no root there: not a candidate
                        continue
                    acc = gr[m]
                    for k in range(m - 1, -1, -1):
                        acc = acc * s + gr[k]
                    v = acc / hr[a, i]
                    if q == 0:
                        v_hi = v_lo = v
                        continue
                    # np.argmax / np.argmin: the first extreme, the first NaN if any
                    if v_hi == v_hi and (v > v_hi or v != v):
                        v_hi = v
                        s_hi = s
                    if v_lo == v_lo and (v < v_lo or v != v):
                        v_lo = v
                        s_lo = s
                out[a, 0, i, j] = v_hi
                out[a, 2, i, j] = v_lo
                out[a, 1, i, j] = s_hi * h[i] if times else 0.0
                out[a, 3, i, j] = s_lo * h[i] if times else 0.0
