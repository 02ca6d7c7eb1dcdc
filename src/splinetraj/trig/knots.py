"""Choosing the knot derivatives of a trigonometric spline in closed form.

The objective (integral of squared jerk or squared acceleration over the whole
motion) is a quadratic form in the end data of the segments, and each
segment couples only its two knots, so the optimum is one symmetric positive
definite block-tridiagonal solve: a banded LDLᵀ (`splinetraj._banded.spd_band_solve`,
checked against LAPACK's ``dpbsv``, which it replaces for speed) in O(n) time and
memory for all joints at once.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._banded import spd_band_solve
from .._validation import (
    as_choice,
    as_float_array,
    as_joint_names,
    as_knots,
    as_order,
    as_time_scale,
    as_times,
    as_unit,
    check_finite,
)
from ..exceptions import IllConditionedError, InputError
from ._kernels import MAX_ORDER, MIN_ORDER
from ._knot_kernels import (
    _nb_band,
    _nb_band_uniform,
    _nb_distinct,
    _nb_finish,
    _toeplitz_solve,
    gram_cost,
)
from .block import (
    TWO_PI,
    TrigonometricBlock,
    _effective,
    _segment_grams,
    _unit_gram,
    build_block,
    check_theta,
    default_scale,
    theta_limits,
)

__all__ = ["min_jerk_derivatives", "OBJECTIVES", "OPTIMIZE_WITH", "exact_cost"]

FloatArray = NDArray[np.float64]

#: Objectives and the derivative order whose square is integrated.
OBJECTIVES = {"min_jerk": 3, "min_acceleration": 2}

#: Intervals used in the optimisation.
OPTIMIZE_WITH = ("equal", "actual")

#: Default intervals of the optimisation: the actual ones, i.e. the true minimum of the
#: objective for the spline that is built (measured choice, docs/trig.md: on uneven
#: intervals "equal" raised peak acceleration above twice the clamped cubic's in 20-91 %
#: of random cases, "actual" never above 1.5 times; "actual" overshoots more).
DEFAULT_OPTIMIZE_WITH = "actual"


def min_jerk_derivatives(
    times: ArrayLike,
    positions: ArrayLike,
    order: int = 4,
    *,
    objective: str = "min_jerk",
    optimize_with: str = DEFAULT_OPTIMIZE_WITH,
    fixed: tuple[ArrayLike, ArrayLike] | None = None,
    time_scale: float | None = None,
    optimize_order: int | None = None,
    build_order: int | None = None,
    limits: Any = None,
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Knot derivatives of a trigonometric spline minimising the objective.

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times, seconds.
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Knot positions (always pinned).
    order : int
        Order ``m`` (2..6) of the spline these derivatives are for (as in
        :func:`~splinetraj.trig_spline`); the reported `cost` is that spline's.
    objective : {'min_jerk', 'min_acceleration'}
        Minimise ``int q'''(t)^2 dt`` or ``int q''(t)^2 dt`` over ``[t_0, t_n]``.
    optimize_with : {'equal', 'actual'}
        ``'actual'``: the segments of the optimisation have the real intervals
        ``h_i`` (the paper's Example III). ``'equal'``: every interval is taken
        as ``T_tot / n`` during the optimisation only (Examples II and IV); the
        resulting real-time derivative values are meant for segments on the real
        intervals.
    fixed : (mask, values), optional
        Two arrays shaped like the result, (n_knots, optimize_order, n_joints) (or
        (n_knots, optimize_order) for all joints alike): where `mask` is true the
        derivative is pinned to `values` (real-time units). Column 0 (positions) is
        always pinned to `positions`. Default: rest-to-rest, i.e. derivatives
        ``1 .. optimize_order-1`` zero at both ends, interior free.
    time_scale : float, optional
        ``s`` in rad/s for the optimisation's segments and for the reported cost.
        Default eq (7) for each order.
    optimize_order : int, optional
        Order of the spline that is optimised (``>= order``; default `order`), as in
        :func:`~splinetraj.trig_spline`: ``order=3, optimize_order=4`` gives the
        order-4 optimum's derivatives for order-3 segments (the paper's Section 3).
    build_order : int, optional
        Deprecated spelling (DeprecationWarning): ``order=m, build_order=b`` is
        ``order=b, optimize_order=m``.
    limits : Limits, optional
        Minimise the same objective subject to these limits on the order-`order`
        spline built on `times` (joint range, velocity, acceleration, jerk; see
        :func:`~splinetraj.trig_spline`). The closed form is returned unchanged when
        it meets them. Matched to the joints by `joint_names` and converted to
        `unit` (rad <-> deg) as :func:`~splinetraj.trig_spline` does.
    unit : {'rad', 'deg', 'm'}, optional
        The unit of `positions`: `limits` declared in another unit are converted
        exactly or refused (:class:`~splinetraj.exceptions.UnitError`), never
        applied unconverted. Undeclared, the limits' numbers are taken as they are.
    joint_names : sequence of str, optional
        One distinct name per joint: `limits` that name their joints are matched
        by name, and errors name the joint.

    Returns
    -------
    knot_derivatives : (n_knots, optimize_order, n_joints) ndarray
        Derivatives ``0 .. optimize_order-1`` at each knot, real-time units.
    cost : (n_joints,) ndarray
        The objective, exact to rounding (position**2 / s**(2p-1) with p = 3
        for jerk, 2 for acceleration), of the order-`order` spline built on the
        real `times` from these derivatives (what :func:`~splinetraj.trig_spline`
        returns). With ``optimize_with='actual'`` and ``optimize_order == order`` it
        is the minimum itself.

    Raises
    ------
    InputError
        Bad times, positions, options or `fixed` arrays (shape, non-finite pinned
        values), or a segment with ``theta >= 2 pi``.
    IllConditionedError
        A segment too close to ``2 pi`` (see :func:`~splinetraj.trig.theta_limits`).
    LimitsError
        `limits` malformed or for another number of joints.
    InfeasibleLimitsError
        No knot derivatives meet `limits` at these times (names the joint, the
        quantity, the segment and the time).

    Notes
    -----
    Per segment the objective is ``rate**(2p-1) x_i^T Q(theta_i) x_i`` where
    ``x_i`` holds the scaled end data of its two knots and ``Q`` is the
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
    mb = as_order(order, "order", MIN_ORDER, MAX_ORDER)
    p = OBJECTIVES[as_choice(objective, "objective", tuple(OBJECTIVES))]
    mode = as_choice(optimize_with, "optimize_with", OPTIMIZE_WITH)
    s_given = as_time_scale(time_scale)
    if build_order is not None:  # the deprecated spelling: `order` was the optimised one
        warnings.warn(
            "min_jerk_derivatives(order=m, build_order=b) is deprecated; write "
            "order=b, optimize_order=m (the spelling of trig_spline)",
            DeprecationWarning,
            stacklevel=2,
        )
        if optimize_order is not None:
            raise InputError("give `optimize_order` or the deprecated `build_order`, not both")
        m = mb
        mb = as_order(build_order, "build_order", MIN_ORDER, MAX_ORDER)
        if mb > m:
            raise InputError(f"`build_order` must be <= `order`={m}; got {build_order!r}")
    else:
        m = mb if optimize_order is None else as_order(
            optimize_order, "optimize_order", MIN_ORDER, MAX_ORDER
        )
        if m < mb:
            raise InputError(f"`optimize_order` must be >= `order`={mb}; got {optimize_order!r}")
    mask, values = _as_fixed(fixed, t.size, m, q.shape[1])
    kd, cost, exact = solve_knot_derivatives(t, q, m, p, mode, mask, values, s_given, mb)
    if limits is not None:
        from ..limits.spec import limits_argument
        from .limited import plan_trig

        lim = limits_argument(limits, q.shape[1], as_unit(unit),
                              as_joint_names(joint_names, q.shape[1]))
        kd_lim, _, report = plan_trig(t, q, m, p, mode, mask, values, s_given, mb, lim, kd, None)
        if report["constrained"]:
            kd, exact = kd_lim, False
    if not exact:
        s_build = default_scale(t, mb) if s_given is None else s_given
        cost = spline_block(t, kd, mb, p, s_build, cost, exact)[1]
    kd.setflags(write=False)
    cost.setflags(write=False)
    return kd, cost


def solve_knot_derivatives(
    t: FloatArray,
    q: FloatArray,
    m: int,
    p: int,
    mode: str,
    mask: NDArray[np.bool_] | None,
    values: FloatArray,
    s_given: float | None,
    mb: int,
) -> tuple[FloatArray, FloatArray, bool]:
    """Validated core of `min_jerk_derivatives` (`mask`, `values`: see `_optimal_derivatives`).

    Returns ``(knot_derivatives, cost, exact)``: `cost` is the optimised problem's
    minimum; `exact` says whether that problem is the order-`mb` spline on the real
    times (same order, time scale and intervals), whose objective it then is;
    otherwise :func:`spline_block` computes that objective.
    """
    h = t[1:] - t[:-1]  # np.diff's arithmetic, without its dispatch
    s = default_scale(t, m) if s_given is None else s_given
    h_opt: FloatArray | float = float(t[-1] - t[0]) / h.size if mode == "equal" else h
    kd, cost = _optimal_derivatives(h_opt, s, m, p, mask, values, q)
    s_build = default_scale(t, mb) if s_given is None else s_given
    exact = mb == m and s_build == s and bool(np.equal(h_opt, h).all())
    return kd, cost, exact


def spline_block(
    t: FloatArray, kd: FloatArray, m: int, p: int, s: float, cost: FloatArray, exact: bool
) -> tuple[TrigonometricBlock, FloatArray]:
    """The order-`m` block on the times `t` from the knot data ``kd[:, :m]`` and its exact
    objective: the optimiser's `cost` when `exact` (:func:`solve_knot_derivatives`),
    else :func:`exact_cost`."""
    kd_b = kd[:, :m]
    block = build_block(t[1:] - t[:-1], kd_b, m, s)
    return block, (cost if exact else exact_cost(block, kd_b, m, p))


#: Largest number of distinct segment lengths for which `exact_cost` uses the Gram
#: form (one Gram matrix per distinct length, ~2 us each); beyond it, or beyond one
#: per 8 segments, per-segment quadrature (~0.3 us per segment) is cheaper.
_GRAM_DISTINCT = 64


def exact_cost(block: TrigonometricBlock, kd: FloatArray, m: int, p: int) -> FloatArray:
    """Exact ``int (q^(p))^2 dt`` per joint (n_joints,) of `block`, built by
    `build_block` from the end data ``kd`` (n+1, m, nj) with order m.

    Equal (or nearly equal: a few distinct floats, at most one per 8 segments and
    64 in all) lengths: the quadratic form ``x^T Q(theta) x`` of the Gram matrix the
    optimiser uses, one ``Q`` per distinct length; otherwise Gauss-Legendre
    quadrature of every segment (both exact to rounding for these trigonometric
    polynomials).
    """
    th = block.theta
    limit = min(_GRAM_DISTINCT, max(1, th.shape[0] // 8))
    keys = np.empty(limit + 1)
    n_keys = int(_nb_distinct(th, limit, keys))
    if n_keys <= limit:
        keys = keys[:n_keys]
        out = np.empty(kd.shape[2])
        grams = _segment_grams(m, p, keys)
        gram_cost(m, p, th, block.time_scale, np.ascontiguousarray(kd), keys, grams, out)
        return out
    return block.cost(p).sum(axis=0)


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
        if not 0.0 < theta0 <= theta_limits(m)[1]:
            check_theta(np.array([theta0]), m, s)  # raises
        eff0 = TWO_PI - theta0 if theta0 > math.pi else theta0  # `_effective`
        tau0 = eff0 / (2.0 * s)
        qhat0 = np.asarray(_unit_gram(m, p, theta0))
        out = np.empty((nk, m, nj))
        cost = np.empty(nj)
        if _toeplitz_solve(qhat0, q, values, tau0, out, cost) >= 0:
            return out, (1.0 / tau0) ** (2 * p - 1) * cost
    h_arr = np.full(n, h) if isinstance(h, float) else np.asarray(h)
    theta = s * h_arr
    check_theta(theta, m, s)
    eff, _ = _effective(theta)
    hh = eff / (2.0 * s)  # scaled-derivative unit of each segment (s)
    uniform = bool(np.all(theta == theta[0]))
    powers = np.arange(m)
    if mask is None:
        mask, values = _expand_ends(values, nk)
    values[:, 0] = q
    if uniform:
        tau = np.full(nk, hh[0])
        qhat = np.asarray(_unit_gram(m, p, float(theta[0])))[None]
        lam = np.ones((1, 2 * m))  # one row/weight for all segments (qhat has one too)
        weight = np.ones(1)
        ref = 1.0 / float(hh[0])
    else:  # per-knot unit: geometric mean of the adjacent segments' units
        tau = np.empty(nk)
        tau[0], tau[-1] = hh[0], hh[-1]
        tau[1:-1] = np.sqrt(hh[:-1] * hh[1:])
        qhat = _segment_grams(m, p, theta)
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
