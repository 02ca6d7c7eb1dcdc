"""Algebraic splines: the clamped cubic of the paper's eqs (1)-(3), and two ways to
also fix the end accelerations (Section 2.2).

All joints are planned in one call and share the knot times. The knot
velocities are found by an O(n) tridiagonal (or narrow banded) solve; the
segments are then cubic (or quintic) Hermite polynomials in local time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack, solve_banded

from . import _kernels
from ._hermite import hermite_unit
from ._validation import (
    as_boundary,
    as_choice,
    as_joint_names,
    as_knots,
    as_times,
    as_unit,
    overflow_guard,
)
from .exceptions import InputError
from .limits.replan import register_replanner
from .segments import PolynomialBlock
from .trajectory import Trajectory

__all__ = ["cubic_spline", "ACCELERATION_METHODS"]

FloatArray = NDArray[np.float64]

#: Values accepted by ``cubic_spline(acceleration_method=...)``.
ACCELERATION_METHODS = ("quintic_ends", "extra_knots")


def cubic_spline(
    times: ArrayLike,
    positions: ArrayLike,
    start_velocity: ArrayLike = 0.0,
    end_velocity: ArrayLike = 0.0,
    *,
    start_acceleration: ArrayLike | None = None,
    end_acceleration: ArrayLike | None = None,
    acceleration_method: str = "quintic_ends",
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """Clamped cubic spline through via points (paper eqs 1-3).

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times ``t_0 .. t_n``, seconds. Intervals may differ
        by orders of magnitude.
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Knot positions ``q_0 .. q_n`` (radians or degrees, as you like; results
        are in the same unit).
    start_velocity, end_velocity : float or (n_joints,) array_like
        ``v_0`` and ``v_n``, position unit / s. Default 0 (start and stop at rest).
    start_acceleration, end_acceleration : float or (n_joints,) array_like, optional
        ``a_0`` and ``a_n``, position unit / s**2. Give both to fix the end
        accelerations, which a plain cubic spline cannot do (Section 2.2).
    acceleration_method : {'quintic_ends', 'extra_knots'}
        How end accelerations are met, when given:

        * ``'quintic_ends'``: the first and last pieces are quintics, the inner
          ones cubics; position, velocity and acceleration are continuous
          everywhere. A quintic has two more coefficients than the end data
          fix; they are spent on continuity of the jerk at ``t_1`` and
          ``t_{n-1}`` (with two segments: of jerk and snap at ``t_1``). With a
          single interval the trajectory is the quintic Hermite polynomial.
        * ``'extra_knots'``: two free knots are inserted, at the midpoints of the
          first and last intervals (at 1/3 and 2/3 of the interval when there
          is only one), and their positions are solved so that the end
          velocities and accelerations hold; the result is a C2 cubic spline
          through ``n + 3`` breakpoints (Biagiotti and Melchiorri, *Trajectory
          Planning for Automatic Machines and Robots*, Section 4.4.4). The extra
          knots are in ``info['extra_knot_times']`` and
          ``info['extra_knot_positions']`` and are not via points
          (``knot_times`` lists only the given knots).
    unit : {'rad', 'deg', 'm'}, optional
        The position unit, recorded on the trajectory (checks against limits in
        another declared unit convert rad <-> deg or refuse; :mod:`splinetraj.units`).
    joint_names : sequence of str, optional
        One distinct name per joint, recorded on the trajectory (reports, files).

    Returns
    -------
    Trajectory
        Piecewise polynomial in local time; ``method`` is ``'cubic'``,
        ``'cubic_quintic_ends'`` or ``'cubic_extra_knots'``. ``info`` holds
        ``'knot_velocities'`` ((n_knots, n_joints)).

    Raises
    ------
    InputError
        Non-increasing, repeated or non-finite times; NaN or infinite positions
        or boundary values; mismatched shapes; fewer than two knots; only one of
        the end accelerations; an unknown `acceleration_method` (checked whether or
        not end accelerations are given); an unknown unit, wrong joint names.
    IllConditionedError
        Knot data whose velocity..jerk overflow double precision (e.g. intervals of
        1e-103 s).

    Notes
    -----
    The interior velocities ``v_1 .. v_{n-1}`` solve the tridiagonal system of
    acceleration continuity (eq 3), written with ``h_i = t_i - t_{i-1}`` and
    ``d_i = (q_i - q_{i-1}) / h_i`` as

    ``v_{i-1}/h_i + 2 (1/h_i + 1/h_{i+1}) v_i + v_{i+1}/h_{i+1} = 3 (d_i/h_i + d_{i+1}/h_{i+1})``,

    which is symmetric, positive definite and strictly diagonally dominant for
    any positive intervals, solved by LAPACK ``ptsv`` (LDL^T) for all joints at
    once. Each piece is then the cubic Hermite
    polynomial of its end positions and velocities (eq 1, in local time).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0, 2, 4, 6, 8], [120, 60, 80, 120, 0])  # Example I, degrees
    >>> traj.evaluate([0.0, 2.0, 8.0]).tolist()
    [120.0, 60.0, 0.0]
    >>> round(float(traj.evaluate(2.0, derivative=1)), 6)  # deg/s at the second knot
    -24.642857
    """
    t = as_times(times, "times")
    q, scalar = as_knots(positions, t.size, "positions", copy=False)
    nj = q.shape[1]
    v0 = as_boundary(start_velocity, nj, "start_velocity")
    vn = as_boundary(end_velocity, nj, "end_velocity")
    method = as_choice(acceleration_method, "acceleration_method", ACCELERATION_METHODS)
    labels = (as_unit(unit), as_joint_names(joint_names, nj))
    if (start_acceleration is None) != (end_acceleration is None):
        missing = "end_acceleration" if end_acceleration is None else "start_acceleration"
        raise InputError(
            f"give both end accelerations or neither; `{missing}` is missing "
            "(a clamped cubic cannot fix one end's acceleration alone)"
        )
    options: dict[str, object] = {"start_velocity": v0.tolist(), "end_velocity": vn.tolist()}
    if start_acceleration is None or end_acceleration is None:  # both None, by the check above
        with overflow_guard():  # the result is checked for finiteness
            v = _clamped_velocities(t, q, v0, vn)
            coeffs = _cubic_hermite(t, q, v)
        return _polynomial_trajectory(
            t, coeffs, "cubic", scalar, {"producer": "cubic_spline", "options": options,
                                         "knot_velocities": v}, labels
        )
    a0 = as_boundary(start_acceleration, nj, "start_acceleration")
    an = as_boundary(end_acceleration, nj, "end_acceleration")
    options.update(
        start_acceleration=a0.tolist(), end_acceleration=an.tolist(),
        acceleration_method=method,
    )
    make = _quintic_ends if method == "quintic_ends" else _extra_knots
    with overflow_guard():
        return make(t, q, v0, vn, a0, an, scalar,
                    {"producer": "cubic_spline", "options": options}, labels)


# --------------------------------------------------------------------- helpers
def _polynomial_trajectory(
    breaks: FloatArray,
    coeffs: FloatArray,
    method: str,
    scalar: bool,
    info: dict[str, object],
    labels: tuple[str | None, tuple[str, ...] | None],
    via: NDArray[np.bool_] | None = None,
) -> Trajectory:
    traj = Trajectory._trusted(
        breaks,  # a fresh array made by this module (as_times copies the user's)
        PolynomialBlock(coeffs),
        via=via,
        method=method,
        info=info,
        scalar_joint=scalar,
        unit=labels[0],
        joint_names=labels[1],
    )
    traj._require_finite("the knot data (`times`, `positions`, boundary values)")
    return traj


def _clamped_velocities(
    t: FloatArray, q: FloatArray, v0: FloatArray, vn: FloatArray
) -> FloatArray:
    """Knot velocities of the clamped cubic, (n_knots, n_joints)."""
    n = t.size - 1
    nj = q.shape[1]
    v = np.empty((n + 1, nj))
    v[0], v[n] = v0, vn
    if n == 1:
        return v
    diag = np.empty(n - 1)
    off = np.empty(max(n - 2, 0))
    rhs = np.empty((n - 1, nj), order="F")
    _kernels.clamped_system(t, q, v0, vn, diag, off, rhs)
    if n == 2:
        v[1] = rhs[0] / diag[0]
        return v
    _, _, x, info = lapack.dptsv(diag, off, rhs, overwrite_d=1, overwrite_e=1, overwrite_b=1)
    if info != 0:  # cannot happen for positive intervals (diagonally dominant)
        raise InputError(f"`times` give a singular spline system (LAPACK ptsv info={info})")
    v[1:n] = x
    return v


def _cubic_hermite(t: FloatArray, q: FloatArray, v: FloatArray) -> FloatArray:
    """Cubic Hermite coefficients (n, 4, n_joints), ascending powers of local time,
    for segments over breakpoints `t` with end positions `q` and velocities `v`."""
    c = np.empty((t.size - 1, 4, q.shape[1]))
    _kernels.cubic_hermite(t, np.ascontiguousarray(q), np.ascontiguousarray(v), c)
    return c


def _hermite_coeffs(h: FloatArray, data0: list[FloatArray], data1: list[FloatArray]) -> FloatArray:
    """Hermite polynomial coefficients in local time x for each segment.

    ``data0[r]``, ``data1[r]``: derivative r at the start / end, each (n, n_joints).
    Returns (n, 2k, n_joints) ascending powers of x.
    """
    k = len(data0)
    coef, _ = hermite_unit(k)
    hc = h[:, None]
    scaled = [data0[r] * hc**r for r in range(k)] + [data1[r] * hc**r for r in range(k)]
    d = np.stack(scaled, axis=1)  # (n, 2k, nj), derivatives in s
    c = np.einsum("pc,ncj->npj", coef, d)
    return c / hc[:, :, None] ** np.arange(2 * k)[None, :, None]


def _quintic_ends(
    t: FloatArray,
    q: FloatArray,
    v0: FloatArray,
    vn: FloatArray,
    a0: FloatArray,
    an: FloatArray,
    scalar: bool,
    producer_info: dict[str, object],
    labels: tuple[str | None, tuple[str, ...] | None],
) -> Trajectory:
    h = np.diff(t)
    n = h.size
    v = np.empty((n + 1, q.shape[1]))
    v[0], v[n] = v0, vn
    acc = np.zeros_like(v)  # knot accelerations used by the quintics
    acc[0], acc[n] = a0, an
    d = np.diff(q, axis=0) / h[:, None]  # slopes of the intervals (unit/s)
    if n == 1:
        coeffs = _quintic_segment(h, q, v, acc, 0)[None]
    elif n == 2:
        v[1], acc[1] = _two_quintics(h, d, v0, vn, a0, an)
        coeffs = np.empty((2, 6, q.shape[1]))
        # The longer quintic is the Hermite one; the shorter continues it through t_1
        # (derivatives 0..4 shared by construction) plus the x**5 term its far end needs.
        long_, short = (0, 1) if h[0] >= h[1] else (1, 0)
        coeffs[long_] = _quintic_segment(h, q, v, acc, long_)
        coeffs[short] = _continued(coeffs[long_], long_ == 0, h[long_], h[short],
                                   q[1], v[1], acc[1], q[2 * short], None)
    else:
        dl, diag, du, rhs = _quintic_ends_system(h, d, v0, vn, a0, an)
        _, _, _, x, info = lapack.dgtsv(dl, diag, du, np.asfortranarray(rhs))
        if info != 0:  # cannot happen: the scaled system is strictly diagonally dominant
            raise InputError(f"`times` give a singular quintic-ends system (gtsv info={info})")
        v[1:n] = x
        # junction accelerations from the neighbouring cubics: 2 (3 d - 2 v_a - v_b) / h
        acc[1] = (6.0 * d[1] - 4.0 * v[1] - 2.0 * v[2]) / h[1]
        acc[n - 1] = (2.0 * v[n - 2] + 4.0 * v[n - 1] - 6.0 * d[n - 2]) / h[n - 2]
        coeffs = np.zeros((n, 6, q.shape[1]))
        coeffs[1 : n - 1, :4] = _cubic_hermite(t[1:n], q[1:n], v[1:n])
        for first in (True, False):
            seg, nb, knot, end = (0, 1, 1, 0) if first else (n - 1, n - 2, n - 1, n)
            if h[seg] <= h[nb]:  # short end: the neighbouring cubic continued
                coeffs[seg] = _continued(coeffs[nb], not first, h[nb], h[seg], q[knot],
                                         v[knot], acc[knot], q[end], v[end])
            else:
                coeffs[seg] = _quintic_segment(h, q, v, acc, seg)
    return _polynomial_trajectory(
        t,
        coeffs,
        "cubic_quintic_ends",
        scalar,
        {**producer_info, "knot_velocities": v, "start_acceleration": a0, "end_acceleration": an},
        labels,
    )


def _quintic_segment(
    h: FloatArray, q: FloatArray, v: FloatArray, acc: FloatArray, i: int
) -> FloatArray:
    """The quintic Hermite segment of interval `i`, (6, n_joints)."""
    a, b = slice(i, i + 1), slice(i + 1, i + 2)
    return _hermite_coeffs(h[a], [q[a], v[a], acc[a]], [q[b], v[b], acc[b]])[0]


def _taylor_shift(c: FloatArray, s: float) -> FloatArray:
    """Coefficients of ``p(x + s)`` in powers of x, for ``p`` with ascending
    coefficients ``c`` (degree + 1, n_joints)."""
    out = np.zeros_like(c)
    for k in range(c.shape[0]):
        for j in range(k + 1):
            out[j] += math.comb(k, j) * s ** (k - j) * c[k]
    return out


def _continued(
    nb: FloatArray,
    nb_before: bool,
    h_nb: float,
    h: float,
    q_knot: FloatArray,
    v_knot: FloatArray,
    a_knot: FloatArray,
    q_far: FloatArray,
    v_far: FloatArray | None,
) -> FloatArray:
    """An end quintic, interval `h`, that continues its neighbour segment (coefficients
    `nb`, interval `h_nb`, before it when `nb_before`) through their common knot.

    In ``y`` = time since the knot, the quintic is the neighbour's Taylor expansion at
    the knot (position, velocity, acceleration from the knot data; jerk and, for a
    quintic neighbour, snap from `nb`) with its ``y**4`` and ``y**5`` terms (only
    ``y**5`` for a quintic neighbour) chosen so that the far end has position `q_far`
    (and velocity `v_far`). Continuity at the knot up to jerk (snap) then holds by
    construction, not through a cancelling sum; the remaining end condition (the
    acceleration) holds because the knot data solve the junction equations. The
    continuation extrapolates the neighbour over at most its own length (callers
    continue from the longer side), so no term is amplified.
    """
    taylor = _taylor_shift(nb, h_nb) if nb_before else nb.copy()
    p = np.zeros((6, q_knot.shape[0]))
    p[: taylor.shape[0]] = taylor
    p[0], p[1], p[2] = q_knot, v_knot, 0.5 * a_knot
    y = h if nb_before else -h  # the far end of the quintic, in time since the knot
    if v_far is None:  # quintic neighbour: only y**5 is free, fixed by the position
        p[5] = 0.0
        e0 = q_far - np.polynomial.polynomial.polyval(y, p)
        p[5] = e0 / y**5
    else:  # cubic neighbour: y**4 and y**5 fixed by position and velocity
        e0 = q_far - (p[0] + y * (p[1] + y * (p[2] + y * p[3])))
        e1 = v_far - (p[1] + y * (2.0 * p[2] + 3.0 * y * p[3]))
        # alpha y**4 + beta y**5 = e0, 4 alpha y**3 + 5 beta y**4 = e1
        p[5] = (e1 * y - 4.0 * e0) / y**5
        p[4] = (5.0 * e0 - e1 * y) / y**4
    return p if nb_before else _taylor_shift(p, -h)


def _quintic_ends_system(
    h: FloatArray, d: FloatArray, v0: FloatArray, vn: FloatArray, a0: FloatArray, an: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Tridiagonal system of the interior velocities ``v_1 .. v_{n-1}`` (n >= 3), every
    row divided by its diagonal (all entries dimensionless, right-hand sides in unit/s).

    Interior rows: acceleration continuity of the cubics (eq 3). The rows of ``t_1``
    and ``t_{n-1}`` state jerk continuity between the end quintic (interval ``h``) and
    the neighbouring cubic (``H``), whose acceleration at the junction the quintic
    takes over; in closed form, with ``rho = h / H`` and slopes ``d``:

    ``(6 + 6 rho + rho**2) v_1 + (3 rho + rho**2) v_2
    = 10 d_0 - 4 v_0 - a_0 h / 2 + (9 rho + 2 rho**2) d_1``

    (mirrored at ``t_{n-1}``, with ``+ a_n h / 2``). Written as jerk differences, these
    rows have entries of order ``36 / h**2`` next to the cubic rows' ``h`` and lost the
    jerk continuity to cancellation on intervals spread over decades; scaled, the
    system is strictly diagonally dominant (off-diagonal sums 1/2 in cubic rows, below
    1 in junction rows).
    """
    n = h.size
    w = 2.0 * (h[:-1] + h[1:])  # diagonal of the unscaled cubic row of t_1 .. t_{n-1}
    dl = h[2:] / w[1:]
    du = h[:-2] / w[:-1]
    diag = np.ones(n - 1)
    rhs = 3.0 * (h[1:, None] * d[:-1] + h[:-1, None] * d[1:]) / w[:, None]
    for first in (True, False):
        if first:
            rho, slope_q, slope_c = h[0] / h[1], d[0], d[1]
            ends = 10.0 * slope_q - 4.0 * v0 - 0.5 * a0 * h[0]
        else:
            rho, slope_q, slope_c = h[n - 1] / h[n - 2], d[n - 1], d[n - 2]
            ends = 10.0 * slope_q - 4.0 * vn + 0.5 * an * h[n - 1]
        big = 6.0 + rho * (6.0 + rho)
        off = rho * (3.0 + rho) / big
        row = (ends + rho * (9.0 + 2.0 * rho) * slope_c) / big
        if first:
            du[0], rhs[0] = off, row
        else:
            dl[n - 3], rhs[n - 2] = off, row
    return dl, diag, du, rhs


def _two_quintics(
    h: FloatArray, d: FloatArray, v0: FloatArray, vn: FloatArray, a0: FloatArray, an: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Velocity and acceleration at ``t_1`` where two quintics meet with continuous
    jerk and snap (closed form, Cramer's rule).

    With ``mu = H / (h + H)``, ``sigma = h / (h + H)`` (intervals ``h``, ``H``, slopes
    ``d``) and the scaled acceleration ``A = a_1 h H / (h + H)``, jerk and snap
    continuity read

    ``12 (sigma - mu) v_1 + 3 A = sigma**2 (20 d_1 - 8 v_n + a_n H)
    - mu**2 (20 d_0 - 8 v_0 - a_0 h)``,

    ``-16 (mu**3 + sigma**3) v_1 + 3 (mu - sigma) A = sigma**3 (14 v_n - 30 d_1 - 2 a_n H)
    - mu**3 (30 d_0 - 14 v_0 - 2 a_0 h)``:

    every coefficient of order 1, and the determinant is 12 for any ``h``, ``H``.
    """
    h0, h1 = float(h[0]), float(h[1])
    mu, sigma = h1 / (h0 + h1), h0 / (h0 + h1)
    a11, a21, a22 = 12.0 * (sigma - mu), -16.0 * (mu**3 + sigma**3), 3.0 * (mu - sigma)
    b1 = sigma**2 * (20.0 * d[1] - 8.0 * vn + an * h1) - mu**2 * (20.0 * d[0] - 8.0 * v0 - a0 * h0)
    b2 = sigma**3 * (14.0 * vn - 30.0 * d[1] - 2.0 * an * h1) - mu**3 * (
        30.0 * d[0] - 14.0 * v0 - 2.0 * a0 * h0
    )
    det = a11 * a22 - 3.0 * a21  # = 12
    v1 = (b1 * a22 - 3.0 * b2) / det
    big_a = (a11 * b2 - a21 * b1) / det
    return v1, big_a / (h0 * mu)


def _extra_knots(
    t: FloatArray,
    q: FloatArray,
    v0: FloatArray,
    vn: FloatArray,
    a0: FloatArray,
    an: FloatArray,
    scalar: bool,
    producer_info: dict[str, object],
    labels: tuple[str | None, tuple[str, ...] | None],
) -> Trajectory:
    n = t.size - 1
    nj = q.shape[1]
    if n == 1:
        extra = np.array([t[0] + (t[1] - t[0]) / 3.0, t[0] + 2.0 * (t[1] - t[0]) / 3.0])
    else:
        extra = np.array([0.5 * (t[0] + t[1]), 0.5 * (t[n - 1] + t[n])])
    breaks = np.concatenate([t[:1], extra[:1], t[1:n], extra[1:], t[n:]])
    via = np.ones(breaks.size, dtype=bool)
    via[1] = via[-2] = False
    nb = breaks.size - 1  # segments
    big_h = np.diff(breaks)
    # Unknowns, in band order: [P_1, V_1, V_2, ..., V_{nb-1}, P_{nb-1}].
    n_unk = nb + 1
    pos_col = np.full(nb + 1, -1)
    pos_col[1], pos_col[nb - 1] = 0, n_unk - 1
    vel_col = np.full(nb + 1, -1)
    vel_col[1:nb] = np.arange(1, nb)
    p_known = np.zeros((nb + 1, nj))
    p_known[via] = q
    v_known = np.zeros((nb + 1, nj))
    v_known[0], v_known[nb] = v0, vn
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    rhs = np.zeros((n_unk, nj))

    def term(row: int, kind: str, j: int, coeff: float) -> None:
        col = (pos_col if kind == "p" else vel_col)[j]
        if col >= 0:
            rows.append(row)
            cols.append(int(col))
            vals.append(coeff)
        else:
            rhs[row] -= coeff * (p_known if kind == "p" else v_known)[j]

    def accel(row: int, seg: int, end: int, sign: float) -> None:
        """Add sign * (acceleration of cubic `seg` at `end`) to equation `row`."""
        hh = big_h[seg]
        a, b = seg, seg + 1
        if end == 0:  # 6 (P_b - P_a)/H^2 - (4 V_a + 2 V_b)/H
            coef = ((a, "p", -6 / hh**2), (b, "p", 6 / hh**2), (a, "v", -4 / hh), (b, "v", -2 / hh))
        else:  # -6 (P_b - P_a)/H^2 + (2 V_a + 4 V_b)/H
            coef = ((a, "p", 6 / hh**2), (b, "p", -6 / hh**2), (a, "v", 2 / hh), (b, "v", 4 / hh))
        for j, kind, c in coef:
            term(row, kind, j, sign * c)

    # Row 0: start acceleration; rows 1..nb-1: C2 at break j; row nb: end acceleration.
    accel(0, 0, 0, 1.0)
    rhs[0] += a0
    for j in range(1, nb):
        accel(j, j - 1, 1, 1.0)
        accel(j, j, 0, -1.0)
    accel(nb, nb - 1, 1, 1.0)
    rhs[nb] += an
    r = np.array(rows)
    c = np.array(cols)
    lower, upper = int(max(0, (r - c).max())), int(max(0, (c - r).max()))
    ab = np.zeros((lower + upper + 1, n_unk))
    np.add.at(ab, (upper + r - c, c), np.array(vals))
    x = solve_banded((lower, upper), ab, rhs)
    pos = p_known.copy()
    pos[1], pos[nb - 1] = x[0], x[n_unk - 1]
    vel = v_known.copy()
    vel[1:nb] = x[1:nb]
    coeffs = _cubic_hermite(breaks, pos, vel)
    return _polynomial_trajectory(
        breaks,
        coeffs,
        "cubic_extra_knots",
        scalar,
        {
            **producer_info,
            "knot_velocities": vel[via],
            "extra_knot_times": extra,
            "extra_knot_positions": np.stack([pos[1], pos[nb - 1]]),
            "start_acceleration": a0,
            "end_acceleration": an,
        },
        labels,
        via=via,
    )


register_replanner("cubic_spline", cubic_spline)
