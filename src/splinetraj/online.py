"""The combined method, online: replace a via point of a running trajectory.

The paper's Sections 4-5: a trajectory has been planned (usually a cubic spline);
while the robot moves, knot ``q_i`` is replaced by ``q_i^new`` (e.g. to avoid an
obstacle). The two segments around the knot, over ``[t_{i-1}, t_{i+1}]``, are
replaced by two new segments that take the neighbouring pieces' derivatives
``0..m-1`` at the window ends, so the motion stays continuous up to acceleration
(order 3) or jerk (order 4). Everything outside the window is kept bit for bit:
the new trajectory shares the old segment blocks.

Going beyond the paper, the request may arrive after ``t_{i-1}``: the new
segment then starts at ``now`` from the trajectory's state there, so nothing
already executed changes. A thread-safe setpoint stream that accepts such
requests while a control loop runs is in :mod:`splinetraj.stream`.
"""

from __future__ import annotations

import bisect
import math
from fractions import Fraction
from functools import cache
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ._hermite import hermite_inverse_exact, hermite_unit
from ._segments import BLOCK_TYPES, PolynomialBlock, SegmentBlock
from ._validation import as_choice, as_float_array, check_finite
from .exceptions import InputError, ReplanError
from .trajectory import Trajectory
from .trig import (
    _THETA_MAX,
    TrigonometricBlock,
    _check_theta,
    _gauss_legendre,
    _nb_hermite,
    _nb_hessians,
    _nb_setup,
    _order_array,
    _quadrature_size,
    _unit_hessian,
)

__all__ = ["replace_via_point", "REPLACE_METHODS"]

FloatArray = NDArray[np.float64]

#: Values accepted by ``replace_via_point(method=...)``.
REPLACE_METHODS = ("trig", "quintic")

#: Orders accepted by ``replace_via_point(order=...)``.
_ORDERS = (3, 4)

#: A replanned trajectory holds at most this many segment blocks; beyond it the
#: blocks of each family and layout are merged (at most 5 remain: cubic, quintic,
#: septic, trig order 3 and 4), so successive replacements stay O(1) amortised.
_MAX_BLOCKS = 8

_INF = float("inf")


def replace_via_point(
    trajectory: Trajectory,
    index: int,
    position: ArrayLike,
    *,
    now: float,
    order: int = 4,
    equalize: bool = False,
    method: str = "trig",
    derivatives: ArrayLike | None = None,
) -> Trajectory:
    """Replace via point `index` of a (running) trajectory by a new position.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory of this library (cubic, trigonometric, already replanned),
        one joint or many. It is not modified.
    index : int
        Via-point index, counting ``trajectory.knot_times`` (``1 .. n_knots-1``;
        negative values count from the end, ``-1`` is the final knot). Breakpoints
        that are not via points (extra knots, earlier ``now`` cuts) are not
        counted.
    position : float or (n_joints,) array_like
        The new knot position ``q_i^new``, one per joint (a float for a one-joint
        trajectory), in the trajectory's position unit.
    now : float
        Current time of the running motion, seconds. See Notes for the three cases.
    order : {3, 4}
        ``m``: derivatives ``0..m-1`` are matched at the window ends and are
        continuous at the new knot (3: up to acceleration, 4: up to jerk).
    equalize : bool
        Put the new knot at the middle of the window (two equal intervals, the same
        total time), as the paper recommends (Section 5). Ignored for the final knot.
    method : {'trig', 'quintic'}
        ``'trig'``: two trigonometric segments of order `m` (Definition 1),
        normalised by eq (7) as a trajectory of their own (``n = 2``,
        ``T_tot`` = window length). ``'quintic'``: two algebraic Hermite segments
        with the same boundary data, of degree ``2m - 1`` (a quintic for order 3; a
        septic for order 4, the lowest degree that meets four end conditions at each
        end; the paper's "two polynomials of the 5th order" is the order-3 case).
    derivatives : (m-1,) or (m-1, n_joints) array_like, optional
        Derivatives ``1..m-1`` at the new knot (real-time units: unit/s, unit/s**2,
        unit/s**3). Default: the values minimising the integral of the squared jerk
        over the two new segments. For the final knot: the new end derivatives
        (default: the old trajectory's, i.e. its end conditions are kept).

    Returns
    -------
    Trajectory
        ``method='replanned'``. Bit-for-bit the old trajectory before the window's
        start and after ``t_{i+1}`` (it reuses the old segment blocks). ``info``
        holds ``'base_method'``, ``'replaced_index'``, ``'replace_method'``,
        ``'order'``, ``'window'`` ((start, end) s), ``'knot_time'`` and
        ``'knot_derivatives'`` ((m, n_joints): derivatives 0..m-1 at the new knot).

    Raises
    ------
    ReplanError
        The knot is already passed (``now >= t_i``); nothing is changed.
    IllConditionedError
        A trigonometric segment whose normalised length is unusable (method 'trig').
    InputError
        `index` not an integer in range, or the start knot; `position` or
        `derivatives` of the wrong shape or not finite; `now` not finite; an unknown
        `method` or `order`.

    Notes
    -----
    Let ``t_{i-1}, t_i, t_{i+1}`` be the via points around the knot.

    * ``now <= t_{i-1}``: the window is ``[t_{i-1}, t_{i+1}]``. Its ends take the
      old trajectory's derivatives ``0..m-1``: the left limit at ``t_{i-1}`` (the
      right limit if ``t_{i-1} = t_0``) and the right limit at ``t_{i+1}`` (the left
      limit if it is the final knot), so the new trajectory is continuous there up
      to derivative ``m-1`` even where the old one was not (a cubic's jerk).
    * ``t_{i-1} < now < t_i``: the window is ``[now, t_{i+1}]``; the new segment
      starts from the old trajectory's state at ``now`` (left limit if ``now`` is a
      breakpoint). The old segment is kept up to ``now``, so the result is
      bit-identical before ``now``; ``now`` becomes a breakpoint that is not a via
      point. With `equalize`, the knot goes to the middle of ``[now, t_{i+1}]``.
    * ``now >= t_i``: :class:`~splinetraj.exceptions.ReplanError`.

    The free derivatives ``d = (q', q'', [q'''])`` at the new knot minimise
    ``J = int (q''')**2 dt`` over the window. For ``'quintic'`` each segment is a
    Hermite polynomial of its end data, so ``J`` is a quadratic form
    ``h^-5 D^T G D`` in the (interval-scaled) data with a constant matrix ``G``
    (computed exactly once); ``dJ/dd = 0`` is a 2x2 (order 3) or 3x3 (order 4)
    symmetric system, the same for every joint, solved by Jacobi-scaled
    elimination in one compiled kernel (no LAPACK/BLAS call). For ``'trig'`` the same system is
    formed from the trigonometric segments' exact jerk Gram matrices and solved in
    the compiled kernel that also builds the two segments; the result equals
    :func:`splinetraj.knots.min_jerk_derivatives` (``optimize_with='actual'``) with
    the window ends and the knot position pinned (tested).

    The final knot (a new goal) gets one new segment over ``[t_{n-1}, t_n]`` (or
    ``[now, t_n]``), fully determined by its ``2m`` end conditions: the old end
    derivatives are kept, so a trajectory that stopped at rest still does.

    Examples
    --------
    >>> import numpy as np
    >>> from splinetraj import cubic_spline, replace_via_point
    >>> traj = cubic_spline([0, 2, 3, 5, 8], [120, 60, 80, 120, 0])  # Example V, degrees
    >>> new = replace_via_point(traj, 2, 100.0, now=0.5, method="quintic")
    >>> float(new.evaluate(3.0))
    100.0
    >>> outside = [0.5, 1.9, 5.0, 7.0]  # before t_1 = 2 and after t_3 = 5
    >>> bool(np.array_equal(new.evaluate(outside), traj.evaluate(outside)))
    True
    >>> new.breakpoints.tolist()  # the window [t_1, t_3] = [2, 5] is new
    [0.0, 2.0, 3.0, 5.0, 8.0]
    """
    if not isinstance(trajectory, Trajectory):
        raise InputError(f"`trajectory` must be a splinetraj Trajectory; got {type(trajectory)!r}")
    if method != "trig" and method != "quintic":
        as_choice(method, "method", REPLACE_METHODS)
    if isinstance(order, bool) or order not in _ORDERS or not isinstance(order, (int, np.integer)):
        raise InputError(f"`order` must be 3 or 4; got {order!r}")
    if not isinstance(equalize, (bool, np.bool_)):
        raise InputError(f"`equalize` must be True or False; got {equalize!r}")
    m = int(order)
    traj = trajectory
    bl = traj._breaks.tolist()
    via = traj._via.tolist()
    blocks = traj._blocks
    sb = traj._seg_block.tolist()
    si = traj._seg_index.tolist()
    vi = [i for i, v in enumerate(via) if v]
    n_knots = len(vi)
    k = _knot_index(index, n_knots)
    nj = traj._n_joints
    q_new = _as_position(position, nj)
    t_now = _as_now(now)
    final = k == n_knots - 1
    a = vi[k - 1]  # breakpoint of t_{i-1}
    b = vi[k]  # breakpoint of t_i
    t_prev, t_knot = bl[a], bl[b]
    if t_now >= t_knot:
        raise ReplanError(
            f"cannot replace via point `index`={index}: it is already passed "
            f"(t_{k}={t_knot!r} s <= `now`={t_now!r} s); the trajectory is unchanged"
        )
    # ---- left end of the window: t_{i-1} (left limit) or `now` (state there)
    if t_now <= t_prev:
        keep = a  # old segments 0..a-1 are kept
        t_start = t_prev
        left = (
            blocks[sb[a - 1]].state(si[a - 1], bl[a] - bl[a - 1], m - 1)  # left limit
            if a > 0
            else blocks[sb[0]].state(si[0], 0.0, m - 1)
        )
        head = bl[: a + 1]
        head_via = via[: a + 1]
    else:
        j = bisect.bisect_left(bl, t_now) - 1  # bl[j] < now <= bl[j+1]
        keep = j + 1  # segments 0..j, the last cut at now
        t_start = t_now
        left = blocks[sb[j]].state(si[j], t_now - bl[j], m - 1)
        head = bl[: j + 1] + [t_now]
        head_via = via[: j + 1] + [False]
    d_given = None if derivatives is None else _as_derivatives(derivatives, m, nj)
    # ---- right end and the new knot time
    if final:
        c = b
        t_end = t_knot
        if d_given is None:
            end = blocks[sb[b - 1]].state(si[b - 1], bl[b] - bl[b - 1], m - 1)  # left limit
            d_given = end[1:]
        right = None
        times: tuple[float, ...] = (t_start, t_end)
        mid: tuple[float, ...] = ()
    else:
        c = vi[k + 1]
        t_end = bl[c]
        right = (
            blocks[sb[c]].state(si[c], 0.0, m - 1)  # right limit
            if c < len(bl) - 1
            else blocks[sb[c - 1]].state(si[c - 1], bl[c] - bl[c - 1], m - 1)
        )
        if equalize:
            t_knot = 0.5 * (t_start + t_end)
        times = (t_start, t_knot, t_end)
        mid = (t_knot,)
    # ---- the new segments
    block: SegmentBlock
    if method == "quintic":
        block, kd = _hermite_window(times, left, q_new, d_given, right, m)
    else:
        block, kd = _trig_window(times, left, q_new, d_given, right, m)
    # ---- splice
    breaks = head + list(mid) + bl[c:]
    new_via = head_via + [True] * len(mid) + via[c:]
    info: dict[str, Any] = {
        "producer": "replace_via_point",
        "base_method": traj._info.get("base_method", traj._method),
        "replaced_index": k,
        "replace_method": method,
        "order": m,
        "equalize": bool(equalize) and not final,
        "window": (t_start, t_end),
        "knot_time": times[-1] if final else t_knot,
        "knot_derivatives": kd,
    }
    return _splice(traj, sb, si, keep, c, block, breaks, new_via, info)


# ---------------------------------------------------------------- validation
def _knot_index(index: Any, n_knots: int) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise InputError(f"`index` must be an integer via-point index; got {index!r}")
    k = int(index)
    if k < 0:
        k += n_knots
    if not 1 <= k <= n_knots - 1:
        if k == 0:
            raise InputError(
                f"`index`={index} is the start knot t_0: the start of the motion cannot be "
                f"replaced (valid: 1..{n_knots - 1}, or -1 for the final knot)"
            )
        raise InputError(
            f"`index` must be in 1..{n_knots - 1} (via points of the trajectory, "
            f"counting knot_times) or -{n_knots - 1}..-1; got {index}"
        )
    return k


def _as_position(position: ArrayLike, nj: int) -> FloatArray:
    try:
        p = np.asarray(position, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"`position` must be numeric; got {position!r} ({exc})") from None
    if p.ndim == 0 and nj == 1:
        p = p.reshape(1)
    if p.shape != (nj,):
        raise InputError(
            f"`position` must have shape ({nj},) (one new position per joint"
            f"{'; a float is accepted for one joint' if nj == 1 else ''}); got shape {p.shape}"
        )
    for i, v in enumerate(p.tolist()):
        if not -_INF < v < _INF:
            raise InputError(f"`position` must be finite; position[{i}]={v!r}")
    if not p.flags.writeable:  # read-only input: copy (kernels see one array type)
        p = p.copy()
    return p


def _as_now(now: Any) -> float:
    try:
        t = float(now)
    except (TypeError, ValueError):
        raise InputError(f"`now` must be a finite time in seconds; got {now!r}") from None
    if not -_INF < t < _INF:
        raise InputError(f"`now` must be a finite time in seconds; got {t!r}")
    return t


def _as_derivatives(derivatives: ArrayLike, m: int, nj: int) -> FloatArray:
    d = as_float_array(derivatives, "derivatives")
    if d.ndim == 1 and nj == 1 and d.shape == (m - 1,):
        d = d.reshape(m - 1, 1)
    if d.shape != (m - 1, nj):
        raise InputError(
            f"`derivatives` must have shape ({m - 1}, {nj}) (derivatives 1..{m - 1} at the "
            f"new knot, one column per joint); got shape {d.shape}"
        )
    check_finite(d, "derivatives")
    return d


# ------------------------------------------------------------- quintic / septic
def _hermite_gram(m: int) -> list[list[Fraction]]:
    """``G[a, b] = int_0^1 B_a'''(s) B_b'''(s) ds`` for the Hermite basis ``B`` of
    degree 2m-1 on ``[0, 1]`` (data: derivatives 0..m-1 at s=0, then at s=1), exact."""
    size = 2 * m
    inv = hermite_inverse_exact(m)  # ascending coefficients = inv @ data

    def p3(p: int) -> int:
        return p * (p - 1) * (p - 2)

    mono = [
        [
            Fraction(p3(p) * p3(q), p + q - 5) if p >= 3 and q >= 3 else Fraction(0)
            for q in range(size)
        ]
        for p in range(size)
    ]
    return [
        [
            sum(
                (inv[p][i] * mono[p][q] * inv[q][j] for p in range(size) for q in range(size)),
                Fraction(0),
            )
            for j in range(size)
        ]
        for i in range(size)
    ]


class _WindowTensors:
    """The two-segment Hermite window as constant tensors acting on the vector of
    powers ``[h1**e for e in E] + [h2**e for e in E]``.

    With ``z = [L_0..L_{m-1}, q, R_0..R_{m-1}]`` (known data, real-time derivatives)
    and the unknown knot derivatives ``d_1..d_{m-1}``:

    * the squared jerk of a Hermite segment of length h is
      ``sum_ab G[a, b] h**(r_a + r_b - 5) x_a x_b`` (``r_a``: derivative order of
      datum a, ``G`` exact), so the normal equations ``H d = -M z`` have entries
      that are monomials in h1 and h2 (sums of two where the segments share data);
    * coefficient p of a segment is ``sum_col C[p, col] h**(r_col - p) x_col``.

    So one matrix-vector product ``table @ powers`` gives H, M and both segments'
    coefficient maps: no per-call Python loops over entries.
    """

    def __init__(self, m: int) -> None:
        size = 2 * m
        g = [[float(x) for x in row] for row in _hermite_gram(m)]
        coef = hermite_unit(m)[0]
        expo = list(range(-(size - 1), m))
        e0 = expo[0]
        ne = len(expo)
        nu = m - 1
        th = np.zeros((nu, nu, 2 * ne))
        tm = np.zeros((nu, size + 1, 2 * ne))
        ta = np.zeros((2, size, 3 * m, 2 * ne))
        tf = np.zeros((size, size, ne))

        def seg_map(seg: int, col: int) -> tuple[str, int]:
            """Local Hermite datum -> ('z', row of z) or ('d', unknown index)."""
            if seg == 0:
                if col <= m:
                    return "z", col
                return "d", col - m - 1
            if col == 0:
                return "z", m
            if col < m:
                return "d", col - 1
            return "z", col + 1

        for seg in (0, 1):
            base = seg * ne - e0
            for a_col in range(size):
                kind_a, u = seg_map(seg, a_col)
                if kind_a != "d":
                    continue
                for b_col in range(size):
                    e = a_col % m + b_col % m - 5
                    kind, idx = seg_map(seg, b_col)
                    target = th if kind == "d" else tm
                    target[u, idx, base + e] += g[a_col][b_col]
            # Y = [z, d] = [L, q, R, d]: the coefficient maps act on all of Y.
            for p in range(size):
                for col in range(size):
                    kind, idx = seg_map(seg, col)
                    row = idx if kind == "z" else size + 1 + idx
                    ta[seg, p, row, base + col % m - p] += coef[p, col]
        for p in range(size):
            for col in range(size):
                tf[p, col, col % m - p - e0] = coef[p, col]
        self.expo = np.array(expo, dtype=float)
        self.table = np.concatenate(
            (th.reshape(-1, 2 * ne), tm.reshape(-1, 2 * ne), ta.reshape(-1, 2 * ne))
        )
        self.final = tf.reshape(-1, ne)
        self.size = size
        self.kd_rows = np.array([m] + list(range(size + 1, 3 * m)), dtype=np.intp)
        for arr in (self.expo, self.table, self.final):
            arr.setflags(write=False)


@cache
def _tensors(m: int) -> _WindowTensors:
    return _WindowTensors(m)


def _hermite_window(
    times: tuple[float, ...],
    left: FloatArray,
    q: FloatArray,
    d: FloatArray | None,
    right: FloatArray | None,
    m: int,
) -> tuple[PolynomialBlock, FloatArray]:
    """Hermite segments of degree 2m-1 over the window; returns (block, knot data).

    `d` (derivatives 1..m-1 at the new knot) is the min-jerk choice when None.
    For the final knot (`right` None), `d` holds the end derivatives.
    """
    tz = _tensors(m)
    if right is None:  # final knot: one segment, fully determined by 2m conditions
        pw = (times[1] - times[0]) ** tz.expo
        amat = (tz.final @ pw).reshape(tz.size, tz.size)
        if d is None:  # the caller always passes the end derivatives here
            raise ReplanError("internal error: final-knot window without end derivatives")
        kd = np.concatenate((q[None], d))
        coef = amat @ np.concatenate((left, kd))
        return PolynomialBlock(coef[None]), _ro(kd)
    size = tz.size
    y = np.empty((3 * m, q.shape[0]))  # [L, q, R, d]
    y[:m] = left
    y[m] = q
    y[m + 1 : size + 1] = right
    if d is not None:
        y[size + 1 :] = d
    coef = np.empty((2, size, q.shape[0]))
    _nb_window(tz.table, tz.expo, m, times[1] - times[0], times[2] - times[1], y, d is None, coef)
    return PolynomialBlock(coef), _ro(y[tz.kd_rows])


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def _nb_window(table, expo, m, h1, h2, y, solve, coef):  # pragma: no cover - compiled
    """Compiled core of the two-segment Hermite window (see `_WindowTensors`):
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


# ---------------------------------------------------------------------- trig
def _trig_window(
    times: tuple[float, ...],
    left: FloatArray,
    q: FloatArray,
    d: FloatArray | None,
    right: FloatArray | None,
    m: int,
) -> tuple[SegmentBlock, FloatArray]:
    """Trigonometric segments of order m over the window, normalised by eq (7) as a
    trajectory of their own: ``s = n pi / (m T_w)`` with n = 1 or 2 new segments
    and ``T_w`` the window length, so ``theta_1 + theta_2 = 2 pi / m``.

    Uses the trigonometric module's jerk Gram matrix ``Q(theta)`` (cached there per
    theta) in scaled data ``(h/2)**r y^(r)``, with which the squared jerk of a
    segment is ``(2/h)**5 x^T Q x``: the same structure as the Hermite case, so the
    min-jerk knot derivatives are the same small closed-form solve. The knot
    derivatives, the segments (the trigonometric module's Hermite kernel) and their
    evaluation constants are computed in one compiled call; the block is built
    without re-validation.
    """
    n = len(times) - 1
    s = n * math.pi / (m * (times[-1] - times[0]))
    hs = [times[i + 1] - times[i] for i in range(n)]
    theta_l = [s * h for h in hs]
    lim = _THETA_MAX[m]
    for th in theta_l:
        if not 0.0 < th <= lim:
            _check_theta(np.array(theta_l), m, s)  # raises the producers' error
    nj = q.shape[0]
    # one compiled signature: C-contiguous, writable float64 arrays
    left = _plain(left)
    q = _plain(q)
    mode = 0  # 0: derivatives given; 1: min jerk, Gram matrices known; 2: computed here
    u1 = u2 = 1.0
    gram = gout = _DUMMY3
    if right is None:
        right = _DUMMY2
    elif d is None:
        right = _plain(right)
        u1, u2 = 0.5 * hs[0], 0.5 * hs[1]
        if abs(hs[0] - hs[1]) <= 1e-12 * (hs[0] + hs[1]):  # equalised: one cached matrix
            gram = _window_constants(m)[0]
            mode = 1
        else:
            key = (m, theta_l[0], theta_l[1])
            got = _GRAM_PAIRS.get(key)
            if got is not None:
                gram = got
                mode = 1
            else:
                gout = np.empty((2, 2 * m, 2 * m))
                mode = 2
    else:
        right = _plain(right)
    d = _DUMMY2 if d is None else _plain(d)
    _, glx, glw = _window_constants(m)
    theta = np.array(theta_l)
    scale = np.array([s] * n)
    kd = np.empty((n + 1, m, nj))
    coef = np.zeros((n, 2 * m, nj))
    par = np.empty((7, n))
    back = np.empty(n, dtype=np.bool_)
    _nb_trig_window(
        mode, gram, gout, glx, glw, u1, u2, left, q, d, right, theta, scale, kd, coef, par, back
    )
    if mode == 2:
        _remember(key, gout)
    block = TrigonometricBlock._from_kernel(theta, scale, _order_array(n, m), coef, par, back)
    kd.setflags(write=False)
    return block, kd[1]  # a read-only view


#: Jerk Gram matrices of the two window segments, per (m, theta_1, theta_2) (exact
#: floats): a request on the same knots (``now`` before the window) reuses them.
#: Bounded (oldest dropped); dict operations are atomic, so threads may share it.
_GRAM_PAIRS: dict[tuple[int, float, float], FloatArray] = {}
_GRAM_PAIRS_MAX = 1024

def _remember(key: tuple[int, float, float], gram: FloatArray) -> None:
    """Store a new Gram pair (read-only), dropping the oldest entry when full."""
    gram.setflags(write=False)
    if len(_GRAM_PAIRS) >= _GRAM_PAIRS_MAX:
        try:
            _GRAM_PAIRS.pop(next(iter(_GRAM_PAIRS)), None)
        except (RuntimeError, StopIteration):  # another thread changed it meanwhile
            pass
    _GRAM_PAIRS[key] = gram


def _plain(a: FloatArray) -> FloatArray:
    """`a` as a C-contiguous writable float64 array (copied only if needed)."""
    f = a.flags
    if f.c_contiguous and f.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


#: Typed placeholders for the compiled window's unused array arguments.
_DUMMY2 = np.zeros((1, 1))
_DUMMY3 = np.zeros((1, 1, 1))


@cache
def _window_constants(m: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per order: the jerk Gram matrices of two segments of length ``pi/m`` (the
    halves of an equalised window), (2, 2m, 2m), and a Gauss-Legendre rule exact
    for any window segment (``theta < 2 pi / m``), read-only."""
    g = np.asarray(_unit_hessian(m, 3, math.pi / m))
    pair = np.ascontiguousarray(np.stack((g, g)))
    pair.setflags(write=False)
    glx, glw = _gauss_legendre(_quadrature_size(m, 2.0 * math.pi / m))
    return pair, glx, glw


# Note: numba's on-disk cache of this kernel is keyed by this file only; it inlines
# trig.py's kernels, so after editing trig.py alone a stale cached copy may remain
# (clear ``__pycache__/online._nb_trig_window*`` or touch this file).
@njit(cache=True, nogil=True)
def _nb_trig_window(
    mode, gram, gout, glx, glw, u1, u2, left, q, d, right, theta, s, kd, coef, par, back
):  # pragma: no cover - compiled
    """The whole trig window in one call.

    Fills the Hermite data ``kd`` (n+1, m, nj) from `left`, `q` and `right` (the
    final knot: `d` holds its end derivatives, `right` is unused). The knot
    derivatives: given in `d` (``mode`` 0), or minimising the squared jerk
    (`_nb_pair`, written into ``kd[1, 1:]``) with the Gram matrices `gram` of the
    two segments (mode 1) or with new ones computed into `gout` (mode 2, trig's
    `_nb_hessians` with the quadrature `glx`, `glw`). Then the segments' (E, O)
    coefficients ``coef`` and evaluation constants ``par``, ``back`` (trig's
    `_nb_hermite`, `_nb_setup`: the same operations as for any other
    trigonometric block).
    """
    n = theta.shape[0]
    m = kd.shape[1]
    nj = kd.shape[2]
    for j in range(nj):
        for r in range(m):
            kd[0, r, j] = left[r, j]
        kd[1, 0, j] = q[j]
        if n == 2:
            for r in range(m):
                kd[2, r, j] = right[r, j]
    if mode == 0:
        for j in range(nj):
            for r in range(1, m):
                kd[1, r, j] = d[r - 1, j]
    elif mode == 1:
        _nb_pair(gram[0], gram[1], u1, u2, kd)
    else:
        _nb_hessians(m, 3, theta, glx, glw, gout)
        _nb_pair(gout[0], gout[1], u1, u2, kd)
    _nb_hermite(m, m, theta, s, kd, coef)
    _nb_setup(theta, s, par, back)


@njit(cache=True, nogil=True)
def _nb_pair(g1, g2, u1, u2, kd):  # pragma: no cover
    """Derivatives 1..m-1 at the junction of two trigonometric segments whose
    squared jerk is ``u**-5 x^T G x`` in scaled data ``x_r = u**r y^(r)`` (data
    order: start derivatives 0..m-1, end derivatives 0..m-1; ``G`` the full
    (2m, 2m) Gram matrix of each segment); minimises the sum.

    Written in real-time data the normal equations have entries
    ``G[a, b] u**(r_a + r_b - 5)`` (``r``: derivative order of the datum); the free
    data are the end derivatives 1..m-1 of segment 1 and the start derivatives
    1..m-1 of segment 2; known: ``kd[0]`` (left end), ``kd[1, 0]`` (knot
    position), ``kd[2]`` (right end). Jacobi-scaled SPD elimination; writes the
    result into ``kd[1, 1:]``."""
    m = kd.shape[1]
    nu = m - 1
    nj = kd.shape[2]
    a = np.empty((nu, nu))
    b = np.zeros((nu, nj))
    for i in range(nu):
        ri = i + 1
        for k in range(nu):
            e = ri + k + 1 - 5
            a[i, k] = g1[m + ri, m + k + 1] * u1**e + g2[ri, k + 1] * u2**e
        # segment 1 fixed data: start derivatives 0..m-1, then the knot position
        for k in range(m + 1):
            rk = k if k < m else 0
            w = g1[m + ri, k] * u1 ** (ri + rk - 5)
            for j in range(nj):
                zk = kd[0, k, j] if k < m else kd[1, 0, j]
                b[i, j] -= w * zk
        # segment 2 fixed data: the knot position, then end derivatives 0..m-1
        for k in range(m + 1):
            rk = 0 if k == 0 else k - 1
            w = g2[ri, 0 if k == 0 else m + k - 1] * u2 ** (ri + rk - 5)
            for j in range(nj):
                zk = kd[1, 0, j] if k == 0 else kd[2, k - 1, j]
                b[i, j] -= w * zk
    sc = np.empty(nu)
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


def _warm_caches() -> None:
    """Fill the process-wide caches the trig window uses (Gram matrix of the
    equalised halves, quadrature rule) and load its compiled kernel for every
    mode: call once at start-up, off the control loop."""
    for m in _ORDERS:
        left = np.zeros((m, 1))
        right = np.zeros((m, 1))
        q = np.zeros(1)
        for times in ((0.0, 0.5, 1.0), (0.0, 0.3, 1.0)):
            _trig_window(times, left, q, None, right, m)
        _trig_window((0.0, 1.0), left, q, np.zeros((m - 1, 1)), None, m)


# -------------------------------------------------------------------- splice
def _ro(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def _splice(
    traj: Trajectory,
    sb: list[int],
    si: list[int],
    keep: int,
    c: int,
    block: SegmentBlock,
    breaks: list[float],
    via: list[bool],
    info: dict[str, Any],
) -> Trajectory:
    """Old segments ``0..keep-1``, the rows of `block`, old segments ``c..``.

    Shares the old blocks and appends `block` as one more block (no coefficient data
    copied; only O(n_segments) list work). Blocks no segment uses any more
    are dropped; beyond ``_MAX_BLOCKS`` blocks, those of one family are merged and
    their unused rows dropped (:func:`_compact`), which keeps evaluation, which
    visits every block, cheap.
    """
    blocks = list(traj._blocks)
    pos = len(blocks)
    blocks.append(block)
    n_new = block.n_segments
    seg_block = sb[:keep] + [pos] * n_new + sb[c:]
    seg_index = si[:keep] + list(range(n_new)) + si[c:]
    present = set(seg_block)
    if len(present) < len(blocks):  # drop blocks that no segment uses any more
        remap: dict[int, int] = {}
        kept: list[SegmentBlock] = []
        for i, b in enumerate(blocks):
            if i in present:
                remap[i] = len(kept)
                kept.append(b)
        blocks = kept
        seg_block = [remap[b] for b in seg_block]
    if len(blocks) > _MAX_BLOCKS:
        blocks, seg_block, seg_index = _compact(blocks, seg_block, seg_index)
    return Trajectory._from_parts(
        np.array(breaks),
        tuple(blocks),
        np.array(seg_block, dtype=np.intp),
        np.array(seg_index, dtype=np.intp),
        via=np.array(via, dtype=bool),
        method="replanned",
        info=info,
        scalar_joint=traj._scalar_joint,
    )


def _compact(
    blocks: list[SegmentBlock], seg_block: list[int], seg_index: list[int]
) -> tuple[list[SegmentBlock], list[int], list[int]]:
    """One block per family and coefficient layout (degree, order), holding only
    the rows in use: rows are copied unchanged, so every segment evaluates bit for
    bit as before."""
    kinds: dict[tuple[str, int], list[int]] = {}
    for i, b in enumerate(blocks):
        # Merge only blocks of one family *and* one coefficient layout: padding a
        # lower degree/order changes the rounding of some evaluation paths.
        width = int(getattr(b, "coefficients", np.empty((0, 0))).shape[1])
        kinds.setdefault((b.kind, width), []).append(i)
    new_blocks: list[SegmentBlock] = []
    where: dict[tuple[int, int], tuple[int, int]] = {}
    for (kind, _), members in kinds.items():
        parts = []
        n_rows = 0
        for i in members:
            rows = sorted({r for b, r in zip(seg_block, seg_index, strict=True) if b == i})
            parts.append(blocks[i].take(rows))
            for k, r in enumerate(rows):
                where[(i, r)] = (len(new_blocks), n_rows + k)
            n_rows += len(rows)
        new_blocks.append(parts[0] if len(parts) == 1 else BLOCK_TYPES[kind].concatenate(parts))
    pairs = [where[(b, r)] for b, r in zip(seg_block, seg_index, strict=True)]
    return new_blocks, [p[0] for p in pairs], [p[1] for p in pairs]
