"""Trigonometric splines of order m (the paper's Definition 1, eqs 4-7).

A segment of order ``m`` on the normalised interval ``tau in [0, theta]`` is

``y(tau) = a_0 + sum_{k=1}^{m-1} (a_k cos k tau + b_k sin k tau) + a_m sin m (tau - gamma)``

with ``gamma = theta / 2`` (eq 6 for ``m`` constraints at each end); its ``2m``
coefficients are fixed by the derivatives ``0 .. m-1`` at both ends (Hermite
data). Normalised and real time are linked by one time scale ``s`` (rad/s):
``tau = s (t - t_i)``, so ``theta_i = s h_i`` and a real-time derivative of order
``r`` is ``s**r`` times the normalised one. The default ``s = n pi / (m T_tot)`` is
eq (7).

Representation
--------------
Raw coefficients in the basis of eq (5) are hopelessly ill-conditioned for short
normalised segments (the Hermite matrix has condition ~1e11 at ``theta = 0.1``
for ``m = 4``). We centre the segment, ``u = tau - theta/2 in [-theta/2, theta/2]``,
and split the space into its even part ``{cos k u, k < m}`` and its odd part
``{sin k u, 1 <= k <= m}``. With

``z = sin^2(u/2) / sin^2(theta/4)  in [0, 1]``  and  ``S = sin(u) / sin(theta/2)``

the even part is a polynomial ``E(z)`` of degree ``m - 1`` and the odd part is
``S O(z)`` with ``O`` of degree ``m - 1``: ``y = E(z) + S O(z)``. With the scaled
derivative ``D = (theta/2) d/du`` this behaves like polynomial Hermite
interpolation on ``[-1, 1]`` (``z ~ v**2``, ``S ~ v`` with ``v = 2u/theta``), which
is well conditioned, and ``D`` maps the form into itself (even degree <= m,
odd degree <= m - 1)::

    D E(z)    = S * A * E'(z)                          A = (theta/2) cot(theta/4)
    D S O(z)  = B * [(1 - 2 c z) O(z) + 2 z (1 - c z) O'(z)]
                                                      B = (theta/2) / sin(theta/2)
                                                      c = sin^2(theta/4)

so the coefficients of every derivative are precomputed once per block and
evaluation costs one sine/cosine pair of ``u/2`` and Horner's rule, for any
derivative. At the knots ``z = 1, S = +-1``, so the ``2m x 2m`` Hermite system
splits into two ``m x m`` systems (even and odd data).

Segments longer than ``pi`` use the same form centred on the complementary arc
(``u = pi``, length ``2 pi - theta``), where the two knots are close together on
the circle: ``z = cos^2(u/2) / cos^2(theta/4)``, ``S = -sin(u) / sin(theta/2)``.
This keeps the knot constraints accurate up to ``theta = 1.9 pi`` (order 4);
see :func:`theta_limits` and docs/trig.md for the measured accuracy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ._kernels import _find
from ._segments import SegmentBlock, readonly, register_block
from ._validation import as_choice, as_float_array, as_knots, as_times, check_finite
from .exceptions import IllConditionedError, InputError
from .trajectory import Trajectory

__all__ = [
    "TrigonometricBlock",
    "trig_segments",
    "trig_spline",
    "default_time_scale",
    "theta_limits",
    "MIN_ORDER",
    "MAX_ORDER",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Orders accepted by the producers (the accuracy table in docs/trig.md covers them).
MIN_ORDER = 2
MAX_ORDER = 6

TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------
# Compiled kernels (numba, like ``_kernels``): the derivative operator
# D = (theta/2) d/du on the (E, O) form, Hermite solves, evaluation, quadrature.
# Every per-segment result is a fixed sequence of IEEE operations on that
# segment's own data, so blocks that are cut, taken or concatenated (with zero
# padding for mixed orders) evaluate bit for bit as before.
# ----------------------------------------------------------------------------
@njit(cache=True, nogil=True, inline="always")
def _nb_dparams(eff):  # pragma: no cover - compiled
    """``A = (eff/2) cot(eff/4)``, ``B = (eff/2) / sin(eff/2)``, ``c = sin^2(eff/4)``."""
    q = 0.25 * eff
    sq = math.sin(q)
    return 2.0 * q * math.cos(q) / sq, 2.0 * q / math.sin(2.0 * q), sq * sq


@njit(cache=True, nogil=True, inline="always")
def _nb_apply_d(p, q, a, b, c, new_p, new_q):  # pragma: no cover - compiled
    """``D (E(z) + S O(z))``: even coefficients `p` (M+1), odd `q` (M) -> new_p, new_q."""
    big_m = q.shape[0]
    for k in range(big_m):
        new_q[k] = (a * (k + 1.0)) * p[k + 1]
    for k in range(big_m + 1):
        qk = q[k] if k < big_m else 0.0
        qk1 = q[k - 1] if k > 0 else 0.0
        new_p[k] = b * ((2.0 * k + 1.0) * qk - (2.0 * c) * k * qk1)


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True)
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


def _hermite_tables(max_order: int) -> FloatArray:
    """Integer coefficients of the Hermite matrices, ``(max_order + 1, 2, M, M, J)``.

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


#: `_hermite_tables` for orders up to `MAX_ORDER` (a compile-time constant in the kernels).
_HERMITE_TABLE = _hermite_tables(MAX_ORDER)


@njit(cache=True, nogil=True)
def _nb_factor(m, eff, ws):  # pragma: no cover - compiled
    """Hermite matrices of length `eff`, LU-factorised in ``ws``.

    ``ME[r, k]`` = ``D^r z^k`` and ``MO[r, k]`` = ``D^r (S z^k)`` at ``u = +eff/2``
    (``z = 1, S = 1``), from the integer tables of `_hermite_tables`: per entry a
    Horner polynomial in ``c`` times ``A^alpha B^beta`` (as accurate as running the
    recurrence on ``D`` numerically, and cheaper).
    """
    me, mo, piv_e, piv_o, _, _ = ws
    a, b, c = _nb_dparams(eff)
    top = _HERMITE_TABLE.shape[4] - 1
    for odd in range(2):
        mat = mo if odd else me
        scale = 1.0
        for r in range(m):
            for k in range(m):
                acc = _HERMITE_TABLE[m, odd, r, k, top]
                for j in range(top - 1, -1, -1):
                    acc = acc * c + _HERMITE_TABLE[m, odd, r, k, j]
                mat[r, k] = scale * acc
            # the next D multiplies by A from even data, by B from odd data
            scale *= a if (r % 2 == 0) != (odd == 1) else b
    _nb_lu(me, piv_e)
    _nb_lu(mo, piv_o)


@njit(cache=True, nogil=True, inline="always")
def _nb_inverse_column(m, col, me, mo, piv_e, piv_o, xe, xo):  # pragma: no cover
    """Column `col` of the inverses of the factorised even and odd Hermite matrices
    (`_nb_factor`, the workspace's arrays), left in ``xe``, ``xo``. The arrays are
    passed, not the workspace tuple (`_nb_phi`, once per distinct length; the
    per-segment path of `_hermite_impl` writes it out, see there)."""
    for r in range(m):
        xe[r] = 1.0 if r == col else 0.0
        xo[r] = xe[r]
    _nb_lu_solve(me, piv_e, xe)
    _nb_lu_solve(mo, piv_o, xo)


@njit(cache=True, nogil=True)
def _nb_phi(m, eff, phi, ws):  # pragma: no cover - compiled
    """Fill ``phi`` (2m, 2m): scaled Hermite data -> (E, O) coefficients, for length `eff`.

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


#: Distinct segment lengths whose Hermite factorisations a kernel call keeps
#: (equal intervals that differ in the last bits, e.g. ``np.arange(n) * 0.1``,
#: have a handful of distinct values; random intervals miss every time).
_FACTOR_SLOTS = 64


@njit(cache=True, nogil=True, inline="always")
def _hermite_impl(m, big_m, theta, s, kd, out):  # pragma: no cover - compiled
    """(E, O) coefficients ``out`` (n, 2 big_m, nj) (zero-initialised) of every segment.

    ``kd`` (n+1, m, nj): real-time derivatives 0..m-1 at the knots. Segments
    with ``theta > pi`` use the form centred on the complementary arc, which
    sees the right end at ``psi = -phi/2``. The two ``m x m`` Hermite matrices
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


@njit(cache=True, nogil=True)
def _nb_hermite(m, big_m, theta, s, kd, out):  # pragma: no cover - compiled
    """`_hermite_impl`, any order (the online window calls it from compiled code)."""
    _hermite_impl(m, big_m, theta, s, kd, out)


@njit(cache=True, nogil=True)
def _nb_hermite_m4(theta, s, kd, out):  # pragma: no cover - compiled
    _hermite_impl(4, 4, theta, s, kd, out)


@njit(cache=True, nogil=True)
def _nb_hermite_m3(theta, s, kd, out):  # pragma: no cover - compiled
    _hermite_impl(3, 3, theta, s, kd, out)


#: `_hermite_impl` with the order a compile-time constant (the small loops unroll;
#: the same operations, so the same bits as `_nb_hermite`), compiled only when used.
_HERMITE_BY_ORDER = {4: _nb_hermite_m4, 3: _nb_hermite_m3}


@njit(cache=True, nogil=True)
def _nb_derivative_sets(c, par, max_r, out):  # pragma: no cover - compiled
    """``out[i, r]`` (2M+1, nj) = ``[E_0..E_M, O_0..O_{M-1}]`` of real-time derivative r.

    ``D`` is applied as in `_nb_apply_d` (same operations), on two rows of one
    scratch array (no array references swapped in the loop).
    """
    n = c.shape[0]
    big_m = c.shape[1] // 2
    nj = c.shape[2]
    width = 2 * big_m + 1
    v = np.zeros((2, width))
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


#: Distinct segment lengths whose evaluation constants `_nb_setup` keeps.
_SETUP_SLOTS = 16


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True, inline="always")
def _gram_cost_impl(m, p, theta, s, kd, glx, glw, max_distinct, out):  # pragma: no cover
    """``out[j]`` = sum over segments of ``(2s/eff)**(2p-1) x^T Q(theta_i) x`` (exact cost).

    ``x`` = the segment's Hermite data (left, right knot; real-time derivatives
    0..m-1 times ``(eff/(2s))**r``) and ``Q`` its Gram matrix (`_nb_hessians`),
    computed once per distinct length. Returns False (and leaves `out` partial)
    when more than `max_distinct` distinct lengths occur: the caller then uses the
    per-segment quadrature instead.
    """
    n = theta.shape[0]
    nj = kd.shape[2]
    size = 2 * m
    keys = np.empty(max_distinct)
    grams = np.empty((max_distinct, size, size))
    one = np.empty(1)
    g1 = np.empty((1, size, size))
    n_used = 0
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
            cur = -1
            for k in range(n_used):
                if keys[k] == th:
                    cur = k
                    break
            if cur < 0:
                if n_used == max_distinct:
                    return False
                one[0] = th
                _nb_hessians(m, p, one, glx, glw, g1)
                cur = n_used
                keys[cur] = th
                for a_ in range(size):
                    for b_ in range(size):
                        grams[cur, a_, b_] = g1[0, a_, b_]
                n_used += 1
            last = th
        for j in range(nj):
            f = 1.0
            for r in range(m):
                x[r] = kd[i, r, j] * f
                x[m + r] = kd[i + 1, r, j] * f
                f *= hh
            out[j] += w * _nb_quadratic_form(grams, cur, x, size)
    return True


@njit(cache=True, nogil=True)
def _nb_gram_cost(m, p, theta, s, kd, glx, glw, max_distinct, out):  # pragma: no cover
    """`_gram_cost_impl`, any order."""
    return _gram_cost_impl(m, p, theta, s, kd, glx, glw, max_distinct, out)


@njit(cache=True, nogil=True)
def _nb_gram_cost_m4(p, theta, s, kd, glx, glw, max_distinct, out):  # pragma: no cover
    return _gram_cost_impl(4, p, theta, s, kd, glx, glw, max_distinct, out)


@njit(cache=True, nogil=True)
def _nb_gram_cost_m3(p, theta, s, kd, glx, glw, max_distinct, out):  # pragma: no cover
    return _gram_cost_impl(3, p, theta, s, kd, glx, glw, max_distinct, out)


def _gram_cost(
    m: int, p: int, theta: FloatArray, s: FloatArray, kd: FloatArray, glx: FloatArray,
    glw: FloatArray, max_distinct: int, out: FloatArray,
) -> bool:
    """`_gram_cost_impl` (arguments there), order-specialised for m = 4 and 3."""
    if m == 4:
        return bool(_nb_gram_cost_m4(p, theta, s, kd, glx, glw, max_distinct, out))
    if m == 3:
        return bool(_nb_gram_cost_m3(p, theta, s, kd, glx, glw, max_distinct, out))
    return bool(_nb_gram_cost(m, p, theta, s, kd, glx, glw, max_distinct, out))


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


@njit(cache=True, nogil=True, inline="always")
def _nb_sincos(x):  # pragma: no cover - compiled
    """``(sin x, cos x)`` for ``|x| <= pi/4`` (the half angles of front segments)."""
    x2 = x * x
    sp = _SIN_C[0]
    for k in range(1, 7):
        sp = sp * x2 + _SIN_C[k]
    sx = x * sp
    return sx, math.sqrt(1.0 - sx * sx)


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True, inline="always")
def _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, j0):  # pragma: no cover
    """`_nb_point`'s Horner chains for joints ``j0 .. j0+3``, in registers (the same
    operations as the one-joint loop, so every joint gets the same bits)."""
    e0 = stack[i, r, top, j0]
    e1 = stack[i, r, top, j0 + 1]
    e2 = stack[i, r, top, j0 + 2]
    e3 = stack[i, r, top, j0 + 3]
    o0 = stack[i, r, 2 * big_m, j0]
    o1 = stack[i, r, 2 * big_m, j0 + 1]
    o2 = stack[i, r, 2 * big_m, j0 + 2]
    o3 = stack[i, r, 2 * big_m, j0 + 3]
    for kk in range(top - 1, big_m - 2, -1):  # E's top terms (O has degree M-1)
        e0 = e0 * z + stack[i, r, kk, j0]
        e1 = e1 * z + stack[i, r, kk, j0 + 1]
        e2 = e2 * z + stack[i, r, kk, j0 + 2]
        e3 = e3 * z + stack[i, r, kk, j0 + 3]
    for kk in range(big_m - 2, -1, -1):  # both chains: a constant trip count
        e0 = e0 * z + stack[i, r, kk, j0]
        e1 = e1 * z + stack[i, r, kk, j0 + 1]
        e2 = e2 * z + stack[i, r, kk, j0 + 2]
        e3 = e3 * z + stack[i, r, kk, j0 + 3]
        ko = big_m + 1 + kk
        o0 = o0 * z + stack[i, r, ko, j0]
        o1 = o1 * z + stack[i, r, ko, j0 + 1]
        o2 = o2 * z + stack[i, r, ko, j0 + 2]
        o3 = o3 * z + stack[i, r, ko, j0 + 3]
    out[d, k, j0] = e0 + sv * o0
    out[d, k, j0 + 1] = e1 + sv * o1
    out[d, k, j0 + 2] = e2 + sv * o2
    out[d, k, j0 + 3] = e3 + sv * o3


@njit(cache=True, nogil=True, inline="always")
def _nb_horner1(stack, i, r, top, big_m, z, sv, out, d, k, j):  # pragma: no cover
    """`_nb_horner4` for one joint (the same operations)."""
    e0 = stack[i, r, top, j]
    o0 = stack[i, r, 2 * big_m, j]
    for kk in range(top - 1, big_m - 2, -1):
        e0 = e0 * z + stack[i, r, kk, j]
    for kk in range(big_m - 2, -1, -1):
        e0 = e0 * z + stack[i, r, kk, j]
        o0 = o0 * z + stack[i, r, big_m + 1 + kk, j]
    out[d, k, j] = e0 + sv * o0


@njit(cache=True, nogil=True, inline="always")
def _nb_point(stack, s, par, back, i, x, derivs, out, k, big_m):  # pragma: no cover
    """``out[d, k, :]`` = derivative ``derivs[d]`` of segment i at local time x.

    ``y^(r) = E_r(z) + S O_r(z)`` by Horner's rule, E from degree M-1 for the
    position (its E_M is zero) and from M otherwise. The joints' chains are
    independent and interleaved: four at a time in registers (`_nb_horner4`; the
    last group overlaps the previous one when ``nj % 4 != 0``, recomputing the same
    values), fewer than four joints one at a time (`_nb_horner1`, also in registers).
    ``big_m`` is ``(stack.shape[2] - 1) // 2``, passed so that callers can make it a
    constant.
    """
    nj = stack.shape[3]
    z, sv = _nb_zs(s[i] * x - par[0, i], back[i], par[1, i], par[2, i])
    for d in range(derivs.shape[0]):
        r = derivs[d]
        top = big_m - 1 if r == 0 else big_m
        if nj >= 4:
            for j0 in range(0, nj - 3, 4):
                _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, j0)
            if nj % 4:
                _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, nj - 4)
            continue
        for j in range(nj):
            _nb_horner1(stack, i, r, top, big_m, z, sv, out, d, k, j)


@njit(cache=True, nogil=True, inline="always")
def _evaluate_impl(stack, s, par, back, seg, x, derivs, out, big_m):  # pragma: no cover
    for k in range(x.shape[0]):
        _nb_point(stack, s, par, back, seg[k], x[k], derivs, out, k, big_m)


@njit(cache=True, nogil=True)
def _nb_evaluate(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover - compiled
    """``out[d, k, j]`` = derivative ``derivs[d]`` of segment ``seg[k]`` at local time x[k]."""
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, (stack.shape[2] - 1) // 2)


@njit(cache=True, nogil=True)
def _nb_evaluate_m4(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, 4)


@njit(cache=True, nogil=True)
def _nb_evaluate_m3(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, 3)


@njit(cache=True, nogil=True, inline="always")
def _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, big_m):  # pragma: no cover
    n_seg = breaks.shape[0] - 1
    t0 = breaks[0]
    tn = breaks[n_seg]
    nj = stack.shape[3]
    i = 0
    if derivs.shape[0] == 1 and nj < 4:
        # One derivative of a few joints (e.g. a single joint's position): the same
        # operations as `_nb_point`, with the derivative's degree hoisted out of the loop.
        r = derivs[0]
        top = big_m - 1 if r == 0 else big_m
        for k in range(t.shape[0]):
            tk = t[k]
            if not (tk >= t0 and tk <= tn):
                return k
            i = _find(breaks, n_seg, tk, i)
            z, sv = _nb_zs(s[i] * (tk - breaks[i]) - par[0, i], back[i], par[1, i], par[2, i])
            for j in range(nj):
                _nb_horner1(stack, i, r, top, big_m, z, sv, out, 0, k, j)
        return -1
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        _nb_point(stack, s, par, back, i, tk - breaks[i], derivs, out, k, big_m)
    return -1


@njit(cache=True, nogil=True)
def _nb_evaluate_times(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    """Locate and evaluate in one pass (block holds the whole trajectory, in order).

    Returns the index of the first time outside the domain (or NaN), else -1.
    """
    big_m = (stack.shape[2] - 1) // 2
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, big_m)


@njit(cache=True, nogil=True)
def _nb_evaluate_times_m4(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, 4)


@njit(cache=True, nogil=True)
def _nb_evaluate_times_m3(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, 3)


#: Evaluation kernels with ``M`` (blocks' highest order) a compile-time constant for
#: M = 4 and 3 (the Horner loops unroll; the same operations, so the same bits),
#: compiled only when used: (evaluate, evaluate_times) per M.
_EVALUATE_BY_ORDER = {
    4: (_nb_evaluate_m4, _nb_evaluate_times_m4),
    3: (_nb_evaluate_m3, _nb_evaluate_times_m3),
}


@njit(cache=True, nogil=True)
def _nb_state(stack, s, par, back, i, x, max_r):  # pragma: no cover - compiled
    """Derivatives 0..max_r of segment i at local time x: (max_r + 1, nj), C-contiguous."""
    nj = stack.shape[3]
    out = np.empty((max_r + 1, 1, nj))
    big_m = (stack.shape[2] - 1) // 2
    _nb_point(stack, s, par, back, i, x, np.arange(max_r + 1), out, 0, big_m)
    return out.reshape((max_r + 1, nj))


@njit(cache=True, nogil=True)
def _nb_state_at(breaks, stack, s, par, back, tk, max_r):  # pragma: no cover - compiled
    """`_nb_state` at trajectory time tk; (0, nj) when tk is outside the domain."""
    n_seg = breaks.shape[0] - 1
    if not (tk >= breaks[0] and tk <= breaks[n_seg]):
        return np.empty((0, stack.shape[3]))
    i = _find(breaks, n_seg, tk, 0)
    return _nb_state(stack, s, par, back, i, tk - breaks[i], max_r)


@njit(cache=True, nogil=True)
def _nb_nodes(th, glx, glw, u_w, zs, ss):  # pragma: no cover - compiled
    """Gauss-Legendre nodes on ``u in [0, th/2]``: weights (x2, symmetric half), z, S."""
    back, eff, inv_c, inv_sh = _nb_form(th)
    quarter = 0.25 * th
    for k in range(glx.shape[0]):
        zs[k], ss[k] = _nb_zs(quarter * (glx[k] + 1.0), back, inv_c, inv_sh)
        u_w[k] = 2.0 * quarter * glw[k]
    return eff


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def _nb_hessians(m, p, theta, glx, glw, out):  # pragma: no cover - compiled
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


def _effective(theta: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Length of the arc the representation is centred on, and which segments are "back".

    For ``theta <= pi`` the (E, O) form is centred on the segment's midpoint; for
    ``theta > pi`` on the midpoint of the complementary arc ``u = pi`` (length
    ``phi = 2 pi - theta``), where the two knots are close together on the circle:
    there the Hermite problem is the well-conditioned short one of length ``phi``
    and the segment's interior is an extrapolation (intrinsically large values
    when ``phi`` is small). With ``psi = u - pi``: ``z = cos^2(u/2) / cos^2(theta/4)``,
    ``S = -sin(u) / sin(theta/2)``.
    """
    back = theta > math.pi
    return np.where(back, TWO_PI - theta, theta), back


def _hermite_coefficients(
    m: int, theta: FloatArray, scale: FloatArray, kd: FloatArray
) -> FloatArray:
    """(E, O) coefficients (n, 2m, nj) of segments with Hermite data ``kd`` (n+1, m, nj)."""
    out = np.empty((theta.shape[0], 2 * m, kd.shape[2]))  # the kernel writes every entry
    kd = np.ascontiguousarray(kd)
    fast = _HERMITE_BY_ORDER.get(m)
    if fast is not None:
        fast(theta, scale, kd, out)
    else:
        _nb_hermite(m, m, theta, scale, kd, out)
    return out


def _quadrature_size(m: int, theta: float) -> int:
    """Gauss-Legendre nodes on ``u in [0, theta/2]`` for integrands of degree 2m in u.

    The integrand is an entire function with frequency <= 2m on an interval of
    half-length theta/4; this many nodes make the rule exact to rounding
    (checked in the tests against a rule three times larger).
    """
    return m + 6 + int(math.ceil(2.5 * theta))


@lru_cache(maxsize=64)
def _gauss_legendre(n: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return readonly(x), readonly(w)


def _batch_hessians(m: int, p: int, theta: FloatArray) -> FloatArray:
    """Dimensionless segment Gram matrices (n, 2m, 2m), see `_nb_hessians`."""
    glx, glw = _gauss_legendre(_quadrature_size(m, float(theta.max())))
    out = np.empty((theta.shape[0], 2 * m, 2 * m))
    _nb_hessians(m, p, np.ascontiguousarray(theta), glx, glw, out)
    return out


@lru_cache(maxsize=256)
def _unit_hessian(m: int, p: int, theta: float) -> FloatArray:
    """`_batch_hessians` for one length, cached (equal intervals: one matrix)."""
    return readonly(_batch_hessians(m, p, np.array([theta]))[0])


def theta_limits(order: int) -> tuple[float, float]:
    """The range of normalised segment lengths accepted for `order`.

    Above the upper limit the knot constraints are no longer reproduced to
    ``ACCURACY`` relative to the data (measured, see docs/trig.md) and the
    producers raise :class:`~splinetraj.exceptions.IllConditionedError`; at and
    above ``2 pi`` the segment does not exist (InputError).

    Examples
    --------
    >>> lo, hi = theta_limits(4)
    >>> lo, round(hi, 3)
    (0.0, 5.969)
    """
    return 0.0, _THETA_MAX[order]


#: Relative accuracy promised for the knot constraints (docs/trig.md has the table).
ACCURACY = 1e-9

#: Largest normalised segment length with measured accuracy <= ACCURACY, per order.
_THETA_MAX = {2: 6.2, 3: 6.1, 4: 1.9 * math.pi, 5: 5.2, 6: 4.0}


# ----------------------------------------------------------------------------
# The segment block
# ----------------------------------------------------------------------------
@register_block
class TrigonometricBlock(SegmentBlock):
    """Trigonometric segments of order ``m_i`` (Definition 1), each with its own scale.

    Parameters
    ----------
    theta : (n_segments,) array
        Normalised length of each segment, radians, in ``(0, 2 pi)``.
    time_scale : (n_segments,) array
        ``s_i`` in rad/s: ``tau = s_i * x`` for local time ``x`` (seconds).
    order : (n_segments,) int array
        Order ``m_i`` of each segment (``2 m_i`` coefficients).
    coefficients : (n_segments, 2 M, n_joints) array
        The (E, O) form (module docstring) of each segment, ``M >= max(order)``:
        ``[E_0 .. E_{M-1}, O_0 .. O_{M-1}]`` in the position unit, zero-padded
        above each segment's own order. Segments with ``theta > pi`` use the
        form centred on the complementary arc.

    Notes
    -----
    The block never uses the segment's end time: a segment evaluates from its
    start, its ``theta`` and ``s`` only, so cutting it short changes nothing.
    Coefficients of every derivative are computed once (lazily) per block.
    """

    kind = "trigonometric"
    __slots__ = (
        "_theta", "_s", "_order", "_c", "_big_m",
        "_par", "_back",
        "_stack_cache",
    )

    def __init__(
        self, theta: ArrayLike, time_scale: ArrayLike, order: ArrayLike, coefficients: ArrayLike
    ) -> None:
        th = np.asarray(theta, dtype=np.float64)
        s = np.asarray(time_scale, dtype=np.float64)
        o = np.asarray(order, dtype=np.intp)
        c = np.asarray(coefficients, dtype=np.float64)
        if c.ndim != 3 or c.shape[1] % 2 or c.shape[1] < 2:
            raise ValueError(f"coefficients must be (n_segments, 2M, n_joints); got {c.shape}")
        n = c.shape[0]
        if th.shape != (n,) or s.shape != (n,) or o.shape != (n,):
            raise ValueError("theta, time_scale and order need one entry per segment")
        big_m = c.shape[1] // 2
        if n and (o.min() < 1 or o.max() > big_m):
            raise ValueError(f"orders must lie in 1..{big_m}")
        if n and not (np.all(th > 0) and np.all(th < TWO_PI) and np.all(s > 0)):
            raise ValueError("theta must lie in (0, 2 pi) and time_scale be > 0")
        self._setup(th.copy(), s.copy(), o.copy(), c.copy())

    @classmethod
    def _trusted(
        cls, theta: FloatArray, time_scale: FloatArray, order: NDArray[np.intp], c: FloatArray
    ) -> TrigonometricBlock:
        """Build from arrays already validated (and owned, or read-only) by a producer."""
        obj = cls.__new__(cls)
        obj._setup(theta, time_scale, order, c)
        return obj

    @classmethod
    def _from_kernel(
        cls,
        theta: FloatArray,
        time_scale: FloatArray,
        order: NDArray[np.intp],
        c: FloatArray,
        par: FloatArray,
        back: NDArray[np.bool_],
    ) -> TrigonometricBlock:
        """`_trusted` with the evaluation constants already computed by `_nb_setup`
        (the online window computes them in the same kernel call as the coefficients)."""
        for arr in (theta, time_scale, c):  # fresh C-contiguous arrays of the producer
            arr.setflags(write=False)
        obj = cls.__new__(cls)
        obj._theta = theta
        obj._s = time_scale
        obj._order = readonly(order) if order.flags.writeable else order
        obj._c = c
        obj._big_m = c.shape[1] // 2
        obj._set_params(par, back)
        return obj

    def _setup(
        self, th: FloatArray, s: FloatArray, o: NDArray[np.intp], c: FloatArray
    ) -> None:
        self._theta = readonly(th)
        self._s = readonly(s)
        self._order = readonly(o)
        self._c = readonly(c)
        self._big_m = c.shape[1] // 2
        n = th.shape[0]
        par = np.empty((7, n))
        back = np.empty(n, dtype=np.bool_)
        _nb_setup(self._theta, self._s, par, back)
        self._set_params(par, back)

    def _set_params(self, par: FloatArray, back: NDArray[np.bool_]) -> None:
        self._par = par  # (7, n): half, inv_c, inv_sh, rate, A, B, c (see `_nb_setup`)
        self._back = back
        self._stack_cache: FloatArray | None = None

    # ------------------------------------------------------------ properties
    @property
    def n_segments(self) -> int:
        return self._c.shape[0]

    @property
    def n_joints(self) -> int:
        return self._c.shape[2]

    @property
    def theta(self) -> FloatArray:
        """Normalised segment lengths (rad), read-only."""
        return self._theta

    @property
    def time_scale(self) -> FloatArray:
        """Time scale ``s_i`` of each segment (rad/s), read-only."""
        return self._s

    @property
    def order(self) -> NDArray[np.intp]:
        """Order ``m_i`` of each segment, read-only."""
        return self._order

    @property
    def coefficients(self) -> FloatArray:
        """(n_segments, 2M, n_joints) (E, O) coefficients, read-only."""
        return self._c

    # ------------------------------------------------------------ derivatives
    def _stack(self, max_derivative: int) -> FloatArray:
        """(n, R+1, 2M+1, nj): ``[E_0..E_M, O_0..O_{M-1}]`` of real-time derivatives 0..R.

        Computed once per block (lazily, for the highest derivative asked so far).
        """
        got = self._stack_cache
        if got is not None and got.shape[1] > max_derivative:
            return got
        r_max = max(max_derivative, 3)
        out = np.empty((self.n_segments, r_max + 1, 2 * self._big_m + 1, self.n_joints))
        _nb_derivative_sets(self._c, self._par, r_max, out)
        out = readonly(out)
        self._stack_cache = out  # benign race: same value
        return out

    def evaluate(
        self, seg: IntArray, x: FloatArray, derivatives: Sequence[int]
    ) -> list[FloatArray]:
        derivs = np.asarray(derivatives, dtype=np.intp)
        stack = self._stack(int(derivs.max()) if derivs.size else 0)
        out = np.empty((derivs.size, x.shape[0], self.n_joints))
        kernel = _EVALUATE_BY_ORDER.get(self._big_m, (_nb_evaluate,))[0]
        kernel(
            stack, self._s, self._par, self._back,
            np.ascontiguousarray(seg, dtype=np.intp), np.ascontiguousarray(x, dtype=np.float64),
            derivs, out,
        )
        return list(out)

    def evaluate_times(
        self, breaks: FloatArray, t: FloatArray, derivatives: Sequence[int]
    ) -> tuple[list[FloatArray], int]:
        derivs = np.asarray(derivatives, dtype=np.intp)
        stack = self._stack(int(derivs.max()) if derivs.size else 0)
        out = np.empty((derivs.size, t.shape[0], self.n_joints))
        kernel = _EVALUATE_BY_ORDER.get(self._big_m, (None, _nb_evaluate_times))[1]
        bad = kernel(
            breaks, stack, self._s, self._par, self._back,
            np.ascontiguousarray(t, dtype=np.float64), derivs, out,
        )
        return list(out), int(bad)

    def state_at(self, breaks: FloatArray, t: float, max_derivative: int) -> FloatArray:
        stack = self._stack_cache
        if stack is None or stack.shape[1] <= max_derivative:
            stack = self._stack(max_derivative)
        return _nb_state_at(
            breaks, stack, self._s, self._par, self._back, t,
            max_derivative,
        )

    def derivative_bound(self, rows: IntArray, derivative: int) -> FloatArray:
        """Upper bound of ``|derivative|`` over each segment `rows`, (len(rows), nj).

        On a segment ``y^(r) = E(z) + S O(z)`` with ``0 <= z <= 1``, ``|S| <= 1``
        (front segments) or ``1 <= z <= 1/cos^2(theta/4)``, ``|S| <= 1/|sin(theta/2)|``
        (back segments, `_nb_zs`), so ``sum |E_k| z_max^k + S_max sum |O_k| z_max^k``
        bounds it; the factor ``1 + 1e-12`` covers the rounding of these sums.
        """
        rows = np.asarray(rows, dtype=np.intp)
        big_m = self._big_m
        c = self._stack(derivative)[rows, derivative]  # (k, 2M+1, nj)
        back = self._back[rows]
        z_max = np.where(back, self._par[1, rows], 1.0)
        s_max = np.where(back, np.abs(self._par[2, rows]), 1.0)
        powers = z_max[:, None] ** np.arange(big_m + 1)
        even = (np.abs(c[:, : big_m + 1]) * powers[:, :, None]).sum(axis=1)
        odd = (np.abs(c[:, big_m + 1 :]) * powers[:, :big_m, None]).sum(axis=1)
        return (even + s_max[:, None] * odd) * (1.0 + 1e-12)

    def state(self, seg: int, x: float, max_derivative: int) -> FloatArray:
        stack = self._stack_cache
        if stack is None or stack.shape[1] <= max_derivative:
            stack = self._stack(max_derivative)
        return _nb_state(
            stack, self._s, self._par, self._back, seg, x,
            max_derivative,
        )

    # ------------------------------------------------------------ structure
    def scale_time(self, factor: float) -> TrigonometricBlock:
        return TrigonometricBlock._trusted(
            self._theta, self._s / float(factor), self._order, self._c
        )

    def take(self, indices: Sequence[int] | IntArray) -> TrigonometricBlock:
        idx = np.asarray(indices, dtype=np.intp)
        return TrigonometricBlock._trusted(
            self._theta[idx], self._s[idx], self._order[idx], self._c[idx]
        )

    @classmethod
    def concatenate(cls, blocks: Sequence[SegmentBlock]) -> TrigonometricBlock:
        trig = [b for b in blocks if isinstance(b, TrigonometricBlock)]
        if len(trig) != len(blocks) or not trig:
            raise TypeError("TrigonometricBlock.concatenate takes trigonometric blocks only")
        big_m = max(b._big_m for b in trig)
        parts = []
        for b in trig:
            c = b._c
            if b._big_m < big_m:
                pad = np.zeros((c.shape[0], 2 * big_m, c.shape[2]))
                pad[:, : b._big_m] = c[:, : b._big_m]
                pad[:, big_m : big_m + b._big_m] = c[:, b._big_m :]
                c = pad
            parts.append(c)
        return cls(
            np.concatenate([b._theta for b in trig]),
            np.concatenate([b._s for b in trig]),
            np.concatenate([b._order for b in trig]),
            np.concatenate(parts, axis=0),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "theta": self._theta.tolist(),
            "time_scale": self._s.tolist(),
            "order": self._order.tolist(),
            "coefficients": self._c.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrigonometricBlock:
        return cls(
            np.array(data["theta"], dtype=np.float64),
            np.array(data["time_scale"], dtype=np.float64),
            np.array(data["order"], dtype=np.intp),
            np.array(data["coefficients"], dtype=np.float64),
        )

    def cost(self, p: int) -> FloatArray:
        """Exact ``int (y^(p)(t))^2 dt`` over every segment, (n_segments, n_joints).

        Gauss-Legendre quadrature exact to rounding for these integrands
        (trigonometric polynomials of degree <= 2m on each segment).
        """
        stack = self._stack(p)
        out = np.empty((self.n_segments, self.n_joints))
        if self.n_segments:
            glx, glw = _gauss_legendre(_quadrature_size(self._big_m, float(self._theta.max())))
            _nb_cost(stack, p, self._theta, self._s, glx, glw, out)
        return out


# ----------------------------------------------------------------------------
# Producers
# ----------------------------------------------------------------------------
def default_time_scale(times: ArrayLike, order: int = 4) -> float:
    """Eq (7): ``s = n pi / (m T_tot)`` rad/s, so that equal intervals get ``theta = pi/m``.

    Examples
    --------
    >>> round(default_time_scale([0, 2, 4, 6, 8], 4), 6)  # Example I: pi/8 rad/s
    0.392699
    """
    t = as_times(times, "times")
    m = _as_order(order, "order")
    return _default_scale(t, m)


def _default_scale(t: FloatArray, m: int) -> float:
    n = t.size - 1
    return n * math.pi / (m * float(t[-1] - t[0]))


def _as_order(value: Any, name: str = "order") -> int:
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or not MIN_ORDER <= int(value) <= MAX_ORDER):
        raise InputError(f"`{name}` must be an integer in {MIN_ORDER}..{MAX_ORDER}; got {value!r}")
    return int(value)


def _as_time_scale(value: Any) -> float | None:
    if value is None:
        return None
    arr = as_float_array(value, "time_scale")
    if arr.ndim != 0 or not np.isfinite(arr) or float(arr) <= 0:
        raise InputError(f"`time_scale` must be a finite scalar > 0 (rad/s); got {value!r}")
    return float(arr)


def _check_theta(theta: FloatArray, m: int, s: float) -> None:
    """Raise for segments that do not exist or cannot be computed accurately."""
    bad = ~(theta < TWO_PI) | ~(theta > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"segment {i} has normalised length theta={float(theta[i])!r} rad outside (0, 2 pi) "
            f"(time_scale={s!r} rad/s, interval {float(theta[i]) / s!r} s); choose a smaller "
            "`time_scale`"
        )
    limit = _THETA_MAX[m]
    bad = theta > limit
    if bad.any():
        i = int(np.argmax(bad))
        raise IllConditionedError(
            f"segment {i} has normalised length theta={float(theta[i]):.6g} rad > {limit:.6g}: "
            f"an order-{m} segment this close to 2 pi cannot reproduce its knot constraints to "
            f"{ACCURACY:g} relative (docs/trig.md); choose a smaller `time_scale` "
            f"(now {s!r} rad/s) or add a knot inside interval {i}"
        )


def _build_block(h: FloatArray, kd: FloatArray, m: int, s: float) -> TrigonometricBlock:
    """Segments of order m from Hermite data ``kd`` (n+1, m, nj) on intervals ``h``."""
    theta = s * h
    _check_theta(theta, m, s)
    n = h.size
    scale = np.full(n, s)
    coeffs = _hermite_coefficients(m, theta, scale, kd)
    return TrigonometricBlock._trusted(theta, scale, _order_array(n, m), coeffs)


@lru_cache(maxsize=64)
def _order_array(n: int, m: int) -> NDArray[np.intp]:
    """Read-only ``full(n, m)`` (blocks never write their order array)."""
    return readonly(np.full(n, m, dtype=np.intp))


#: Largest number of distinct segment lengths for which `_exact_cost` uses the Gram
#: form (one Gram matrix per distinct length, ~2 us each); beyond it, or beyond one
#: per 8 segments, per-segment quadrature (~0.3 us per segment) is cheaper.
_GRAM_DISTINCT = 64


@njit(cache=True, nogil=True)
def _nb_count_distinct(theta, limit):  # pragma: no cover - compiled
    """Number of distinct values in `theta`, or ``limit + 1`` as soon as it exceeds `limit`."""
    keys = np.empty(limit + 1)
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


def _exact_cost(block: TrigonometricBlock, kd: FloatArray, m: int, p: int) -> FloatArray:
    """Exact ``int (q^(p))^2 dt`` per joint (n_joints,) of `block`, built by
    `_build_block` from the Hermite data ``kd`` (n+1, m, nj) with order m.

    Equal (or nearly equal: a few distinct floats, at most one per 8 segments and
    64 in all) lengths: the quadratic form ``x^T Q(theta) x`` of the Gram matrix the
    optimiser uses, one ``Q`` per distinct length; otherwise Gauss-Legendre
    quadrature of every segment (both exact to rounding for these trigonometric
    polynomials).
    """
    th = block._theta
    limit = min(_GRAM_DISTINCT, max(1, th.shape[0] // 8))
    if _nb_count_distinct(th, limit) <= limit:
        out = np.empty(kd.shape[2])
        glx, glw = _gauss_legendre(_quadrature_size(m, float(th.max())))
        if _gram_cost(m, p, th, block._s, np.ascontiguousarray(kd), glx, glw, limit, out):
            return out
    return block.cost(p).sum(axis=0)


def _trajectory(
    t: FloatArray, block: TrigonometricBlock, m: int, scalar: bool, info: dict[str, Any]
) -> Trajectory:
    return Trajectory._trusted(
        t,  # validated by as_times, which returns a fresh array
        block,
        method=f"trig{m}",
        info=info,
        scalar_joint=scalar,
    )


def trig_segments(
    times: ArrayLike,
    knot_derivatives: ArrayLike,
    order: int = 4,
    *,
    time_scale: float | None = None,
) -> Trajectory:
    """Trigonometric segments of order `order` through given Hermite data (Definition 1).

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times, seconds.
    knot_derivatives : (n_knots, order, n_joints) or (n_knots, order) array_like
        Derivative ``r = 0 .. order-1`` at each knot in real-time units
        (position / s**r): position, velocity, acceleration, jerk, ... The 2-D
        form is one joint (results drop the joint axis).
    order : int
        ``m`` in 2..6; the result is C^(m-1).
    time_scale : float, optional
        ``s`` in rad/s (``theta_i = s h_i``). Default eq (7): ``n pi / (m T_tot)``.

    Returns
    -------
    Trajectory
        ``method`` ``f"trig{order}"``; ``info`` holds ``'producer'``
        (``'trig_segments'``), ``'knot_derivatives'`` (n_knots, order, n_joints) and
        ``'time_scale'`` (rad/s).

    Raises
    ------
    InputError
        Bad times, shapes, non-finite values, an order outside 2..6, a
        non-positive `time_scale`, or a segment with ``theta_i >= 2 pi``.
    IllConditionedError
        A segment longer than :func:`theta_limits` allows (too close to ``2 pi``
        to reproduce its constraints to 1e-9), naming the segment and theta.

    Notes
    -----
    Each segment is eq (5) on ``[0, theta_i]`` with ``gamma_i = theta_i/2`` (eq 6),
    fixed by its ``2m`` end constraints (decoupled per segment). With equal
    intervals all segments share one constant ``2m x 2m`` matrix, computed once.

    Examples
    --------
    >>> import numpy as np
    >>> kd = np.zeros((3, 4)); kd[:, 0] = [0.0, 1.0, 0.0]  # rest at every knot
    >>> traj = trig_segments([0.0, 1.0, 2.0], kd, order=4)
    >>> traj
    Trajectory(method='trig4', n_joints=1, n_segments=2, t=[0, 2] s)
    >>> [round(float(v), 12) for v in traj.evaluate([0.0, 1.0, 2.0])]
    [0.0, 1.0, 0.0]
    >>> round(float(traj.evaluate(1.0, derivative=1)), 12)
    0.0
    """
    t = as_times(times, "times")
    m = _as_order(order)
    kd = as_float_array(knot_derivatives, "knot_derivatives")
    scalar = kd.ndim == 2
    if scalar:
        kd = kd[:, :, None]
    if kd.ndim != 3 or kd.shape[0] != t.size or kd.shape[1] != m or kd.shape[2] < 1:
        raise InputError(
            f"`knot_derivatives` must have shape ({t.size}, {m}, n_joints) or ({t.size}, {m}) "
            f"(knots, derivatives 0..{m - 1}[, joints]); got shape {np.shape(knot_derivatives)}"
        )
    check_finite(kd, "knot_derivatives")
    s = _as_time_scale(time_scale)
    if s is None:
        s = _default_scale(t, m)
    block = _build_block(np.diff(t), kd, m, s)
    info = {"producer": "trig_segments", "knot_derivatives": kd.copy(), "time_scale": s}
    return _trajectory(t, block, m, scalar, info)


#: Default of ``trig_spline(optimize_with=...)`` (measured choice: docs/trig.md).
DEFAULT_OPTIMIZE_WITH = "equal"


def trig_spline(
    times: ArrayLike,
    positions: ArrayLike,
    order: int = 4,
    derivatives: str | ArrayLike = "min_jerk",
    *,
    optimize_with: str = DEFAULT_OPTIMIZE_WITH,
    start_derivatives: ArrayLike | None = None,
    end_derivatives: ArrayLike | None = None,
    optimize_order: int | None = None,
    time_scale: float | None = None,
) -> Trajectory:
    """Trigonometric spline of order `order` through via points (paper Section 2.3).

    Position and derivatives ``1 .. order-1`` are continuous (order 4: jerk
    too). The knot derivatives are either given or chosen to minimise an
    objective in closed form (:func:`~splinetraj.knots.min_jerk_derivatives`).

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times, seconds.
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Knot positions (radians or degrees; results in the same unit).
    order : int
        ``m`` in 2..6 (3 and 4 are the paper's).
    derivatives : {'min_jerk', 'min_acceleration'} or array_like
        An objective (minimum integral of squared jerk / acceleration), or the
        values of derivatives ``1 .. order-1`` at every knot, shape
        (n_knots, order-1, n_joints) (or (n_knots, order-1) for 1-D positions),
        real-time units (position / s**r).
    optimize_with : {'equal', 'actual'}
        Intervals used in the optimisation: ``'equal'`` treats every interval as
        ``T_tot / n`` (the paper's recommendation, Examples II and IV) and builds
        on the real intervals with those real-time derivative values;
        ``'actual'`` optimises the real spline (Example III). Default
        ``'equal'``: on the paper's examples it gives the smaller overshoot
        (docs/trig.md has the measurements), while ``'actual'`` gives the smaller
        jerk integral.
    start_derivatives, end_derivatives : (order-1,) or (order-1, n_joints) array_like, optional
        Derivatives ``1 .. order-1`` at ``t_0`` and ``t_n`` (per joint if 2-D).
        Default zeros (rest to rest). Only with an objective.
    optimize_order : int, optional
        Order of the spline whose optimum supplies the knot derivatives
        (``>= order``; default `order`). ``order=3, optimize_order=4`` is the
        paper's procedure (Section 3): velocities and accelerations of the
        order-4 minimum-jerk spline used on order-3 segments; the extra end
        derivatives of the order-4 problem are zero.
    time_scale : float, optional
        ``s`` in rad/s; default eq (7) ``n pi / (m T_tot)`` for each order used.

    Returns
    -------
    Trajectory
        ``method`` ``f"trig{order}"``. ``info``: ``'producer'`` (``'trig_spline'``),
        ``'options'`` (JSON-able keyword arguments to re-plan with new times),
        ``'knot_derivatives'`` (n_knots, order, n_joints), ``'cost'`` (n_joints,):
        the exact objective of the returned trajectory (squared jerk when the
        derivatives were given), ``'objective'`` and ``'time_scale'`` (rad/s).

    Raises
    ------
    InputError
        Bad times, positions, derivative arrays, options; end derivatives
        together with given derivatives; ``optimize_order < order``; a segment with
        ``theta >= 2 pi``.
    IllConditionedError
        A segment too close to ``2 pi`` for its order (names the segment and theta).

    Notes
    -----
    Definition 1, eqs (4)-(7) of the paper: each segment is fixed by the
    derivatives ``0 .. m-1`` at its two knots, so segments are independent once
    the knot values are known; eq (7) normalises the intervals.

    Examples
    --------
    >>> traj = trig_spline([0, 2, 4, 6, 8], [120, 60, 80, 120, 0])  # Example I, degrees
    >>> traj
    Trajectory(method='trig4', n_joints=1, n_segments=4, t=[0, 8] s)
    >>> [round(float(v), 9) for v in traj.evaluate([0.0, 2.0, 8.0])]
    [120.0, 60.0, 0.0]
    >>> [round(float(v), 9) for v in traj.state(8.0)]  # rest at the end
    [0.0, 0.0, 0.0, 0.0]
    """
    from .knots import OBJECTIVES, OPTIMIZE_WITH, _solve

    t = as_times(times, "times")
    q, scalar = as_knots(positions, t.size, "positions")
    nj = q.shape[1]
    m = _as_order(order)
    mode = as_choice(optimize_with, "optimize_with", OPTIMIZE_WITH)
    s_given = _as_time_scale(time_scale)
    s = _default_scale(t, m) if s_given is None else s_given
    options: dict[str, Any] = {"order": m, "optimize_with": mode, "time_scale": s_given}
    if isinstance(derivatives, str):
        objective = as_choice(derivatives, "derivatives", tuple(OBJECTIVES))
        mo = m if optimize_order is None else _as_order(optimize_order, "optimize_order")
        if mo < m:
            raise InputError(f"`optimize_order` must be >= `order`={m}; got {optimize_order!r}")
        ends = []
        for name, val in (("start_derivatives", start_derivatives),
                          ("end_derivatives", end_derivatives)):
            ends.append(_as_end_derivatives(val, name, m, mo, nj))
        end_values = np.zeros((2, mo, nj))  # ends pinned, interior free
        end_values[0, 1:], end_values[1, 1:] = ends
        p = OBJECTIVES[objective]
        kd_opt, cost, block = _solve(t, q, mo, p, mode, None, end_values, s_given, m)
        kd = kd_opt if mo == m else np.array(kd_opt[:, :m])  # kd_opt is fresh
        options.update(
            derivatives=objective, optimize_order=mo,
            start_derivatives=ends[0][: m - 1].tolist(), end_derivatives=ends[1][: m - 1].tolist(),
        )
    else:
        objective = "min_jerk"
        for name, val in (("start_derivatives", start_derivatives),
                          ("end_derivatives", end_derivatives),
                          ("optimize_order", optimize_order)):
            if val is not None:
                raise InputError(
                    f"`{name}` applies only to an objective; the given `derivatives` array "
                    "already holds every knot's values"
                )
        given = as_float_array(derivatives, "derivatives")
        if given.ndim == 2 and scalar:
            given = given[:, :, None]
        if given.shape != (t.size, m - 1, nj):
            want = f"({t.size}, {m - 1}, {nj})" + (f" or ({t.size}, {m - 1})" if scalar else "")
            raise InputError(
                f"`derivatives` must be 'min_jerk', 'min_acceleration' or an array of shape "
                f"{want} (knots, derivatives 1..{m - 1}, joints); got shape {given.shape}"
            )
        check_finite(given, "derivatives")
        kd = np.concatenate([q[:, None, :], given], axis=1)
        block = cost = None
        options.update(derivatives=given.tolist(), optimize_order=None,
                       start_derivatives=None, end_derivatives=None)
    if block is None:
        block = _build_block(np.diff(t), kd, m, s)
    if cost is None:
        cost = _exact_cost(block, kd, m, OBJECTIVES[objective])
    info = {
        "producer": "trig_spline",
        "options": options,
        "knot_derivatives": kd,
        "cost": cost,
        "objective": objective,
        "time_scale": s,
    }
    return _trajectory(t, block, m, scalar, info)


def _as_end_derivatives(value: Any, name: str, m: int, mo: int, nj: int) -> FloatArray:
    """Validate end derivatives ``1..m-1`` -> (mo - 1, nj), zeros above order m - 1."""
    out = np.zeros((mo - 1, nj))
    if value is None:
        return out
    v = as_float_array(value, name)
    if v.ndim == 1:
        v = np.repeat(v[:, None], nj, axis=1)
    if v.shape != (m - 1, nj):
        raise InputError(
            f"`{name}` must have shape ({m - 1},) or ({m - 1}, {nj}) (derivatives 1..{m - 1}"
            f"[, joints]); got shape {np.shape(value)}"
        )
    check_finite(v, name)
    out[: m - 1] = v
    return out
