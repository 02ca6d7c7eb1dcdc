"""Compiled kernels (numba) of the objective as quadratic forms of the segments' Gram
matrices: its value for given knot data, and its minimum over the knot derivatives
(the banded system's assembly and the block-Toeplitz solve of equal intervals).

Every kernel here calls only kernels of this file (numba's disk cache is keyed per file).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._compiled import helper, inline, kernel

FloatArray = NDArray[np.float64]


@inline
def _nb_quadratic_form(q, ii, v, size):  # pragma: no cover - compiled
    """``v^T Q v`` for the symmetric ``Q = q[ii]`` (size x size), as
    ``2 sum_a v_a (Q_aa v_a / 2 + sum_{b>a} Q_ab v_b)``: exactly symmetric in rounding,
    the one evaluation of the segments' Gram forms (costs of knots.py and of this module)."""
    acc = 0.0
    for a_ in range(size):
        va = v[a_]
        row = 0.5 * q[ii, a_, a_] * va
        for b_ in range(a_ + 1, size):
            row += q[ii, a_, b_] * v[b_]
        acc += va * row
    return 2.0 * acc


@inline
def _gram_cost_impl(m, p, theta, s, kd, keys, grams, out):  # pragma: no cover - compiled
    """``out[j]`` = sum over segments of ``(2s/eff)**(2p-1) x^T Q(theta_i) x`` (exact cost).

    ``x`` = the segment's end data (left, right knot; real-time derivatives 0..m-1
    times ``(eff/(2s))**r``) and ``Q`` its Gram matrix: ``grams[k]`` for the length
    ``keys[k]`` (`_nb_distinct` lists every length of `theta`).
    """
    n = theta.shape[0]
    nj = kd.shape[2]
    size = 2 * m
    cur = -1
    last = -1.0
    x = np.empty(size)
    last_s = -1.0
    hh = w = 0.0
    for j in range(nj):
        out[j] = 0.0
    for i in range(n):
        th = theta[i]
        if th != last or s[i] != last_s:
            eff = 2.0 * math.pi - th if th > math.pi else th
            hh = eff / (2.0 * s[i])
            w = (1.0 / hh) ** (2 * p - 1)
            last_s = s[i]
        if th != last:
            cur = 0
            while keys[cur] != th:
                cur += 1
            last = th
        for j in range(nj):
            f = 1.0
            for r in range(m):
                x[r] = kd[i, r, j] * f
                x[m + r] = kd[i + 1, r, j] * f
                f *= hh
            out[j] += w * _nb_quadratic_form(grams, cur, x, size)


@kernel("void(i8, i8, f8[::1], f8[::1], f8[:, :, ::1], f8[::1], f8[:, :, ::1], f8[::1])")
def _nb_gram_cost(m, p, theta, s, kd, keys, grams, out):  # pragma: no cover - compiled
    """`_gram_cost_impl`, any order."""
    _gram_cost_impl(m, p, theta, s, kd, keys, grams, out)


@kernel("void(i8, f8[::1], f8[::1], f8[:, :, ::1], f8[::1], f8[:, :, ::1], f8[::1])")
def _nb_gram_cost_m4(p, theta, s, kd, keys, grams, out):  # pragma: no cover - compiled
    _gram_cost_impl(4, p, theta, s, kd, keys, grams, out)


@kernel("void(i8, f8[::1], f8[::1], f8[:, :, ::1], f8[::1], f8[:, :, ::1], f8[::1])")
def _nb_gram_cost_m3(p, theta, s, kd, keys, grams, out):  # pragma: no cover - compiled
    _gram_cost_impl(3, p, theta, s, kd, keys, grams, out)


def gram_cost(
    m: int, p: int, theta: FloatArray, s: FloatArray, kd: FloatArray, keys: FloatArray,
    grams: FloatArray, out: FloatArray,
) -> None:
    """`_gram_cost_impl` (arguments there), order-specialised for m = 4 and 3."""
    if m == 4:
        _nb_gram_cost_m4(p, theta, s, kd, keys, grams, out)
    elif m == 3:
        _nb_gram_cost_m3(p, theta, s, kd, keys, grams, out)
    else:
        _nb_gram_cost(m, p, theta, s, kd, keys, grams, out)


@kernel("i8(f8[::1], i8, f8[::1])")
def _nb_distinct(theta, limit, keys):  # pragma: no cover - compiled
    """The distinct values of `theta` into ``keys`` (first occurrence first, ``limit + 1``
    entries); returns their number, or ``limit + 1`` as soon as it exceeds `limit`."""
    used = 0
    last = -1.0
    for i in range(theta.shape[0]):
        th = theta[i]
        if th == last:
            continue
        last = th
        found = False
        for k in range(used):
            if keys[k] == th:
                found = True
                break
        if not found:
            keys[used] = th
            used += 1
            if used > limit:
                return used
    return used


@kernel(
    "void(f8[:, :, ::1], f8[:, ::1], f8[::1], b1[:, ::1], f8[:, :, ::1], f8[:, ::1], "
    "f8[:, ::1])"
)
def _nb_band(qhat, lam, weight, pinned, xk, ab, rhs):  # pragma: no cover - compiled
    """Assemble the lower band ``ab`` (nk*b, 2b) and ``rhs`` (nk*b, nj) of the SPD system.

    ``ab[j, d] = A[j + d, j]``: LAPACK's lower band storage, transposed so that each
    column's band is contiguous.

    Unknowns: derivatives 1..m-1 of every knot (``b = m-1`` per knot). Segment i
    contributes ``weight[i] * diag(lam[i]) qhat[i] diag(lam[i])`` (or ``qhat[0]``
    for equal intervals); known entries (positions, pinned derivatives, values
    in ``xk``) move to the right-hand side; pinned unknowns get identity rows.
    """
    n = lam.shape[0]
    nk, m = pinned.shape
    b = m - 1
    nj = xk.shape[2]
    one = qhat.shape[0] == 1
    for i in range(n):
        ii = 0 if one else i
        w = weight[i]
        for sa in range(2):
            ka = i + sa
            for ra in range(1, m):
                if pinned[ka, ra]:
                    continue
                fa = sa * m + ra
                ga = ka * b + ra - 1
                wa = w * lam[i, fa]
                for sb in range(2):
                    kb = i + sb
                    for rb in range(m):
                        fb = sb * m + rb
                        qv = wa * lam[i, fb] * qhat[ii, fa, fb]
                        if rb == 0 or pinned[kb, rb]:
                            for j in range(nj):
                                rhs[ga, j] -= qv * xk[kb, rb, j]
                        else:
                            gb = kb * b + rb - 1
                            if ga >= gb:
                                ab[gb, ga - gb] += qv
    for k in range(nk):
        for r in range(1, m):
            if pinned[k, r]:
                g = k * b + r - 1
                ab[g, 0] = 1.0
                for j in range(nj):
                    rhs[g, j] = xk[k, r, j]


@kernel("void(f8[:, ::1], b1[:, ::1], f8[:, :, ::1], f8[:, ::1], f8[:, ::1])")
def _nb_band_uniform(q, pinned, xk, ab, rhs):  # pragma: no cover - compiled
    """`_nb_band` for equal segments (one scaled Gram matrix ``q``, unit weights).

    Phase 1 fills every knot's band column from the constant pattern (derivatives
    1..m-1 all unknown, positions known); phase 2 moves the pinned unknowns to the
    right-hand side and replaces their rows and columns by identities. ``ab`` and
    ``rhs`` must be zero on entry. The system is the one `_nb_band` assembles.
    """
    nk, m = pinned.shape
    b = m - 1
    n = nk - 1
    nj = xk.shape[2]
    wide = 2 * b
    # band columns of one knot: pat[0] first knot, pat[1] interior, pat[2] last
    pat = np.zeros((3, b, wide))
    for kind in range(3):
        has_l = kind > 0  # a segment ends at the knot
        has_r = kind < 2  # a segment starts at the knot
        for rb in range(1, m):
            for ra in range(rb, m):  # same knot: A[(k, ra), (k, rb)]
                v = 0.0
                if has_l:
                    v += q[m + ra, m + rb]
                if has_r:
                    v += q[ra, rb]
                pat[kind, rb - 1, ra - rb] = v
            if has_r:  # next knot: A[(k+1, ra), (k, rb)]
                for ra in range(1, m):
                    pat[kind, rb - 1, b + ra - rb] = q[m + ra, rb]
    for k in range(nk):
        kind = 0 if k == 0 else (2 if k == n else 1)
        if n == 0:
            kind = 0
        base = k * b
        for rr in range(b):
            for d in range(wide):
                ab[base + rr, d] = pat[kind, rr, d]
        if 0 < k < n:  # interior knot: both segments
            for ra in range(1, m):
                ga = base + ra - 1
                cl = q[m + ra, 0]
                cm_l = q[m + ra, m]
                cm_r = q[ra, 0]
                cr = q[ra, m]
                for j in range(nj):
                    rhs[ga, j] = (((0.0 - cl * xk[k - 1, 0, j]) - cm_l * xk[k, 0, j])
                                  - cm_r * xk[k, 0, j]) - cr * xk[k + 1, 0, j]
            continue
        for ra in range(1, m):
            ga = base + ra - 1
            for j in range(nj):
                acc = 0.0
                if k > 0:
                    acc -= q[m + ra, 0] * xk[k - 1, 0, j]
                    acc -= q[m + ra, m] * xk[k, 0, j]
                if k < n:
                    acc -= q[ra, 0] * xk[k, 0, j]
                    acc -= q[ra, m] * xk[k + 1, 0, j]
                rhs[ga, j] = acc
    size = nk * b
    for k in range(nk):  # pinned data to the right-hand side of the free rows
        for r in range(1, m):
            if not pinned[k, r]:
                continue
            g = k * b + r - 1
            for gp in range(max(0, g - wide + 1), min(size, g + wide)):
                if gp == g or pinned[gp // b, gp % b + 1]:
                    continue
                a = ab[g, gp - g] if gp > g else ab[gp, g - gp]
                if a != 0.0:
                    for j in range(nj):
                        rhs[gp, j] -= a * xk[k, r, j]
    for k in range(nk):  # identity rows and columns
        for r in range(1, m):
            if not pinned[k, r]:
                continue
            g = k * b + r - 1
            for d in range(1, wide):
                ab[g, d] = 0.0
                if g - d >= 0:
                    ab[g - d, d] = 0.0
            ab[g, 0] = 1.0
            for j in range(nj):
                rhs[g, j] = xk[k, r, j]


@kernel(
    "void(f8[:, :, ::1], f8[:, ::1], f8[::1], f8[:, ::1], f8[:, :, ::1], b1[:, ::1], "
    "f8[:, ::1], f8[:, :, ::1], i8[::1], f8[:, :, ::1], f8[::1])"
)
def _nb_finish(qhat, lam, weight, sol, xk, pinned, unit, values, joints, out, cost):
    """Unscale the solution into ``out[:, :, joints]`` and sum ``x^T Q_i x`` into ``cost``.

    ``sol`` (nk*b, nj_g) scaled unknowns, ``xk`` (nk, m, nj_g) scaled known data,
    ``unit`` (nk, m) the per-knot scale ``tau_k**r``; pinned entries are copied
    from ``values`` exactly. With one ``qhat`` (equal segments) ``lam`` and
    ``weight`` have one row too.
    """
    nk, m = pinned.shape
    b = m - 1
    n = nk - 1
    one = qhat.shape[0] == 1
    size = 2 * m
    xs = np.empty((nk, m))
    v = np.empty(size)
    for g in range(joints.shape[0]):
        j = joints[g]
        for k in range(nk):
            xs[k, 0] = xk[k, 0, g]
            out[k, 0, j] = values[k, 0, j]
            for r in range(1, m):
                if pinned[k, r]:
                    xs[k, r] = xk[k, r, g]
                    out[k, r, j] = values[k, r, j]
                else:
                    xs[k, r] = sol[k * b + r - 1, g]
                    out[k, r, j] = xs[k, r] / unit[k, r]
        acc_all = 0.0
        for i in range(n):
            ii = 0 if one else i
            for r in range(m):
                v[r] = lam[ii, r] * xs[i, r]
                v[m + r] = lam[ii, m + r] * xs[i + 1, r]
            acc_all += weight[ii] * _nb_quadratic_form(qhat, ii, v, size)
        cost[j] = acc_all


#: Relative change of the Schur complement below which the block factorisation of
#: a block-Toeplitz system is taken as converged (a few rounding errors).
_STEADY_TOL = 4.0 * np.finfo(np.float64).eps

#: Knots the block-Toeplitz factorisation may take to converge (`python
#: benchmarks/bench_trig.py --accuracy-only` prints them: 14-23 for m = 3..6 and
#: theta <= 3, up to ~100 near theta = 4; order 2 with the jerk objective 34-150 for
#: theta >= 1 and more for shorter segments); beyond, the banded path solves.
_STEADY_CAP = 256


@helper
def _nb_cholesky_small(a, g):  # pragma: no cover - compiled
    """Lower Cholesky factor ``g`` of the small SPD matrix ``a``; ``g[i, i]`` holds the
    reciprocal of the diagonal. Returns False when a pivot is not positive and finite."""
    b = a.shape[0]
    for i in range(b):
        for j in range(i + 1):
            acc = a[i, j]
            for k in range(j):
                acc -= g[i, k] * g[j, k]
            if i == j:
                if not (acc > 0.0 and acc < np.inf):
                    return False
                g[i, i] = 1.0 / math.sqrt(acc)
            else:
                g[i, j] = acc * g[j, j]
        for j in range(i + 1, b):
            g[i, j] = 0.0
    return True


@inline
def _nb_cholesky_apply(g_all, idx, v, w):  # pragma: no cover - compiled
    """``w = (g g^T)^-1 v`` with ``g = g_all[idx]`` from `_nb_cholesky_small` (indexed,
    not sliced: a view per call would cost a reference count in the sweeps)."""
    b = g_all.shape[1]
    for i in range(b):
        acc = v[i]
        for k in range(i):
            acc -= g_all[idx, i, k] * w[k]
        w[i] = acc * g_all[idx, i, i]
    for i in range(b - 1, -1, -1):
        acc = w[i]
        for k in range(i + 1, b):
            acc -= g_all[idx, k, i] * w[k]
        w[i] = acc * g_all[idx, i, i]


@inline
def _toeplitz_impl(q, pos, ends, tau, out, cost, m):  # pragma: no cover - compiled
    """Equal segments, both end knots fully pinned, interior free: the whole optimum.

    The unknowns are the scaled derivatives ``1..m-1`` of the interior knots
    ``1..n-1``; with the ends eliminated the matrix is block-Toeplitz tridiagonal,
    ``D`` on the diagonal and ``C`` (``A[k+1, k]``) below, both from the one scaled
    Gram matrix ``q`` (2m, 2m). Block LDL^T: ``S_1 = D``,
    ``S_{k+1} = D - C S_k^-1 C^T``, ``L_k = C S_k^-1``. The Schur complements
    converge geometrically (14-23 knots for theta <= 3; `_STEADY_CAP`); once a step changes them by
    less than `_STEADY_TOL` relative, the last factor is reused for every later
    knot (a perturbation at the level of the rounding errors of the factorisation
    itself), so the O(n) part is two block sweeps with no division.

    ``pos`` (nk, nj) positions, ``ends`` (2, m, nj) real-time derivatives of the
    first and last knot (column 0 unused), ``tau`` the scaled-derivative unit
    (derivative r is scaled by ``tau**r``). Writes ``out`` (nk, m, nj), real-time
    derivatives (known entries copied exactly), and ``cost`` (nj,) =
    ``sum_i x_i^T q x_i`` in scaled units. Returns the number of interior knots
    factored before the factor was frozen (``n - 1`` if never); -1 if a Schur
    complement was not positive definite, -2 if the factor did not converge within
    `_STEADY_CAP` knots (`out` is then partial).
    """
    nk = pos.shape[0]
    nj = pos.shape[1]
    n = nk - 1
    b = m - 1
    nint = n - 1
    unit = np.empty(m)  # tau**r by repeated products (as the general path)
    unit[0] = 1.0
    for r in range(1, m):
        unit[r] = unit[r - 1] * tau
    q3 = q.reshape((1, 2 * m, 2 * m))  # one Gram matrix, in `_nb_quadratic_form`'s layout
    d_blk = np.empty((b, b))
    c_blk = np.empty((b, b))
    for ra in range(b):
        for rb in range(b):
            d_blk[ra, rb] = q[m + 1 + ra, m + 1 + rb] + q[1 + ra, 1 + rb]
            c_blk[ra, rb] = q[m + 1 + ra, 1 + rb]
    cap = min(nint, _STEADY_CAP)
    g_all = np.empty((cap, b, b))  # Cholesky factor of S_k (reciprocal diagonal)
    l_all = np.empty((cap, b, b))  # L_k = C S_k^-1
    s_cur = d_blk.copy()
    s_new = np.empty((b, b))
    col = np.empty(b)
    tmp = np.empty(b)
    frozen = nint
    for k in range(nint):
        if k == cap:
            return -2  # no steady state within the cap: the caller uses the banded path
        if not _nb_cholesky_small(s_cur, g_all[k]):
            return -1
        if k == nint - 1:
            break
        for ra in range(b):  # row ra of L = S^-1 (row ra of C)^T, S symmetric
            for rb in range(b):
                col[rb] = c_blk[ra, rb]
            _nb_cholesky_apply(g_all, k, col, tmp)
            for rb in range(b):
                l_all[k, ra, rb] = tmp[rb]
        change = 0.0
        size = 0.0
        for ra in range(b):  # S_next = D - L C^T
            for rb in range(b):
                acc = d_blk[ra, rb]
                for t in range(b):
                    acc -= l_all[k, ra, t] * c_blk[rb, t]
                s_new[ra, rb] = acc
                change = max(change, abs(acc - s_cur[ra, rb]))
                size = max(size, abs(acc))
        if change <= _STEADY_TOL * size:
            frozen = k + 1
            break
        for ra in range(b):
            for rb in range(b):
                s_cur[ra, rb] = s_new[ra, rb]
    v = np.empty(2 * m)
    for j in range(nj):
        # `out[:, :, j]` holds the scaled data until the final unscaling; the forward
        # sweep's z_k sits where the solution x_k will be (knot k + 1)
        for kk in range(nk):
            out[kk, 0, j] = pos[kk, j]
        for r in range(1, m):
            out[0, r, j] = ends[0, r, j] * unit[r]
            out[n, r, j] = ends[1, r, j] * unit[r]
        # forward sweep, right-hand side formed on the fly: z_k = r_k - L_{k-1} z_{k-1}
        for k in range(nint):
            kn = k + 1  # knot
            for ra in range(b):
                acc = -(q[m + 1 + ra, 0] * pos[kn - 1, j]
                        + (q[m + 1 + ra, m] + q[1 + ra, 0]) * pos[kn, j]
                        + q[1 + ra, m] * pos[kn + 1, j])
                if kn == 1:
                    for rb in range(1, m):
                        acc -= q[m + 1 + ra, rb] * out[0, rb, j]
                if kn == n - 1:
                    for rb in range(1, m):
                        acc -= q[1 + ra, m + rb] * out[n, rb, j]
                if k > 0:
                    il = min(k - 1, frozen - 1)
                    for t in range(b):
                        acc -= l_all[il, ra, t] * out[kn - 1, 1 + t, j]
                out[kn, 1 + ra, j] = acc
        # backward sweep: x_k = S_k^-1 z_k - L_k^T x_{k+1}
        for k in range(nint - 1, -1, -1):
            for ra in range(b):
                col[ra] = out[k + 1, 1 + ra, j]
            _nb_cholesky_apply(g_all, min(k, frozen - 1), col, tmp)
            if k < nint - 1:
                il = min(k, frozen - 1)
                for ra in range(b):
                    acc = tmp[ra]
                    for t in range(b):
                        acc -= l_all[il, t, ra] * out[k + 2, 1 + t, j]
                    tmp[ra] = acc
            for ra in range(b):
                out[k + 1, 1 + ra, j] = tmp[ra]
        acc_all = 0.0
        for i in range(n):
            for r in range(m):
                v[r] = out[i, r, j]
                v[m + r] = out[i + 1, r, j]
            acc_all += _nb_quadratic_form(q3, 0, v, 2 * m)
        cost[j] = acc_all
        for kk in range(1, n):
            for r in range(1, m):
                out[kk, r, j] /= unit[r]
        for r in range(1, m):
            out[0, r, j] = ends[0, r, j]
            out[n, r, j] = ends[1, r, j]
    return frozen


@kernel("i8(f8[:, ::1], f8[:, ::1], f8[:, :, ::1], f8, f8[:, :, ::1], f8[::1])")
def _nb_toeplitz_m4(q, pos, ends, tau, out, cost):  # pragma: no cover - compiled
    return _toeplitz_impl(q, pos, ends, tau, out, cost, 4)


@kernel("i8(f8[:, ::1], f8[:, ::1], f8[:, :, ::1], f8, f8[:, :, ::1], f8[::1])")
def _nb_toeplitz_m3(q, pos, ends, tau, out, cost):  # pragma: no cover - compiled
    return _toeplitz_impl(q, pos, ends, tau, out, cost, 3)


@kernel("i8(f8[:, ::1], f8[:, ::1], f8[:, :, ::1], f8, f8[:, :, ::1], f8[::1])")
def _nb_toeplitz_any(q, pos, ends, tau, out, cost):  # pragma: no cover - compiled
    return _toeplitz_impl(q, pos, ends, tau, out, cost, ends.shape[1])


#: `_toeplitz_impl` with the order a compile-time constant for m = 4 and 3 (the small
#: loops unroll: three times faster); separate functions, compiled only when used.
_TOEPLITZ_BY_ORDER = {4: _nb_toeplitz_m4, 3: _nb_toeplitz_m3}


def _toeplitz_solve(
    q: FloatArray, pos: FloatArray, ends: FloatArray, tau: float, out: FloatArray,
    cost: FloatArray,
) -> int:
    """`_toeplitz_impl` (arguments and return value there) for the order of `ends`."""
    fn = _TOEPLITZ_BY_ORDER.get(ends.shape[1], _nb_toeplitz_any)
    return int(fn(q, pos, ends, tau, out, cost))
