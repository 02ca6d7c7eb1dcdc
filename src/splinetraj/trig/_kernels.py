"""Compiled kernels (numba) that build trigonometric segments: the (E, O) form's
variables and derivative operator, the end-constraint matrices and their solves, the
segments' coefficients, evaluation constants and derivative tables.

The representation is described in :mod:`splinetraj.trig.block`. Every per-segment
result is a fixed sequence of IEEE operations on that segment's own data, so blocks
that are cut, taken or concatenated (with zero padding for mixed orders) evaluate bit
for bit as before. The Gram matrices and quadrature costs are in ``_gram_kernels``,
evaluation in ``_eval_kernels``, the online window in ``_window_kernels``.
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import helper, inline, kernel

#: Orders accepted by the producers (the accuracy table in docs/trig.md covers them).
MIN_ORDER = 2
MAX_ORDER = 6


@inline
def _nb_dparams(eff):  # pragma: no cover - compiled
    """``A = (eff/2) cot(eff/4)``, ``B = (eff/2) / sin(eff/2)``, ``c = sin^2(eff/4)``."""
    q = 0.25 * eff
    sq = math.sin(q)
    return 2.0 * q * math.cos(q) / sq, 2.0 * q / math.sin(2.0 * q), sq * sq


@inline
def _nb_apply_d(p, q, a, b, c, new_p, new_q):  # pragma: no cover - compiled
    """``D (E(z) + S O(z))``: even coefficients `p` (M+1), odd `q` (M) -> new_p, new_q."""
    big_m = q.shape[0]
    for k in range(big_m):
        new_q[k] = (a * (k + 1.0)) * p[k + 1]
    for k in range(big_m + 1):
        qk = q[k] if k < big_m else 0.0
        qk1 = q[k - 1] if k > 0 else 0.0
        new_p[k] = b * ((2.0 * k + 1.0) * qk - (2.0 * c) * k * qk1)


@helper
def _nb_lu(a, piv):  # pragma: no cover - compiled
    """In-place LU factorisation with partial pivoting of a small square matrix."""
    m = a.shape[0]
    for col in range(m):
        p = col
        best = abs(a[col, col])
        for r in range(col + 1, m):
            if abs(a[r, col]) > best:
                best = abs(a[r, col])
                p = r
        piv[col] = p
        if p != col:
            for j in range(m):
                tmp = a[col, j]
                a[col, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[col, col]
        for r in range(col + 1, m):
            f = a[r, col] * inv
            a[r, col] = f
            for j in range(col + 1, m):
                a[r, j] -= f * a[col, j]


@inline
def _nb_lu_solve(a, piv, x):  # pragma: no cover - compiled
    """Solve ``A x = b`` in place (``x`` holds b) with the factors of `_nb_lu`."""
    m = a.shape[0]
    for col in range(m):
        p = piv[col]
        if p != col:
            tmp = x[col]
            x[col] = x[p]
            x[p] = tmp
    for r in range(1, m):
        acc = x[r]
        for j in range(r):
            acc -= a[r, j] * x[j]
        x[r] = acc
    for r in range(m - 1, -1, -1):
        acc = x[r]
        for j in range(r + 1, m):
            acc -= a[r, j] * x[j]
        x[r] = acc / a[r, r]


@helper
def _nb_workspace(m):  # pragma: no cover - compiled
    """Scratch arrays for `_nb_factor` / `_nb_phi` (allocated once per kernel call), as
    views of two buffers: allocations dominate the online window's small kernels."""
    mm = m * m
    f = np.zeros(2 * mm + 2 * m)
    k = np.empty(2 * m, dtype=np.intp)
    me = f[0:mm].reshape((m, m))
    mo = f[mm : 2 * mm].reshape((m, m))
    xe = f[2 * mm : 2 * mm + m]
    xo = f[2 * mm + m : 2 * mm + 2 * m]
    return me, mo, k[0:m], k[m : 2 * m], xe, xo


def _end_tables(max_order: int) -> np.ndarray:
    """Integer coefficients of the end-constraint matrices, ``(max_order + 1, 2, M, M, J)``.

    ``ME[r, k] = D^r z^k`` and ``MO[r, k] = D^r (S z^k)`` at the right knot
    (``z = 1, S = 1``). ``D`` maps even to odd multiplying by ``A`` and odd to even
    multiplying by ``B`` (`_nb_dparams`), with integer coefficients otherwise
    (``D E = A S E'``, ``D (S O) = B[(1 - 2cz) O + 2z(1 - cz) O']``, rewritten per
    power of ``z``), so ``ME[r, k] = A^alpha B^beta sum_j T[m, 0, r, k, j] c^j`` with
    ``(alpha, beta)`` = ``((r+1)//2, r//2)`` (even data; ``(r//2, (r+1)//2)`` odd).
    The integers (at most 124 124 for m = 6) are exact in floating point; the
    table is built once, exactly, by running that recurrence on polynomials in ``c``.
    """
    big = max_order
    n_c = big // 2 + 1  # degree in c: at most m // 2 (m = 6 uses c**3)
    table = np.zeros((big + 1, 2, big, big, n_c))
    for m in range(1, big + 1):
        for odd in (0, 1):
            for k in range(m):
                # even part P[l] and odd part Q[l]: polynomials in c (lists of ints)
                p_ = [[0] * n_c for _ in range(m + 1)]
                q_ = [[0] * n_c for _ in range(m)]
                (q_ if odd else p_)[k][0] = 1
                for r in range(m):
                    in_p = (r % 2 == 0) != (odd == 1)
                    src = p_ if in_p else q_
                    for j in range(n_c):
                        table[m, odd, r, k, j] = sum(poly[j] for poly in src)
                    if r == m - 1:
                        break
                    if in_p:  # D (even) -> odd: Q_l = (l + 1) P_{l+1}
                        q_ = [[(l_ + 1) * p_[l_ + 1][j] for j in range(n_c)] for l_ in range(m)]
                    else:  # D (odd) -> even: P_l = (2l + 1) Q_l - 2 c l Q_{l-1}
                        zero = [0] * n_c
                        p_ = [
                            [
                                (2 * l_ + 1) * (q_[l_] if l_ < m else zero)[j]
                                - (2 * l_ * (q_[l_ - 1] if l_ else zero)[j - 1] if j else 0)
                                for j in range(n_c)
                            ]
                            for l_ in range(m + 1)
                        ]
    return table


#: `_end_tables` for orders up to `MAX_ORDER` (a compile-time constant in the kernels).
_END_TABLE = _end_tables(MAX_ORDER)


@helper
def _nb_factor(m, eff, ws):  # pragma: no cover - compiled
    """End-constraint matrices of length `eff`, LU-factorised in ``ws``.

    ``ME[r, k]`` = ``D^r z^k`` and ``MO[r, k]`` = ``D^r (S z^k)`` at ``u = +eff/2``
    (``z = 1, S = 1``), from the integer tables of `_end_tables`: per entry a
    Horner polynomial in ``c`` times ``A^alpha B^beta`` (as accurate as running the
    recurrence on ``D`` numerically, and cheaper).
    """
    me, mo, piv_e, piv_o, _, _ = ws
    a, b, c = _nb_dparams(eff)
    top = _END_TABLE.shape[4] - 1
    for odd in range(2):
        mat = mo if odd else me
        scale = 1.0
        for r in range(m):
            for k in range(m):
                acc = _END_TABLE[m, odd, r, k, top]
                for j in range(top - 1, -1, -1):
                    acc = acc * c + _END_TABLE[m, odd, r, k, j]
                mat[r, k] = scale * acc
            # the next D multiplies by A from even data, by B from odd data
            scale *= a if (r % 2 == 0) != (odd == 1) else b
    _nb_lu(me, piv_e)
    _nb_lu(mo, piv_o)


@inline
def _nb_inverse_column(m, col, me, mo, piv_e, piv_o, xe, xo):  # pragma: no cover
    """Column `col` of the inverses of the factorised even and odd end-constraint matrices
    (`_nb_factor`, the workspace's arrays), left in ``xe``, ``xo``. The arrays are
    passed, not the workspace tuple (`_nb_phi`, once per distinct length; the
    per-segment path of `_coefficients_impl` writes it out, see there)."""
    for r in range(m):
        xe[r] = 1.0 if r == col else 0.0
        xo[r] = xe[r]
    _nb_lu_solve(me, piv_e, xe)
    _nb_lu_solve(mo, piv_o, xo)


@helper
def _nb_phi(m, eff, phi, ws):  # pragma: no cover - compiled
    """Fill ``phi`` (2m, 2m): scaled end data -> (E, O) coefficients, for length `eff`.

    Data order ``[D^0..D^{m-1} at u=-eff/2, D^0..D^{m-1} at u=+eff/2]``; output
    ``[E_0..E_{m-1}, O_0..O_{m-1}]``. The even/odd split makes two m x m systems.
    """
    _nb_factor(m, eff, ws)
    me, mo, piv_e, piv_o, xe, xo = ws
    for col in range(m):
        _nb_inverse_column(m, col, me, mo, piv_e, piv_o, xe, xo)
        sg = 1.0 if col % 2 == 0 else -1.0
        for i in range(m):
            phi[i, col] = 0.5 * xe[i] * sg
            phi[i, m + col] = 0.5 * xe[i]
            phi[m + i, col] = -0.5 * xo[i] * sg
            phi[m + i, m + col] = 0.5 * xo[i]


#: Distinct segment lengths whose end-constraint factorisations a kernel call keeps
#: (equal intervals that differ in the last bits, e.g. ``np.arange(n) * 0.1``,
#: have a handful of distinct values; random intervals miss every time).
_FACTOR_SLOTS = 64


@inline
def _coefficients_impl(m, big_m, theta, s, kd, out):  # pragma: no cover - compiled
    """(E, O) coefficients ``out`` (n, 2 big_m, nj) (zero-initialised) of every segment.

    ``kd`` (n+1, m, nj): real-time derivatives 0..m-1 at the knots. Segments
    with ``theta > pi`` use the form centred on the complementary arc, which
    sees the right end at ``psi = -phi/2``. The two ``m x m`` end-constraint matrices
    (even and odd data) are LU-factorised and inverted once per distinct length
    (exact float; the last ``_FACTOR_SLOTS`` distinct lengths are kept) and applied
    to every segment of that length as two small matrix products (equal intervals:
    one constant matrix, the paper's point).
    """
    n = theta.shape[0]
    nj = kd.shape[2]
    ws = _nb_workspace(m)
    me, mo, piv_e, piv_o, xe, xo = ws
    slots = min(_FACTOR_SLOTS, n)
    mm = m * m
    buf = np.empty(slots * (1 + 2 * mm) + 2 * m)  # one allocation for the cache
    keys = buf[0:slots]
    c_ie = buf[slots : slots * (1 + mm)].reshape((slots, m, m))  # inverse even matrix
    c_io = buf[slots * (1 + mm) : slots * (1 + 2 * mm)].reshape((slots, m, m))  # odd
    de = buf[slots * (1 + 2 * mm) : slots * (1 + 2 * mm) + m]
    do = buf[slots * (1 + 2 * mm) + m : slots * (1 + 2 * mm) + 2 * m]
    n_used = 0
    last = -1.0
    cur = 0
    for i in range(n):
        th = theta[i]
        back = th > math.pi
        eff = 2.0 * math.pi - th if back else th
        if eff != last:
            cur = -1
            for k in range(min(n_used, slots)):
                if keys[k] == eff:
                    cur = k
                    break
            if cur < 0:
                cur = n_used % slots
                n_used += 1
                _nb_factor(m, eff, ws)
                keys[cur] = eff
                for col in range(m):
                    # `_nb_inverse_column` written out: as an inlined call with array
                    # arguments it cost 40 % more instructions here (callgrind), once
                    # per column and segment with random intervals.
                    for r in range(m):
                        xe[r] = 1.0 if r == col else 0.0
                        xo[r] = xe[r]
                    _nb_lu_solve(me, piv_e, xe)
                    _nb_lu_solve(mo, piv_o, xo)
                    for r in range(m):
                        c_ie[cur, r, col] = xe[r]
                        c_io[cur, r, col] = xo[r]
            last = eff
        hh = eff / (2.0 * s[i])
        lo = i + 1 if back else i
        hi = i if back else i + 1
        for j in range(nj):
            f = 0.5
            for r in range(m):
                dl = kd[lo, r, j] * f
                dr = kd[hi, r, j] * f
                if r % 2:
                    de[r] = dr - dl
                    do[r] = dr + dl
                else:
                    de[r] = dr + dl
                    do[r] = dr - dl
                f *= hh
            for r in range(m):
                acc_e = 0.0
                acc_o = 0.0
                for k in range(m):
                    acc_e += c_ie[cur, r, k] * de[k]
                    acc_o += c_io[cur, r, k] * do[k]
                out[i, r, j] = acc_e
                out[i, big_m + r, j] = acc_o


@kernel("void(i8, i8, f8[::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1])")
def _nb_coefficients(m, big_m, theta, s, kd, out):  # pragma: no cover - compiled
    """`_coefficients_impl`, any order (the online window calls it from compiled code)."""
    _coefficients_impl(m, big_m, theta, s, kd, out)


@kernel("void(f8[::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1])")
def _nb_coefficients_m4(theta, s, kd, out):  # pragma: no cover - compiled
    _coefficients_impl(4, 4, theta, s, kd, out)


@kernel("void(f8[::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1])")
def _nb_coefficients_m3(theta, s, kd, out):  # pragma: no cover - compiled
    _coefficients_impl(3, 3, theta, s, kd, out)


#: `_coefficients_impl` with the order a compile-time constant (the small loops unroll;
#: the same operations, so the same bits as `_nb_coefficients`), compiled only when used.
_COEFFICIENTS_BY_ORDER = {4: _nb_coefficients_m4, 3: _nb_coefficients_m3}


#: Distinct segment lengths whose evaluation constants `_nb_setup` keeps.
_SETUP_SLOTS = 16


@kernel("void(f8[::1], f8[::1], f8[:, ::1], b1[::1])")
def _nb_setup(theta, s, par, back):  # pragma: no cover - compiled
    """Per-segment evaluation constants, ``par`` (7, n) and ``back`` (n,).

    Rows of `par`: ``half = theta/2``, ``inv_c = 1/sin^2(eff/4)``,
    ``inv_sh = +-1/sin(eff/2)`` (minus for back segments; `_nb_form`), ``rate = 2 s/eff``
    and ``A, B, c`` of ``D`` (`_nb_dparams`), with ``eff`` the length of the arc the
    form is centred on (`_effective`). Scalar code, once per segment (consecutive
    equal lengths reuse the constants): every entry depends only on its own
    segment's ``theta`` and ``s``, so blocks that are taken, concatenated or
    reloaded get the same bits. The last `_SETUP_SLOTS` distinct lengths are kept
    (nearly equal intervals alternate between a handful of floats).
    """
    n = theta.shape[0]
    last = -1.0
    inv_c = inv_sh = a = b = c = eff = 0.0
    bk = False
    keys = np.full(_SETUP_SLOTS, -1.0)
    vals = np.empty((_SETUP_SLOTS, 6))  # eff, inv_c, inv_sh, a, b, c
    backs = np.zeros(_SETUP_SLOTS, dtype=np.bool_)
    n_used = 0
    for i in range(n):
        th = theta[i]
        if th != last:
            hit = -1
            for k in range(min(n_used, _SETUP_SLOTS)):
                if keys[k] == th:
                    hit = k
                    break
            if hit >= 0:
                bk = backs[hit]
                eff, inv_c, inv_sh = vals[hit, 0], vals[hit, 1], vals[hit, 2]
                a, b, c = vals[hit, 3], vals[hit, 4], vals[hit, 5]
            else:
                bk, eff, inv_c, inv_sh = _nb_form(th)
                a, b, c = _nb_dparams(eff)
                slot = n_used % _SETUP_SLOTS
                n_used += 1
                keys[slot] = th
                backs[slot] = bk
                vals[slot, 0], vals[slot, 1], vals[slot, 2] = eff, inv_c, inv_sh
                vals[slot, 3], vals[slot, 4], vals[slot, 5] = a, b, c
            last = th
        back[i] = bk
        par[0, i] = 0.5 * th
        par[1, i] = inv_c
        par[2, i] = inv_sh
        par[3, i] = 2.0 * s[i] / eff
        par[4, i] = a
        par[5, i] = b
        par[6, i] = c


# sin x = x P(x^2) for |x| <= pi/4 + a few ulps, P of degree 6 (highest coefficient
# first): the minimax fit of sin(x)/x in relative error (a one-off Remez exchange in
# 50-digit mpmath, not part of the package), so sin is correct to about one ulp (Horner, like
# libm's 0.5-1 ulp; tests/test_trig.py checks it against mpmath) with two multiply-adds
# fewer than the Taylor series of the same accuracy. cos = sqrt(1 - sin^2) (no
# cancellation: sin^2 <= 1/2 there; about 1.5 ulp), cheaper than a second series.
_SIN_C = (
    1.589413637832711e-10,
    -2.5050705846484803e-08,
    2.755731329901569e-06,
    -0.00019841269828402131,
    0.008333333333320002,
    -0.16666666666666616,
    1.0,
)


@inline
def _nb_sincos(x):  # pragma: no cover - compiled
    """``(sin x, cos x)`` for ``|x| <= pi/4`` (the half angles of front segments)."""
    x2 = x * x
    sp = _SIN_C[0]
    for k in range(1, 7):
        sp = sp * x2 + _SIN_C[k]
    sx = x * sp
    return sx, math.sqrt(1.0 - sx * sx)


@inline
def _nb_form(th):  # pragma: no cover - compiled
    """``(back, eff, inv_c, inv_sh)`` of a segment of length `th` (see `_nb_zs`).

    Front segments (``th <= pi``) take ``sin``/``cos`` of ``th/4`` from `_nb_sincos`,
    the same function `_nb_zs` evaluates, and ``sin(th/2) = 2 sin(th/4) cos(th/4)``:
    so ``z = 1`` and ``S = +-1`` at the knots to an ulp. Back segments use libm.
    """
    back = th > math.pi
    if back:
        eff = 2.0 * math.pi - th
        sq = math.sin(0.25 * eff)
        return back, eff, 1.0 / (sq * sq), -1.0 / math.sin(0.5 * eff)
    sq, cq = _nb_sincos(0.25 * th)
    return back, th, 1.0 / (sq * sq), 1.0 / (2.0 * sq * cq)


@inline
def _nb_zs(u, back, inv_c, inv_sh):  # pragma: no cover - compiled
    """``z`` and ``S`` at centred angle `u`: one sine/cosine pair of ``u/2``.

    ``sin u = 2 sin(u/2) cos(u/2)``; the even variable is ``sin^2(u/2)`` (front)
    or ``cos^2(u/2)`` (back, centred on the complementary arc). Front segments
    have ``|u/2| <= pi/4``: the pair comes from `_nb_sincos` (no libm call); back
    segments (``|u/2|`` up to ``pi/2``) from libm.
    """
    if back:
        sh = math.sin(0.5 * u)
        ch = math.cos(0.5 * u)
        return ch * ch * inv_c, 2.0 * sh * ch * inv_sh
    sh, ch = _nb_sincos(0.5 * u)
    return sh * sh * inv_c, 2.0 * sh * ch * inv_sh


@kernel("void(f8[:, :, ::1], f8[:, ::1], i8, f8[:, :, :, ::1])")
def _nb_derivative_sets(c, par, max_r, out):  # pragma: no cover - compiled
    """``out[i, r]`` (2M+1, nj) = ``[E_0..E_M, O_0..O_{M-1}]`` of real-time derivative r.

    ``D`` is applied as in `_nb_apply_d` (same operations), on two rows of one
    scratch array (no array references swapped in the loop).
    """
    _derivative_sets_impl(c, par, max_r, out, np.empty((2, c.shape[1] + 1, c.shape[2])),
                          c.shape[1] // 2)


@inline
def _derivative_sets_impl(c, par, max_r, out, v, big_m):  # pragma: no cover - compiled
    """`_nb_derivative_sets` with its scratch `v` (2, 2M+1, nj) given: all joints at
    once in the innermost loops (contiguous rows), the operations of `_nb_apply_d`
    on each entry."""
    n = c.shape[0]
    nj = c.shape[2]
    width = 2 * big_m + 1
    size = width * nj  # a derivative's table, one contiguous run
    flat = out.reshape((n, out.shape[1], size))
    v_flat = v.reshape((2, size))
    for i in range(n):
        ai = par[4, i]
        bi = par[5, i]
        c2 = 2.0 * par[6, i]
        ri = par[3, i]
        for j in range(nj):
            v[0, big_m, j] = 0.0
        for k in range(big_m):
            for j in range(nj):
                v[0, k, j] = c[i, k, j]
                v[0, big_m + 1 + k, j] = c[i, big_m + k, j]
        f = 1.0
        cur = 0
        for r in range(max_r + 1):
            for e in range(size):
                flat[i, r, e] = v_flat[cur, e] * f
            if r < max_r:
                nxt = 1 - cur
                for k in range(big_m):  # odd part: A (k+1) E_{k+1}
                    g = ai * (k + 1.0)
                    for j in range(nj):
                        v[nxt, big_m + 1 + k, j] = g * v[cur, k + 1, j]
                for k in range(big_m + 1):  # even part: B[(2k+1) O_k - 2c k O_{k-1}]
                    g = 2.0 * k + 1.0
                    h = c2 * k
                    for j in range(nj):
                        qk = v[cur, big_m + 1 + k, j] if k < big_m else 0.0
                        prev = v[cur, big_m + k, j] if k > 0 else 0.0
                        v[nxt, k, j] = bi * (g * qk - h * prev)
                cur = nxt
                f *= ri
