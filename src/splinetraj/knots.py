"""Choosing the knot derivatives of a trigonometric spline in closed form.

The objective (integral of squared jerk or squared acceleration over the whole
motion) is a quadratic form in the Hermite data of the segments, and each
segment couples only its two knots, so the optimum is one symmetric positive
definite block-tridiagonal solve: a banded LDLᵀ (`._banded.spd_band_solve`,
checked against LAPACK's ``dpbsv``, which it replaces for speed) in O(n) time and
memory for all joints at once.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ._banded import spd_band_solve
from ._validation import as_choice, as_float_array, as_knots, as_times, check_finite
from .exceptions import IllConditionedError, InputError
from .trig import (
    TWO_PI,
    _as_order,
    _as_time_scale,
    _batch_hessians,
    _build_block,
    _check_theta,
    _default_scale,
    _effective,
    _exact_cost,
    _nb_quadratic_form,
    _unit_hessian,
)

__all__ = ["min_jerk_derivatives", "OBJECTIVES", "OPTIMIZE_WITH"]

FloatArray = NDArray[np.float64]

#: Objectives and the derivative order whose square is integrated.
OBJECTIVES = {"min_jerk": 3, "min_acceleration": 2}

#: Intervals used in the optimisation.
OPTIMIZE_WITH = ("equal", "actual")


def min_jerk_derivatives(
    times: ArrayLike,
    positions: ArrayLike,
    order: int = 4,
    *,
    objective: str = "min_jerk",
    optimize_with: str = "equal",
    fixed: tuple[ArrayLike, ArrayLike] | None = None,
    time_scale: float | None = None,
    build_order: int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Knot derivatives of the order-`order` trigonometric spline minimising the objective.

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times, seconds.
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Knot positions (always pinned).
    order : int
        Order ``m`` (2..6) of the spline being optimised.
    objective : {'min_jerk', 'min_acceleration'}
        Minimise ``int q'''(t)^2 dt`` or ``int q''(t)^2 dt`` over ``[t_0, t_n]``.
    optimize_with : {'equal', 'actual'}
        ``'actual'``: the segments of the optimisation have the real intervals
        ``h_i`` (the paper's Example III). ``'equal'``: every interval is taken
        as ``T_tot / n`` during the optimisation only (Examples II and IV); the
        resulting real-time derivative values are meant for segments on the real
        intervals.
    fixed : (mask, values), optional
        Two arrays shaped like the result, (n_knots, order, n_joints) (or
        (n_knots, order) for all joints alike): where `mask` is true the derivative
        is pinned to `values` (real-time units). Column 0 (positions) is always
        pinned to `positions`. Default: rest-to-rest, i.e. derivatives
        ``1 .. order-1`` zero at both ends, interior free.
    time_scale : float, optional
        ``s`` in rad/s for the optimisation's segments and for the reported cost.
        Default eq (7) for each order.
    build_order : int, optional
        Order of the spline these derivatives are for (``<= order``; default
        `order`); only the reported `cost` depends on it.

    Returns
    -------
    knot_derivatives : (n_knots, order, n_joints) ndarray
        Derivatives ``0 .. order-1`` at each knot, real-time units.
    cost : (n_joints,) ndarray
        The objective, exact to rounding (position**2 / s**(2p-1) with p = 3
        for jerk, 2 for acceleration), of the order-`build_order` spline built
        on the real `times` from these derivatives (what
        :func:`~splinetraj.trig_spline` returns). With ``optimize_with='actual'``
        and ``build_order == order`` it is the minimum itself.

    Raises
    ------
    InputError
        Bad times, positions, options or `fixed` arrays (shape, non-finite pinned
        values), or a segment with ``theta >= 2 pi``.
    IllConditionedError
        A segment too close to ``2 pi`` (see :func:`~splinetraj.trig.theta_limits`).

    Notes
    -----
    Per segment the objective is ``rate**(2p-1) x_i^T Q(theta_i) x_i`` where
    ``x_i`` holds the scaled Hermite data of its two knots and ``Q`` is the
    exact Gram matrix of ``D^p`` of the segment's cardinal functions (Gauss-Legendre
    quadrature exact to rounding for these trigonometric polynomials; one
    cached matrix for equal intervals). Summing over segments gives a block
    tridiagonal SPD system (blocks of size ``order - 1`` per knot, pinned rows
    replaced by identities), solved by a banded LDL^T for all joints at once;
    equal intervals with only the ends pinned (the default) by a block-Toeplitz
    factorisation that is frozen once it has converged (docs/trig.md).
    The paper (Section 2.3, ref. 6) states that this optimum has a closed form;
    this is it.

    Examples
    --------
    >>> kd, cost = min_jerk_derivatives([0, 2, 4, 6, 8], [120, 60, 80, 120, 0])
    >>> kd.shape, cost.shape
    ((5, 4, 1), (1,))
    >>> kd[0, :, 0].tolist()  # rest-to-rest start
    [120.0, 0.0, 0.0, 0.0]
    """
    t = as_times(times, "times")
    q, _ = as_knots(positions, t.size, "positions")
    m = _as_order(order)
    p = OBJECTIVES[as_choice(objective, "objective", tuple(OBJECTIVES))]
    mode = as_choice(optimize_with, "optimize_with", OPTIMIZE_WITH)
    s_given = _as_time_scale(time_scale)
    mb = m if build_order is None else _as_order(build_order, "build_order")
    if mb > m:
        raise InputError(f"`build_order` must be <= `order`={m}; got {build_order!r}")
    mask, values = _as_fixed(fixed, t.size, m, q.shape[1])
    kd, cost, _ = _solve(t, q, m, p, mode, mask, values, s_given, mb)
    kd.setflags(write=False)
    cost.setflags(write=False)
    return kd, cost


def _solve(
    t: FloatArray,
    q: FloatArray,
    m: int,
    p: int,
    mode: str,
    mask: NDArray[np.bool_] | None,
    values: FloatArray,
    s_given: float | None,
    mb: int,
) -> tuple[FloatArray, FloatArray, Any]:
    """Validated core of `min_jerk_derivatives` (`mask`, `values`: see `_optimal_derivatives`).

    Returns ``(knot_derivatives, cost, block)`` where `block` is the order-`mb`
    TrigonometricBlock on the real times when it had to be built for the cost
    (None when the optimised problem is the built one and its cost is exact).
    """
    h = np.diff(t)
    s = _default_scale(t, m) if s_given is None else s_given
    h_opt: FloatArray | float = float(t[-1] - t[0]) / h.size if mode == "equal" else h
    kd, cost = _optimal_derivatives(h_opt, s, m, p, mask, values, q)
    s_build = _default_scale(t, mb) if s_given is None else s_given
    block = None
    if not (mb == m and s_build == s and bool(np.all(h_opt == h))):
        kd_b = kd[:, :mb]
        block = _build_block(h, kd_b, mb, s_build)
        cost = _exact_cost(block, kd_b, mb, p)
    return kd, cost, block


def _as_fixed(
    fixed: tuple[ArrayLike, ArrayLike] | None, n_knots: int, m: int, nj: int
) -> tuple[NDArray[np.bool_] | None, FloatArray]:
    """Validate `fixed` -> (mask, values), both (n_knots, m, nj), mask[:, 0] true; or
    (None, end values (2, m, nj)) for the usual pattern (ends pinned, interior free)."""
    shape = (n_knots, m, nj)
    if fixed is None:
        return None, np.zeros((2, m, nj))
    if not isinstance(fixed, (tuple, list)) or len(fixed) != 2:
        raise InputError(f"`fixed` must be a pair (mask, values); got {type(fixed).__name__}")
    mask_in = np.asarray(fixed[0])
    if mask_in.dtype != bool:
        raise InputError(f"`fixed[0]` (mask) must be a boolean array; got dtype {mask_in.dtype}")
    vals_in = as_float_array(fixed[1], "fixed[1]")
    out = []
    for name, arr in (("fixed[0]", mask_in), ("fixed[1]", vals_in)):
        if arr.shape == shape[:2]:
            arr = np.repeat(arr[:, :, None], nj, axis=2)
        if arr.shape != shape:
            raise InputError(
                f"`{name}` must have shape {shape} or {shape[:2]} (knots, derivatives 0..{m - 1}"
                f"[, joints]); got shape {arr.shape}"
            )
        out.append(arr)
    mask = out[0].astype(bool)  # a copy
    mask[:, 0] = True
    values = np.where(mask, out[1], 0.0)
    check_finite(values, "fixed[1]")
    if n_knots >= 2 and _ends_pinned_only(mask):
        return None, np.ascontiguousarray(values[[0, -1]])
    return mask, values


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True)
def _nb_toeplitz_m4(q, pos, ends, tau, out, cost):  # pragma: no cover - compiled
    return _toeplitz_impl(q, pos, ends, tau, out, cost, 4)


@njit(cache=True, nogil=True)
def _nb_toeplitz_m3(q, pos, ends, tau, out, cost):  # pragma: no cover - compiled
    return _toeplitz_impl(q, pos, ends, tau, out, cost, 3)


@njit(cache=True, nogil=True)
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


def _ends_pinned_only(mask: NDArray[np.bool_]) -> bool:
    """True for the usual pattern: every derivative pinned at both ends, none inside."""
    return bool(mask[0].all() and mask[-1].all() and not mask[1:-1, 1:].any())


def _expand_ends(ends: FloatArray, nk: int) -> tuple[NDArray[np.bool_], FloatArray]:
    """The usual pattern as full arrays: (mask, values), both (nk, m, nj)."""
    m, nj = ends.shape[1], ends.shape[2]
    mask = np.zeros((nk, m, nj), dtype=bool)
    mask[:, 0] = True
    mask[0] = mask[-1] = True
    values = np.zeros((nk, m, nj))
    values[0], values[-1] = ends[0], ends[1]
    return mask, values


def _groups(mask: NDArray[np.bool_]) -> list[NDArray[np.intp]]:
    """Joints sharing one pinning pattern (usually all of them)."""
    nj = mask.shape[2]
    if bool(np.all(mask == mask[:, :, :1])):
        return [np.arange(nj)]
    seen: dict[bytes, list[int]] = {}
    for j in range(nj):
        seen.setdefault(np.ascontiguousarray(mask[:, :, j]).tobytes(), []).append(j)
    return [np.array(v, dtype=np.intp) for v in seen.values()]


def _optimal_derivatives(
    h: FloatArray | float,
    s: float,
    m: int,
    p: int,
    mask: NDArray[np.bool_] | None,
    values: FloatArray,
    q: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Solve the banded SPD system. Returns (knot_derivatives (n+1, m, nj), cost (nj,)).

    ``h`` (n,) intervals, or one float for n equal ones. ``q`` (n+1, nj) positions.
    ``mask`` (n+1, m, nj) with ``values`` the same shape (column 0 ignored): the
    pinned derivatives; or ``mask=None``, the usual pattern (ends fully pinned,
    interior free) with ``values`` (2, m, nj) the data of the first and last knot.
    Unknowns: derivatives 1..m-1 of every knot (b = m-1 per knot, pinned ones as
    identity rows), scaled by a per-knot time unit so that the matrix is O(1).
    Equal intervals with the usual pattern take the block-Toeplitz solver
    (`_toeplitz_solve`).
    """
    nk = q.shape[0]
    n = nk - 1
    nj = values.shape[2]
    b = m - 1
    if isinstance(h, np.ndarray) and n >= 1 and bool(np.all(h == h[0])):
        h = float(h[0])
    if isinstance(h, float) and mask is None and n >= 2:
        theta0 = s * h
        _check_theta(np.array([theta0]), m, s)
        eff0 = TWO_PI - theta0 if theta0 > math.pi else theta0  # `_effective`
        tau0 = eff0 / (2.0 * s)
        qhat0 = np.asarray(_unit_hessian(m, p, theta0))
        out = np.empty((nk, m, nj))
        cost = np.empty(nj)
        if _toeplitz_solve(qhat0, q, values, tau0, out, cost) >= 0:
            return out, (1.0 / tau0) ** (2 * p - 1) * cost
    h_arr = np.full(n, h) if isinstance(h, float) else np.asarray(h)
    theta = s * h_arr
    _check_theta(theta, m, s)
    eff, _ = _effective(theta)
    hh = eff / (2.0 * s)  # scaled-derivative unit of each segment (s)
    uniform = bool(np.all(theta == theta[0]))
    powers = np.arange(m)
    if mask is None:
        mask, values = _expand_ends(values, nk)
    values[:, 0] = q
    if uniform:
        tau = np.full(nk, hh[0])
        qhat = np.asarray(_unit_hessian(m, p, float(theta[0])))[None]
        lam = np.ones((1, 2 * m))  # one row/weight for all segments (qhat has one too)
        weight = np.ones(1)
        ref = 1.0 / float(hh[0])
    else:  # per-knot unit: geometric mean of the adjacent segments' units
        tau = np.empty(nk)
        tau[0], tau[-1] = hh[0], hh[-1]
        tau[1:-1] = np.sqrt(hh[:-1] * hh[1:])
        qhat = _batch_hessians(m, p, theta)
        lam = np.concatenate(
            [(hh / tau[:-1])[:, None] ** powers, (hh / tau[1:])[:, None] ** powers], axis=1
        )
        log_rate = -np.log(hh)
        ref = math.exp(float(log_rate.mean()))
        weight = np.exp((2 * p - 1) * (log_rate - math.log(ref)))
    unit = np.empty((nk, m))  # tau_k**r by repeated products
    unit[:, 0] = 1.0
    for r in range(1, m):
        np.multiply(unit[:, r - 1], tau, out=unit[:, r])
    x_known = values * unit[:, :, None]  # scaled pinned data
    out = np.empty((nk, m, nj))
    cost = np.empty(nj)
    for joints in _groups(mask):
        pinned = np.ascontiguousarray(mask[:, :, joints[0]])
        xk = np.ascontiguousarray(x_known[:, :, joints])
        ab = np.zeros((nk * b, 2 * b))
        rhs = np.zeros((nk * b, joints.size))
        if uniform:
            _nb_band_uniform(qhat[0], pinned, xk, ab, rhs)
        else:
            _nb_band(qhat, lam, weight, pinned, xk, ab, rhs)
        info = spd_band_solve(ab, rhs)  # compiled LDL^T (_banded.py: why not dpbsv)
        if info != 0:  # pragma: no cover - SPD for any valid input
            raise IllConditionedError(
                f"the knot-derivative system is not numerically positive definite (pivot of "
                f"row {info - 1} of {ab.shape[0]} not positive)"
            )
        sol = rhs
        cj = np.empty(nj)
        _nb_finish(qhat, lam, weight, sol, xk, pinned, unit, values, joints, out, cj)
        cost[joints] = ref ** (2 * p - 1) * cj[joints]
    return out, cost
