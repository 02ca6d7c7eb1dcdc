"""Compiled kernels (numba) that build trigonometric segments: the (E, O) form's
variables and derivative operator, the end-constraint matrices and their solves, the
segments' evaluation constants, their Gram matrices and quadrature costs, and the
online window's compiled core (one call for a replacement's two segments).

The representation is described in :mod:`splinetraj.trig.block`. Every per-segment
result is a fixed sequence of IEEE operations on that segment's own data, so blocks
that are cut, taken or concatenated (with zero padding for mixed orders) evaluate bit
for bit as before. Kernels that call each other live in this file (numba's disk
cache is keyed per file); the evaluation kernels (``_eval_kernels``) inline only the
variable map `_nb_zs` from here and the locator of ``splinetraj._kernels``.
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import helper, inline, kernel
from .._kernels import _nb_spd_solve, _poly_state_impl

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


@helper
def _nb_nodes(th, glx, glw, u_w, zs, ss):  # pragma: no cover - compiled
    """Gauss-Legendre nodes on ``u in [0, th/2]``: weights (x2, symmetric half), z, S."""
    back, eff, inv_c, inv_sh = _nb_form(th)
    quarter = 0.25 * th
    for k in range(glx.shape[0]):
        zs[k], ss[k] = _nb_zs(quarter * (glx[k] + 1.0), back, inv_c, inv_sh)
        u_w[k] = 2.0 * quarter * glw[k]
    return eff


@kernel("void(f8[:, :, :, ::1], i8, f8[::1], f8[::1], f8[::1], f8[::1], f8[:, ::1])")
def _nb_cost(stack, r, theta, s, glx, glw, out):  # pragma: no cover - compiled
    """``out[i, j]`` = ``int (y^(r)(t))^2 dt`` over segment i (quadrature exact to rounding)."""
    n = stack.shape[0]
    big_m = (stack.shape[2] - 1) // 2
    nj = stack.shape[3]
    nn = glx.shape[0]
    w = np.empty(nn)
    zs = np.empty(nn)
    ss = np.empty(nn)
    last = -1.0
    for i in range(n):
        if theta[i] != last:
            _nb_nodes(theta[i], glx, glw, w, zs, ss)
            last = theta[i]
        for j in range(nj):
            acc = 0.0
            for k in range(nn):
                z = zs[k]
                e = stack[i, r, big_m, j]
                for kk in range(big_m - 1, -1, -1):
                    e = e * z + stack[i, r, kk, j]
                o = stack[i, r, 2 * big_m, j]
                for kk in range(big_m - 2, -1, -1):
                    o = o * z + stack[i, r, big_m + 1 + kk, j]
                o *= ss[k]
                acc += w[k] * (e * e + o * o)
            out[i, j] = acc / s[i]


@kernel("void(i8, i8, f8[::1], f8[::1], f8[::1], f8[:, :, ::1])")
def _nb_grams(m, p, theta, glx, glw, out):  # pragma: no cover - compiled
    """Dimensionless Gram matrices ``out[i]`` (2m, 2m) of ``D^p`` of the cardinal functions.

    Data ``x = [left, right]`` real-time derivatives times ``(eff/(2s))**r``;
    segment cost = ``(2s/eff)**(2p-1) * x @ out[i] @ x``.
    """
    n = theta.shape[0]
    size = 2 * m
    nn = glx.shape[0]
    ws = _nb_workspace(m)
    ss2 = size * size
    sq1 = (size + 1) * size
    buf = np.zeros(ss2 + 2 * sq1 + 4 * m + 2 + 3 * nn + 2 * size)  # one allocation
    phi = buf[0:ss2].reshape((size, size))
    o = ss2
    dmap = buf[o : o + sq1].reshape((size + 1, size))
    o += sq1
    cmap = buf[o : o + sq1].reshape((size + 1, size))
    o += sq1
    pp = buf[o : o + m + 1]
    o += m + 1
    qq = buf[o : o + m]
    o += m
    np_ = buf[o : o + m + 1]
    o += m + 1
    nq = buf[o : o + m]
    o += m
    w = buf[o : o + nn]
    o += nn
    zs = buf[o : o + nn]
    o += nn
    ss = buf[o : o + nn]
    o += nn
    ev = buf[o : o + size]
    o += size
    od = buf[o : o + size]
    last = -1.0
    for i in range(n):
        th = theta[i]
        if th == last:
            for a_ in range(size):
                for b_ in range(size):
                    out[i, a_, b_] = out[i - 1, a_, b_]
            continue
        last = th
        eff = _nb_nodes(th, glx, glw, w, zs, ss)
        back = th > math.pi
        _nb_phi(m, eff, phi, ws)
        a, b, c = _nb_dparams(eff)
        for col in range(size):
            for k in range(m + 1):
                pp[k] = 0.0
            for k in range(m):
                qq[k] = 0.0
            if col < m:
                pp[col] = 1.0
            else:
                qq[col - m] = 1.0
            for _ in range(p):
                _nb_apply_d(pp, qq, a, b, c, np_, nq)
                for k in range(m + 1):
                    pp[k] = np_[k]
                for k in range(m):
                    qq[k] = nq[k]
            for k in range(m + 1):
                dmap[k, col] = pp[k]
            for k in range(m):
                dmap[m + 1 + k, col] = qq[k]
        for rr in range(size + 1):
            for col in range(size):
                acc = 0.0
                for k in range(size):
                    acc += dmap[rr, k] * phi[k, col]
                # back segments take their data as [right, left]
                dst = (col + m) % size if back else col
                cmap[rr, dst] = acc
        for a_ in range(size):
            for b_ in range(size):
                out[i, a_, b_] = 0.0
        for k in range(nn):
            z = zs[k]
            for col in range(size):
                e = cmap[m, col]
                for kk in range(m - 1, -1, -1):
                    e = e * z + cmap[kk, col]
                o = cmap[2 * m, col]
                for kk in range(m - 2, -1, -1):
                    o = o * z + cmap[m + 1 + kk, col]
                ev[col] = e
                od[col] = o * ss[k]
            wk = w[k] / (0.5 * eff)
            for a_ in range(size):  # upper triangle (the matrix is symmetric)
                for b_ in range(a_, size):
                    out[i, a_, b_] += wk * (ev[a_] * ev[b_] + od[a_] * od[b_])
        for a_ in range(size):
            for b_ in range(a_ + 1, size):
                out[i, b_, a_] = out[i, a_, b_]


@kernel("void(f8[:, :, ::1], f8[:, ::1], i8, f8[:, :, :, ::1])")
def _nb_derivative_sets(c, par, max_r, out):  # pragma: no cover - compiled
    """``out[i, r]`` (2M+1, nj) = ``[E_0..E_M, O_0..O_{M-1}]`` of real-time derivative r.

    ``D`` is applied as in `_nb_apply_d` (same operations), on two rows of one
    scratch array (no array references swapped in the loop).
    """
    _derivative_sets_impl(c, par, max_r, out, np.empty((2, c.shape[1] + 1)))


@inline
def _derivative_sets_impl(c, par, max_r, out, v):  # pragma: no cover - compiled
    """`_nb_derivative_sets` with its scratch `v` (2, 2M+1) given."""
    n = c.shape[0]
    big_m = c.shape[1] // 2
    nj = c.shape[2]
    width = 2 * big_m + 1
    for i in range(n):
        ai = par[4, i]
        bi = par[5, i]
        c2 = 2.0 * par[6, i]
        ri = par[3, i]
        for j in range(nj):
            v[0, big_m] = 0.0
            for k in range(big_m):
                v[0, k] = c[i, k, j]
                v[0, big_m + 1 + k] = c[i, big_m + k, j]
            f = 1.0
            cur = 0
            for r in range(max_r + 1):
                for k in range(width):
                    out[i, r, k, j] = v[cur, k] * f
                if r < max_r:
                    nxt = 1 - cur
                    for k in range(big_m):  # odd part: A (k+1) E_{k+1}
                        v[nxt, big_m + 1 + k] = (ai * (k + 1.0)) * v[cur, k + 1]
                    prev = 0.0
                    for k in range(big_m + 1):  # even part: B[(2k+1) O_k - 2c k O_{k-1}]
                        qk = v[cur, big_m + 1 + k] if k < big_m else 0.0
                        v[nxt, k] = bi * ((2.0 * k + 1.0) * qk - c2 * k * prev)
                        prev = qk
                    cur = nxt
                    f *= ri


# ----------------------------------------------------------------------------
# The online window (replace_via_point, Replanner): two segments of order m over a
# window normalised by eq (7) on its own (theta_1 + theta_2 = 2 pi / m), or one
# segment for the final knot, built, solved and tabulated in one call.
# ----------------------------------------------------------------------------
@inline
def _series_at(series, theta, m, out, b1, b2):  # pragma: no cover - compiled
    """``out[e]`` = the Chebyshev series ``series[:, e]`` in ``x = 2 (theta /
    theta_w)**2 - 1`` (``theta_w = 2 pi / m``), all entries at once: Clenshaw's
    recurrence on four entries at a time in registers (independent chains; `b1`,
    `b2`: scratch, unused)."""
    tw = 2.0 * math.pi / m
    r = theta / tw
    x = 2.0 * r * r - 1.0
    x2 = 2.0 * x
    ne = out.shape[0]
    top = series.shape[0] - 1
    e = 0
    while e + 4 <= ne:
        u0 = u1 = u2 = u3 = 0.0  # b_{k+1}
        w0 = w1 = w2 = w3 = 0.0  # b_{k+2}
        for k in range(top, 0, -1):
            t0 = series[k, e] + x2 * u0 - w0
            t1 = series[k, e + 1] + x2 * u1 - w1
            t2 = series[k, e + 2] + x2 * u2 - w2
            t3 = series[k, e + 3] + x2 * u3 - w3
            w0, w1, w2, w3 = u0, u1, u2, u3
            u0, u1, u2, u3 = t0, t1, t2, t3
        out[e] = series[0, e] + x * u0 - w0
        out[e + 1] = series[0, e + 1] + x * u1 - w1
        out[e + 2] = series[0, e + 2] + x * u2 - w2
        out[e + 3] = series[0, e + 3] + x * u3 - w3
        e += 4
    while e < ne:
        u0 = 0.0
        w0 = 0.0
        for k in range(top, 0, -1):
            t0 = series[k, e] + x2 * u0 - w0
            w0 = u0
            u0 = t0
        out[e] = series[0, e] + x * u0 - w0
        e += 1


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
def _pair_solve(m, r1, r2, u1, u2, kd, a, b, p1, p2, sc):  # pragma: no cover - compiled
    """Derivatives 1..m-1 at the junction of two trigonometric segments, minimising
    the sum of their squared jerks ``u**-5 x^T G x`` (scaled data ``x_r = u**r y^(r)``,
    ``u = h/2``); written into ``kd[1, 1:]``.

    ``r1``, ``r2``: rows 1..m-1 (start derivatives) of the two Gram matrices. Segment
    1's free data are its end derivatives, whose rows follow by the reflection
    ``u -> -u`` that swaps the ends: ``G[m+a, c] = (-1)**(a + r_c) G[a, refl(c)]``.
    In real-time data the normal equations have entries ``G[a, b] u**(r_a + r_b - 5)``;
    Jacobi-scaled SPD elimination (no pivoting needed). Scratch: `a` (m-1, m-1),
    `b` (m-1, nj), `p1`, `p2` (2m-1: ``u**e`` for e = -5 .. 2m-6 at index e + 5), `sc`."""
    nu = m - 1
    nj = kd.shape[2]
    for i in range(nu):
        for j in range(nj):
            b[i, j] = 0.0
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
            a[i, k] = si * sk * r1[i, rk] * p1[ri + rk] + r2[i, rk] * p2[ri + rk]
        # segment 1 fixed data: start derivatives 0..m-1, then the knot position
        for k in range(m + 1):
            rk = k if k < m else 0
            sk = 1.0 if rk % 2 == 0 else -1.0
            w = si * sk * r1[i, m + k if k < m else 0] * p1[ri + rk]
            for j in range(nj):
                b[i, j] -= w * (kd[0, k, j] if k < m else kd[1, 0, j])
        # segment 2 fixed data: the knot position, then end derivatives 0..m-1
        for k in range(m + 1):
            rk = 0 if k == 0 else k - 1
            w = r2[i, 0 if k == 0 else m + k - 1] * p2[ri + rk]
            for j in range(nj):
                b[i, j] -= w * (kd[1, 0, j] if k == 0 else kd[2, k - 1, j])
    for i in range(nu):
        sc[i] = 1.0 / np.sqrt(a[i, i])
    for i in range(nu):
        for k in range(nu):
            a[i, k] *= sc[i] * sc[k]
        for j in range(nj):
            b[i, j] *= sc[i]
    _nb_spd_solve(a, b)
    for r in range(nu):
        for j in range(nj):
            kd[1, 1 + r, j] = b[r, j] * sc[r]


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
    data (2, m, nj), the derivative recursion (2, 2m+1); and the size."""
    ne = (m - 1) * 2 * m + 2 * m * m
    o_kd = N_CHEBYSHEV * ne
    o_val = o_kd + 3 * m * nj
    o_pair = o_val + 4 * ne
    o_end = o_pair + (m - 1) * (m - 1 + nj + 1) + 2 * (2 * m - 1)
    o_v = o_end + 2 * m * nj
    return o_kd, o_val, o_pair, o_end, o_v, o_v + 2 * (2 * m + 1)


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
    series = ws[0:o_kd].reshape((N_CHEBYSHEV, ne))
    kd = ws[o_kd:o_val].reshape((3, m, nj))
    vals = ws[o_val : o_val + 2 * ne].reshape((2, ne))
    b12 = ws[o_val + 2 * ne : o_pair].reshape((2, ne))
    o = o_pair
    pa = ws[o : o + nu * nu].reshape((nu, nu))
    o += nu * nu
    pb = ws[o : o + nu * nj].reshape((nu, nj))
    o += nu * nj
    psc = ws[o : o + nu]
    o += nu
    p1 = ws[o : o + 2 * m - 1]
    p2 = ws[o + 2 * m - 1 : o + 4 * m - 2]
    de = ws[o_end : o_end + m * nj].reshape((m, nj))
    do = ws[o_end + m * nj : o_v].reshape((m, nj))
    v = ws[o_v : o_v + 2 * (2 * m + 1)].reshape((2, 2 * m + 1))
    o_s, o_b, o_c, o_p, o_st, o_kdo, _ = window_layout(m, nj, n, r_max)
    theta = out[0:n]
    scale = out[o_s : o_s + n]
    breaks = out[o_b : o_b + n + 1]
    coef = out[o_c:o_p].reshape((n, size, nj))
    par = out[o_p:o_st].reshape((7, n))
    kdo = out[o_kdo : o_kdo + m * nj].reshape((m, nj))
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
        _series_at(series, theta[i], m, vals[i], b12[0], b12[1])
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
        _pair_solve(m, vals[0, 0:ng].reshape((nu, size)), vals[1, 0:ng].reshape((nu, size)),
                    0.5 * (t1 - t0), 0.5 * (t2 - t1), kd, pa, pb, p1, p2, psc)
    for i in range(n):
        ie = vals[i, ng : ng + m * m].reshape((m, m))
        io = vals[i, ng + m * m : ne].reshape((m, m))
        hh = theta[i] / (2.0 * s)
        f = 0.5
        for r in range(m):
            for j in range(nj):
                dl = kd[i, r, j] * f
                dr = kd[i + 1, r, j] * f
                if r % 2:
                    de[r, j] = dr - dl
                    do[r, j] = dr + dl
                else:
                    de[r, j] = dr + dl
                    do[r, j] = dr - dl
            f *= hh
        for r in range(m):
            for j in range(nj):
                acc_e = 0.0
                acc_o = 0.0
                for k in range(m):
                    acc_e += ie[r, k] * de[k, j]
                    acc_o += io[r, k] * do[k, j]
                coef[i, r, j] = acc_e
                coef[i, m + r, j] = acc_o
    if r_max >= 0:
        stack = out[o_st:o_kdo].reshape((n, r_max + 1, size + 1, nj))
        _derivative_sets_impl(coef, par, r_max, stack, v)
    for r in range(m):
        for j in range(nj):
            kdo[r, j] = kd[1, r, j]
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
