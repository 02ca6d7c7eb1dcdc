"""Compiled kernels (numba) of the polynomial family and the shared locator.

Evaluation: one pass over the samples: locate the segment (O(1) for sorted times
thanks to the previous sample's segment as a hint, a binary search otherwise), then
Horner for every requested derivative. This is what makes evaluation as fast as
scipy's compiled ``PPoly`` while keeping the library pure Python. Construction: the
clamped cubic's system and Hermite coefficients, the online Hermite window
(:mod:`splinetraj.online.hermite_window`) and its small SPD solve; and the
validation gate's scans.

Kernels are compiled on first use and cached on disk (``cache=True``). Two of them
are inlined by kernels of other files, and numba's disk cache is keyed per file:
`_find` (the half-open segment rule, by ``trig._eval_kernels``) and `_nb_spd_solve`
(by ``trig._kernels``' window). After editing either, delete the ``__pycache__``
folders of ``splinetraj/trig`` (docs/architecture.md, "Compiled kernels").
"""

from __future__ import annotations

import numpy as np

from ._compiled import helper, inline, kernel

__all__ = [
    "hermite_window",
    "locate",
    "locate_one",
    "poly_eval_local",
    "poly_eval_many",
    "poly_eval_one",
    "poly_state",
    "poly_state_local",
]


@inline
def _find(breaks, n_seg, tk, i):  # pragma: no cover - compiled
    """Segment of time `tk` (half-open, last closed), starting from hint `i`."""
    if breaks[i] <= tk and (tk < breaks[i + 1] or i == n_seg - 1):
        return i
    j = i + 1
    if j < n_seg and breaks[j] <= tk and (tk < breaks[j + 1] or j == n_seg - 1):
        return j
    lo = 0
    hi = n_seg - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if breaks[mid] <= tk:
            lo = mid
        else:
            hi = mid - 1
    return lo


@kernel("i8(f8[::1], f8)")
def locate_one(breaks, tk):  # pragma: no cover - compiled
    """Segment of one time, or -1 if it is outside the domain or NaN."""
    n_seg = breaks.shape[0] - 1
    if not (tk >= breaks[0] and tk <= breaks[n_seg]):
        return -1
    return _find(breaks, n_seg, tk, 0)


@kernel("i8(f8[::1], f8[::1], i8[::1])")
def locate(breaks, t, idx):  # pragma: no cover - compiled
    """Fill `idx` with the segment of each time; return the first sample outside
    ``[breaks[0], breaks[-1]]`` (or NaN), or -1."""
    n_seg = breaks.shape[0] - 1
    t0 = breaks[0]
    tn = breaks[n_seg]
    i = 0
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        idx[k] = i
    return -1


@kernel("void(f8[:, :, :, ::1], i8[::1], i8[::1], f8[::1], f8[:, :, ::1])")
def poly_eval_local(stack, derivs, seg, x, out):  # pragma: no cover - compiled
    """Already located samples (segment `seg[k]`, local time `x[k]`): like
    `poly_eval_many`, from the block's stack of pre-differentiated coefficients."""
    for k in range(x.shape[0]):
        i = seg[k]
        xk = x[k]
        for a in range(derivs.shape[0]):
            _horner_into(stack, derivs[a], i, xk, out, a, k)


@kernel("i8(f8[::1], f8[:, :, ::1], f8[::1], f8[:, ::1])")
def poly_eval_one(breaks, cr, t, out):  # pragma: no cover - compiled
    """One derivative from pre-differentiated coefficients.

    cr (n_seg, deg_r+1, nj) ascending powers of local time (already multiplied by
    the derivative factors), out (ns, nj). Returns the first bad sample or -1.
    """
    n_seg = cr.shape[0]
    deg = cr.shape[1] - 1
    nj = cr.shape[2]
    t0 = breaks[0]
    tn = breaks[n_seg]
    i = 0
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        x = tk - breaks[i]
        for j in range(nj):
            acc = cr[i, deg, j]
            for p in range(deg - 1, -1, -1):
                acc = acc * x + cr[i, p, j]
            out[k, j] = acc
    return -1


@kernel("i8(f8[::1], f8[:, :, :, ::1], i8[::1], f8[::1], f8[:, :, ::1])")
def poly_eval_many(breaks, stack, derivs, t, out):  # pragma: no cover - compiled
    """Several derivatives in one pass: ``stack[r]`` (n_seg, deg+1, nj) holds the
    coefficients of derivative r (as in `poly_eval_one`, zero-padded above its degree
    ``max(deg - r, 0)``), `derivs` the derivatives wanted; out (nd, ns, nj)."""
    n_seg = breaks.shape[0] - 1
    t0 = breaks[0]
    tn = breaks[n_seg]
    i = 0
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        x = tk - breaks[i]
        for a in range(derivs.shape[0]):
            _horner_into(stack, derivs[a], i, x, out, a, k)
    return -1


@inline
def _horner_into(stack, r, i, x, out, a, k):  # pragma: no cover - compiled
    """``out[a, k, :]`` = derivative `r` of segment `i` at local time `x` by Horner's rule
    from the derivative's own degree (the zero padding above it is never read)."""
    full = stack.shape[2] - 1
    deg = full - r if r < full else 0
    for j in range(stack.shape[3]):
        acc = stack[r, i, deg, j]
        for p in range(deg - 1, -1, -1):
            acc = acc * x + stack[r, i, p, j]
        out[a, k, j] = acc


@kernel("f8[:, ::1](f8[::1], f8[:, :, ::1], f8, i8)")
def poly_state(breaks, c, tk, m):  # pragma: no cover - compiled
    """Derivatives 0..m at one time: (m+1, nj); a (0, nj) array if `tk` is outside
    the domain or NaN. The control-loop path (no per-call Python work)."""
    n_seg = c.shape[0]
    if not (tk >= breaks[0] and tk <= breaks[n_seg]):
        return np.empty((0, c.shape[2]))
    i = _find(breaks, n_seg, tk, 0)
    return poly_state_local(c, i, tk - breaks[i], m)


@kernel("f8[:, ::1](f8[:, :, ::1], i8, f8, i8)")
def poly_state_local(c, i, x, m):  # pragma: no cover - compiled
    """Derivatives 0..m of segment `i` at local time `x`: (m+1, nj)."""
    deg = c.shape[1] - 1
    nj = c.shape[2]
    out = np.empty((m + 1, nj))
    for r in range(m + 1):
        for j in range(nj):
            acc = 0.0
            for p in range(deg, r - 1, -1):
                f = 1.0
                for q in range(r):
                    f *= p - q
                acc = acc * x + c[i, p, j] * f
            out[r, j] = acc
    return out


@kernel("void(f8[::1], f8[:, ::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[:, :])")
def clamped_system(t, q, v0, vn, d, e, rhs):  # pragma: no cover - compiled
    """Symmetric positive definite tridiagonal system of the clamped cubic's interior
    velocities (acceleration continuity, eq 3, divided by h_i h_{i+1}; see cubic.py).

    t (n+1,), q (n+1, nj), v0/vn (nj,); fills the diagonal d (n-1,), the
    off-diagonal e (n-2,) and rhs (n-1, nj).
    """
    n = t.shape[0] - 1
    nj = q.shape[1]
    g1 = 1.0 / (t[1] - t[0])
    for i in range(1, n):
        g0 = g1  # 1/h of the interval before knot i: the previous row's g1 (same bits)
        g1 = 1.0 / (t[i + 1] - t[i])
        d[i - 1] = 2.0 * (g0 + g1)
        if i <= n - 2:
            e[i - 1] = g1
        g0s = 3.0 * g0 * g0
        g1s = 3.0 * g1 * g1
        for j in range(nj):
            rhs[i - 1, j] = g0s * (q[i, j] - q[i - 1, j]) + g1s * (q[i + 1, j] - q[i, j])
    g0 = 1.0 / (t[1] - t[0])
    g1 = 1.0 / (t[n] - t[n - 1])
    for j in range(nj):
        rhs[0, j] -= g0 * v0[j]
        rhs[n - 2, j] -= g1 * vn[j]


@kernel("void(f8[::1], f8[:, ::1], f8[:, ::1], f8[:, :, ::1])")
def cubic_hermite(t, q, v, out):  # pragma: no cover - compiled
    """Cubic Hermite coefficients (ascending powers of local time) into out (n, 4, nj)."""
    n = t.shape[0] - 1
    nj = q.shape[1]
    for i in range(n):
        g = 1.0 / (t[i + 1] - t[i])
        for j in range(nj):
            slope = (q[i + 1, j] - q[i, j]) * g
            va = v[i, j]
            vb = v[i + 1, j]
            out[i, 0, j] = q[i, j]
            out[i, 1, j] = va
            out[i, 2, j] = (3.0 * slope - 2.0 * va - vb) * g
            out[i, 3, j] = (va + vb - 2.0 * slope) * (g * g)


@kernel("i8(f8[::1])")
def first_bad_time(t):  # pragma: no cover - compiled
    """0 if `t` is finite and strictly increasing; else 1 (non-finite) or 2
    (not increasing). The validation gate then builds the message."""
    for k in range(t.shape[0]):
        if not (t[k] - t[k] == 0.0):
            return 1
    for k in range(1, t.shape[0]):
        if not (t[k] > t[k - 1]):
            return 2
    return 0


@kernel("b1(f8[::1])")
def all_finite(x):  # pragma: no cover - compiled
    """True if every entry of the flat array `x` is finite."""
    for k in range(x.shape[0]):
        if not (x[k] - x[k] == 0.0):
            return False
    return True


@helper
def _nb_spd_solve(a, b):  # pragma: no cover - compiled
    """Solve ``a x = b`` in place (x into `b`) for a small symmetric positive definite
    `a` scaled to a unit diagonal: Gaussian elimination without pivoting, which is
    stable for SPD matrices. Used on the real-time path instead of LAPACK (no BLAS
    threads, no call overhead on a 1x1..3x3 system)."""
    nu = a.shape[0]
    nj = b.shape[1]
    for c in range(nu):
        piv = a[c, c]
        for r in range(c + 1, nu):
            f = a[r, c] / piv
            if f != 0.0:
                for k in range(c, nu):
                    a[r, k] -= f * a[c, k]
                for j in range(nj):
                    b[r, j] -= f * b[c, j]
    for r in range(nu - 1, -1, -1):
        for j in range(nj):
            acc = b[r, j]
            for k in range(r + 1, nu):
                acc -= a[r, k] * b[k, j]
            b[r, j] = acc / a[r, r]


@kernel("void(f8[:, ::1], f8[::1], i8, f8, f8, f8[:, ::1], b1, f8[:, :, ::1])")
def hermite_window(table, expo, m, h1, h2, y, solve, coef):  # pragma: no cover - compiled
    """Compiled core of the two-segment Hermite window (see
    `online.hermite_window._WindowTensors`):
    ``flat = table @ powers``; if `solve`, the knot derivatives
    ``d = -H^-1 M z`` (Jacobi-scaled Gaussian elimination of the SPD system,
    written into ``y[2m+1:]``); then both segments' coefficients ``A @ y``."""
    ne = expo.shape[0]
    pw = np.empty(2 * ne)
    for k in range(ne):
        pw[k] = h1 ** expo[k]
        pw[ne + k] = h2 ** expo[k]
    nrow = table.shape[0]
    flat = np.zeros(nrow)
    for i in range(nrow):
        acc = 0.0
        for k in range(2 * ne):
            acc += table[i, k] * pw[k]
        flat[i] = acc
    nu = m - 1
    size = 2 * m
    nz = size + 1
    nj = y.shape[1]
    nh = nu * nu
    nm = nu * nz
    if solve:
        a = np.empty((nu, nu))
        sc = np.empty(nu)
        for i in range(nu):
            sc[i] = 1.0 / np.sqrt(flat[i * nu + i])
        for i in range(nu):
            for j in range(nu):
                a[i, j] = flat[i * nu + j] * sc[i] * sc[j]
        b = np.zeros((nu, nj))
        for i in range(nu):
            for k in range(nz):
                w = flat[nh + i * nz + k] * sc[i]
                if w != 0.0:
                    for j in range(nj):
                        b[i, j] -= w * y[k, j]
        _nb_spd_solve(a, b)
        for i in range(nu):
            for j in range(nj):
                y[nz + i, j] = b[i, j] * sc[i]
    ny = 3 * m
    base = nh + nm
    for sgm in range(2):
        for p in range(size):
            row = base + (sgm * size + p) * ny
            for j in range(nj):
                coef[sgm, p, j] = 0.0
            for k in range(ny):
                w = flat[row + k]
                if w != 0.0:
                    for j in range(nj):
                        coef[sgm, p, j] += w * y[k, j]
