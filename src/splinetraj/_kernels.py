"""Compiled kernels (numba) of the polynomial family and the shared locator.

Evaluation: one pass over the samples: locate the segment (O(1) for sorted times
thanks to the previous sample's segment as a hint, a binary search otherwise), then
Horner for every requested derivative. This is what makes evaluation as fast as
scipy's compiled ``PPoly`` while keeping the library pure Python. Construction: the
clamped cubic's system and Hermite coefficients, the online Hermite window
(:mod:`splinetraj.online.hermite_window`) and its small SPD solve; and the
validation gate's scans.

Kernels of other files inline `_find` (the half-open segment rule, by
``trig._eval_kernels``), `_jacobi_spd_solve` and `_poly_state_impl` (by the trigonometric
window, ``trig._window_kernels``); the JIT cache is keyed by every kernel file
(docs/architecture.md, "Compiled kernels").
"""

from __future__ import annotations

import numpy as np

from ._compiled import inline, kernel

__all__ = [
    "HERMITE_WINDOW_BY_ORDER",
    "hermite_workspace_size",
    "polynomial_limits",
    "locate",
    "locate_one",
    "locate_shifted",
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
    leading = _leading_cubic(stack, derivs)
    for k in range(x.shape[0]):
        i = seg[k]
        xk = x[k]
        if leading:
            _cubic_into(stack, derivs.shape[0], i, xk, out, k)
            continue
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
    leading = _leading_cubic(stack, derivs)
    i = 0
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        x = tk - breaks[i]
        if leading:
            _cubic_into(stack, derivs.shape[0], i, x, out, k)
            continue
        for a in range(derivs.shape[0]):
            _horner_into(stack, derivs[a], i, x, out, a, k)
    return -1


@inline
def _leading_cubic(stack, derivs):  # pragma: no cover - compiled
    """Whether `stack` is a cubic's and `derivs` is 0, 1, .., nd-1 with nd <= 4 (the
    fused position..jerk call), which `_cubic_into` evaluates."""
    nd = derivs.shape[0]
    if stack.shape[2] != 4 or nd < 1 or nd > 4:
        return False
    for a in range(nd):
        if derivs[a] != a:
            return False
    return True


@inline
def _cubic_into(stack, nd, i, x, out, k):  # pragma: no cover - compiled
    """`_horner_into` for derivatives 0..nd-1 of a cubic, the Horner steps written out
    (the same operations in the same order, so the same bits; about twice as fast
    for one joint as the loops, whose trip counts the compiler cannot see)."""
    for j in range(stack.shape[3]):
        out[0, k, j] = (((stack[0, i, 3, j] * x + stack[0, i, 2, j]) * x + stack[0, i, 1, j])
                        * x + stack[0, i, 0, j])
        if nd > 1:
            out[1, k, j] = (stack[1, i, 2, j] * x + stack[1, i, 1, j]) * x + stack[1, i, 0, j]
        if nd > 2:
            out[2, k, j] = stack[2, i, 1, j] * x + stack[2, i, 0, j]
        if nd > 3:
            out[3, k, j] = stack[3, i, 0, j]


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


@kernel("b1(f8[::1], f8[:, :, ::1], f8, f8[:, ::1])")
def poly_state(breaks, c, tk, out):  # pragma: no cover - compiled
    """Derivatives 0..R at one time into `out` (R+1, nj); False (out untouched) if
    `tk` is outside the domain or NaN. The control-loop path."""
    n_seg = c.shape[0]
    if not (tk >= breaks[0] and tk <= breaks[n_seg]):
        return False
    i = _find(breaks, n_seg, tk, 0)
    _poly_state_impl(c, i, tk - breaks[i], out)
    return True


@kernel("void(f8[:, :, ::1], i8, f8, f8[:, ::1])")
def poly_state_local(c, i, x, out):  # pragma: no cover - compiled
    """Derivatives 0..R of segment `i` at local time `x` into `out` (R+1, nj)."""
    _poly_state_impl(c, i, x, out)


@inline
def _poly_state_impl(c, i, x, out):  # pragma: no cover - compiled
    deg = c.shape[1] - 1
    nj = c.shape[2]
    for r in range(out.shape[0]):  # Horner from 0.0, all joints at once
        for j in range(nj):
            out[r, j] = 0.0
        for p in range(deg, r - 1, -1):
            f = 1.0
            for q in range(r):
                f *= p - q
            for j in range(nj):
                out[r, j] = out[r, j] * x + c[i, p, j] * f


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
    (not increasing). The validation gate then builds the message.

    First one pass over the steps: each finite and positive (and ``t[0]`` finite) means
    0; only otherwise the two passes that tell 1 from 2 (a step can overflow to inf
    between finite times: then they return 0)."""
    ok = t.shape[0] == 0 or t[0] - t[0] == 0.0
    for k in range(1, t.shape[0]):
        step = t[k] - t[k - 1]
        ok = ok and step > 0.0 and step < np.inf
    if ok:
        return 0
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


@kernel("f8(f8[:, :, ::1], i8[::1], f8[::1])")
def rows_scale(c, rows, lengths):  # pragma: no cover - compiled
    """``max |c[rows]| * max(1, max lengths)**(c.shape[1] - 1)``, the product of floats
    (inf when it overflows), NaN when an entry of either is NaN: the size that
    ``PolynomialBlock.proves_finite`` bounds (one pass, no numpy temporaries)."""
    top = max_abs_rows(c, rows)
    h = 1.0
    for k in range(lengths.shape[0]):
        h = max(h, lengths[k])
        if lengths[k] != lengths[k]:
            return lengths[k]
    for _ in range(c.shape[1] - 1):
        top *= h
    return top


@inline
def max_abs_rows(c, rows):  # pragma: no cover - compiled
    """``max |c[rows]|`` (NaN if one is NaN), in four independent chains (the maxima do
    not wait for each other: ~4x the throughput of one chain)."""
    width = c.shape[1] * c.shape[2]
    flat = c.reshape(c.shape[0], width)
    top0 = top1 = top2 = top3 = 0.0
    bad = False
    for k in range(rows.shape[0]):
        row = flat[rows[k]]
        d = 0
        while d + 3 < width:
            a0 = abs(row[d])
            a1 = abs(row[d + 1])
            a2 = abs(row[d + 2])
            a3 = abs(row[d + 3])
            top0 = max(top0, a0)
            top1 = max(top1, a1)
            top2 = max(top2, a2)
            top3 = max(top3, a3)
            bad |= (a0 != a0) | (a1 != a1) | (a2 != a2) | (a3 != a3)
            d += 4
        while d < width:
            a0 = abs(row[d])
            top0 = max(top0, a0)
            bad |= a0 != a0
            d += 1
    return np.nan if bad else max(max(top0, top1), max(top2, top3))


@inline
def _nb_spd_solve(a, b, nu, nj):  # pragma: no cover - compiled
    """Solve ``a x = b`` in place (x into `b`) for a small symmetric positive definite
    `a` (nu, nu) scaled to a unit diagonal, `b` (nu, nj), both flat in C order:
    Gaussian elimination without pivoting, which is stable for SPD matrices. Used on
    the real-time path instead of LAPACK (no BLAS threads, no call overhead on a
    1x1..3x3 system)."""
    for c in range(nu):
        piv = a[c * nu + c]
        for r in range(c + 1, nu):
            f = a[r * nu + c] / piv
            if f != 0.0:
                for k in range(c, nu):
                    a[r * nu + k] -= f * a[c * nu + k]
                for j in range(nj):
                    b[r * nj + j] -= f * b[c * nj + j]
    for r in range(nu - 1, -1, -1):
        for j in range(nj):
            acc = b[r * nj + j]
            for k in range(r + 1, nu):
                acc -= a[r * nu + k] * b[k * nj + j]
            b[r * nj + j] = acc / a[r * nu + r]


@inline
def _jacobi_spd_solve(a, b, sc, nu, nj):  # pragma: no cover - compiled
    """Solve ``a x = b`` in place (x into `b`) for a small SPD `a` (nu, nu), `b` (nu,
    nj), flat in C order, scaled to a unit diagonal first (Jacobi: ``sc = 1 /
    sqrt(diag a)``, scratch of `nu`), by `_nb_spd_solve`; `a` is overwritten."""
    for i in range(nu):
        sc[i] = 1.0 / np.sqrt(a[i * nu + i])
    for i in range(nu):
        for k in range(nu):
            a[i * nu + k] *= sc[i] * sc[k]
        for j in range(nj):
            b[i * nj + j] *= sc[i]
    _nb_spd_solve(a, b, nu, nj)
    for i in range(nu):
        for j in range(nj):
            b[i * nj + j] *= sc[i]


@inline
def _hermite_map(cmat, h, m, amap):  # pragma: no cover - compiled
    """``amap[p, col] = C[p, col] h**(r_col - p)``: the real-time Hermite data of a
    segment of length h (derivatives 0..m-1 at both ends) -> coefficient p."""
    size = 2 * m
    inv = 1.0 / h
    for col in range(size):
        f = 1.0
        for _ in range(col % m):
            f *= h
        for p in range(size):
            amap[p, col] = cmat[p, col] * f
            f *= inv


@inline
def _hermite_workspace_layout(m, nj):  # pragma: no cover - compiled
    """Offsets in the Hermite window's workspace: the unit coefficient map and the
    unit jerk Gram matrix (2m, 2m each), then scratch: the data ``y`` (3m, nj), one
    coefficient map (2m, 2m), the normal equations (m-1)(m-1+nj+1) and the interval
    powers 2(2m+1); and the size."""
    size = 2 * m
    o_y = 2 * size * size
    o_map = o_y + 3 * m * nj
    o_eq = o_map + size * size
    o_pw = o_eq + (m - 1) * (m - 1 + nj + 1)
    return o_y, o_map, o_eq, o_pw, o_pw + 2 * (size + 1)


@inline
def hermite_workspace_size(m, nj):  # pragma: no cover - compiled
    """Size of the Hermite window's workspace (`_hermite_workspace_layout`)."""
    return _hermite_workspace_layout(m, nj)[-1]


@inline
def _hermite_window_impl(m, ws, data, q, out, mode, t0, t1, t2, pc, prow, px):  # pragma: no cover
    """The online window of Hermite polynomials of degree 2m-1, in one call; returns
    0, or 1 (data not finite) or 2 (times not increasing): `out` is then undefined.

    ``ws``: the workspace (`_hermite_workspace_layout`), whose head holds the unit
    Hermite coefficient map and the exact jerk Gram matrix of the unit segment.
    ``data`` (3m, nj): rows ``[L_0..L_{m-1}, -, R_0..R_{m-1}, d_1..d_{m-1}]`` and `q`
    (the new position) as for the trigonometric window
    (``trig._window_kernels._window_impl``, also for `pc`, `prow`, `px`: the window start's
    state from an old polynomial segment), the same modes (0: the
    knot's derivatives minimise the squared jerk, 1: given, 2: the final knot). The
    squared jerk of a segment of length h is ``sum_ab G[a, b] h**(r_a + r_b - 5) x_a
    x_b`` in real-time data, so the normal equations of the knot's derivatives are a
    2x2 or 3x3 SPD system (Jacobi-scaled elimination). ``out``: breakpoints (n+1),
    coefficients (n, 2m, nj) ascending in local time, the knot's derivatives 0..m-1
    (m, nj). Allocates nothing.
    """
    size = 2 * m
    nj = data.shape[1]
    n = 1 if mode == 2 else 2
    if px >= 0.0:
        _poly_state_impl(pc, prow, px, data[0:m])
    for j in range(nj):
        if not (q[j] - q[j] == 0.0):
            return 1
    for i in range(data.shape[0]):
        if i == m or (mode == 0 and i > 2 * m) or (mode == 2 and m < i <= 2 * m):
            continue
        for j in range(nj):
            if not (data[i, j] - data[i, j] == 0.0):
                return 1
    if not (t0 < t1 and t1 < t2) and not (mode == 2 and t0 < t2):
        return 2
    o_y, o_map, o_eq, o_pw, _ = _hermite_workspace_layout(m, nj)
    cmat = ws[0 : size * size].reshape((size, size))
    gmat = ws[size * size : o_y].reshape((size, size))
    y = ws[o_y:o_map].reshape((3 * m, nj))  # [L, q, R, d]
    amap = ws[o_map:o_eq].reshape((size, size))
    nu = m - 1
    a = ws[o_eq : o_eq + nu * nu]  # (nu, nu), flat
    b = ws[o_eq + nu * nu : o_eq + nu * (nu + nj)]  # (nu, nj), flat
    sc = ws[o_eq + nu * (nu + nj) : o_pw]
    p1 = ws[o_pw : o_pw + size + 1]  # h**e for e = -5 .. 2m - 4, at index e + 5
    p2 = ws[o_pw + size + 1 : o_pw + 2 * (size + 1)]
    breaks = out[0 : n + 1]
    o_kd = n + 1 + n * size * nj
    coef = out[n + 1 : o_kd].reshape((n, size, nj))
    kdo = out[o_kd : o_kd + m * nj].reshape((m, nj))
    breaks[0] = t0
    breaks[n] = t2
    if n == 1:
        # one segment from [L, q, d]: data rows 0..m-1, q, then rows 2m+1..3m-1
        _hermite_map(cmat, t2 - t0, m, amap)
        for p in range(size):
            for j in range(nj):
                acc = 0.0
                for col in range(size):
                    if col == m:
                        acc += amap[p, col] * q[j]
                    else:
                        acc += amap[p, col] * data[col if col < m else m + col, j]
                coef[0, p, j] = acc
        for j in range(nj):
            kdo[0, j] = q[j]
            for r in range(1, m):
                kdo[r, j] = data[2 * m + r, j]
        return 0
    breaks[1] = t1
    h1 = t1 - t0
    h2 = t2 - t1
    for i in range(3 * m):
        if mode == 0 and i > 2 * m:
            break
        for j in range(nj):
            y[i, j] = data[i, j]
    for j in range(nj):
        y[m, j] = q[j]
    if mode == 0:
        i1 = 1.0 / h1
        i2 = 1.0 / h2
        p1[0] = i1 * i1 * i1 * i1 * i1
        p2[0] = i2 * i2 * i2 * i2 * i2
        for e in range(1, size + 1):
            p1[e] = p1[e - 1] * h1
            p2[e] = p2[e - 1] * h2
        # segment 1 data: [L, q, d]; segment 2 data: [q, d, R]; unknowns d_1..d_{m-1}
        for u in range(nu):
            ru = u + 1
            for j in range(nj):
                b[u * nj + j] = 0.0
            for v in range(nu):
                rv = v + 1
                a[u * nu + v] = gmat[m + ru, m + rv] * p1[ru + rv] + gmat[ru, rv] * p2[ru + rv]
            for col in range(m + 1):
                w = gmat[m + ru, col] * p1[ru + col % m]
                for j in range(nj):
                    b[u * nj + j] -= w * y[col, j]
            for col in range(size):
                if 0 < col < m:
                    continue
                w = gmat[ru, col] * p2[ru + col % m]
                for j in range(nj):
                    b[u * nj + j] -= w * y[m if col == 0 else col + 1, j]
        _jacobi_spd_solve(a, b, sc, nu, nj)
        for i in range(nu):
            for j in range(nj):
                y[2 * m + 1 + i, j] = b[i * nj + j]
    for sg in range(2):
        _hermite_map(cmat, h1 if sg == 0 else h2, m, amap)
        for p in range(size):
            for j in range(nj):
                coef[sg, p, j] = 0.0
            for col in range(size):
                if sg == 0:
                    row = col if col <= m else m + col
                else:
                    row = m if col == 0 else (2 * m + col if col < m else col + 1)
                w = amap[p, col]
                if w != 0.0:
                    for j in range(nj):
                        coef[sg, p, j] += w * y[row, j]
    for j in range(nj):
        kdo[0, j] = y[m, j]
        for r in range(1, m):
            kdo[r, j] = y[2 * m + r, j]
    return 0


@kernel("i8(f8[::1], f8[:, ::1], f8[::1], f8[::1], i8, f8, f8, f8, i8, f8[:, :, ::1], i8, f8)")
def hermite_window_m4(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px):  # pragma: no cover
    """`_hermite_window_impl` for m = 4 (`r_max` is the trigonometric window's
    derivative-table depth, unused here: one signature for both windows)."""
    return _hermite_window_impl(4, ws, data, q, out, mode, t0, t1, t2, pc, prow, px)


@kernel("i8(f8[::1], f8[:, ::1], f8[::1], f8[::1], i8, f8, f8, f8, i8, f8[:, :, ::1], i8, f8)")
def hermite_window_m3(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px):  # pragma: no cover
    return _hermite_window_impl(3, ws, data, q, out, mode, t0, t1, t2, pc, prow, px)


#: The Hermite window with the order a compile-time constant (its loops unroll).
HERMITE_WINDOW_BY_ORDER = {3: hermite_window_m3, 4: hermite_window_m4}


#: Halvings of a segment the polynomial limit check may make (down to 2**-44 of it;
#: a bound unresolved there counts as a violation, conservatively).
_BERNSTEIN_DEPTH = 44


@kernel("i8(f8[:, :, ::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1], b1[::1], f8[::1])")
def polynomial_limits(coef, breaks, lim, wide, active, rep):  # pragma: no cover - compiled
    """0 if every limited derivative of the polynomial segments ``coef`` (n, d+1, nj)
    (ascending in local time, over `breaks`) stays within its limits, else 1 with
    ``rep`` = (kind, derivative, joint, segment, time, value, limit) (kind 1: a value
    beyond the limit; 2: a bound not resolved down to 2**-44 of the segment).

    ``lim`` (4, 2, nj): lower and upper limits of derivatives 0..3 (+-inf: none), `wide`
    the same widened by the rounding allowed (what values are compared with), ``active``
    (4,) which are limited. Exact in the sense of ``check_limits``: the range
    of a polynomial on an interval lies within its Bernstein coefficients, whose end
    coefficients are its end values; an interval whose coefficients cross a limit is
    halved (de Casteljau), which converges quadratically to the true extremes.
    """
    n = coef.shape[0]
    deg = coef.shape[1] - 1
    nj = coef.shape[2]
    bern = np.empty((_BERNSTEIN_DEPTH + 2, deg + 1))
    span = np.empty((_BERNSTEIN_DEPTH + 2, 2))
    tmp = np.empty(deg + 1)
    for i in range(n):
        h = breaks[i + 1] - breaks[i]
        for r in range(4):
            if not active[r] or r > deg:
                continue
            d = deg - r
            scale = 1.0
            for _ in range(r):
                scale /= h
            for j in range(nj):
                lo = lim[r, 0, j]
                hi = lim[r, 1, j]
                lo_t = wide[r, 0, j]
                hi_t = wide[r, 1, j]
                # derivative r in unit time s = x / h: a_k = c_{k+r} (k+r)!/k! h**(k+r)
                hp = 1.0
                for _ in range(r):
                    hp *= h
                for k in range(d + 1):
                    f = 1.0
                    for q in range(k + 1, k + r + 1):
                        f *= q
                    tmp[k] = coef[i, k + r, j] * f * hp
                    hp *= h
                # Bernstein coefficients on [0, 1]: b_l = sum_k C(l, k) / C(d, k) a_k
                for ll in range(d + 1):
                    acc = 0.0
                    cl = 1.0
                    cd = 1.0
                    for k in range(ll + 1):
                        acc += (cl / cd) * tmp[k]
                        cl = cl * (ll - k) / (k + 1)
                        cd = cd * (d - k) / (k + 1)
                    bern[0, ll] = acc
                span[0, 0] = 0.0
                span[0, 1] = 1.0
                top = 1
                while top > 0:
                    top -= 1
                    bmax = -np.inf
                    bmin = np.inf
                    for ll in range(d + 1):
                        v = bern[top, ll] * scale
                        bmax = max(bmax, v)
                        bmin = min(bmin, v)
                    if bmax <= hi_t and bmin >= lo_t:
                        continue
                    s0 = span[top, 0]
                    s1 = span[top, 1]
                    for e in (0, d):
                        v = bern[top, e] * scale
                        if v > hi_t or v < lo_t:
                            _report(rep, 1.0, r, j, i, breaks[i] + (s0 if e == 0 else s1) * h,
                                    v, hi if v > hi_t else lo)
                            return 1
                    if top + 2 > bern.shape[0] or s1 - s0 <= 2.0**-_BERNSTEIN_DEPTH:
                        high = bmax > hi_t
                        _report(rep, 2.0, r, j, i, breaks[i] + 0.5 * (s0 + s1) * h,
                                bmax if high else bmin, hi if high else lo)
                        return 1
                    # de Casteljau at 1/2: left half into `top`, right half into `top + 1`
                    for ll in range(d + 1):
                        tmp[ll] = bern[top, ll]
                    bern[top + 1, d] = tmp[d]
                    for k in range(1, d + 1):
                        for ll in range(d, k - 1, -1):
                            tmp[ll] = 0.5 * (tmp[ll - 1] + tmp[ll])
                        bern[top, k] = tmp[k]
                        bern[top + 1, d - k] = tmp[d]
                    mid = 0.5 * (s0 + s1)
                    span[top + 1, 0] = mid
                    span[top + 1, 1] = s1
                    span[top, 1] = mid
                    top += 2
    return 0


@inline
def _report(rep, kind, r, j, i, t, v, limit):  # pragma: no cover - compiled
    rep[0] = kind
    rep[1] = r
    rep[2] = j
    rep[3] = i
    rep[4] = t
    rep[5] = v
    rep[6] = limit


@kernel("i8(f8[::1], f8, i8, i8, f8)")
def locate_shifted(breaks, shift, lo, hi, tk):  # pragma: no cover - compiled
    """Segment ``i`` in ``lo..hi-1`` with ``breaks[i] + shift <= tk < breaks[i+1] + shift``
    (the shifted breakpoints computed as a flattened table stores them; the last
    segment takes everything from its start on)."""
    a = lo
    b = hi - 1
    while a < b:
        mid = (a + b + 1) // 2
        if breaks[mid] + shift <= tk:
            a = mid
        else:
            b = mid - 1
    return a
