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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_choice, as_float_array, check_finite
from ..exceptions import InputError, ReplanError
from ..segments import SegmentBlock
from ..trajectory import Trajectory
from .hermite_window import polynomial_window
from .trig_window import ORDERS, trig_window

__all__ = ["replace_via_point", "REPLACE_METHODS"]

FloatArray = NDArray[np.float64]

#: Values accepted by ``replace_via_point(method=...)``.
REPLACE_METHODS = ("trig", "quintic")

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
    if isinstance(order, bool) or order not in ORDERS or not isinstance(order, (int, np.integer)):
        raise InputError(f"`order` must be 3 or 4; got {order!r}")
    if not isinstance(equalize, (bool, np.bool_)):
        raise InputError(f"`equalize` must be True or False; got {equalize!r}")
    m = int(order)
    traj = trajectory
    bl = traj.breakpoints.tolist()
    via = traj.via_mask.tolist()
    vi = [i for i, v in enumerate(via) if v]
    n_knots = len(vi)
    k = _knot_index(index, n_knots)
    nj = traj.n_joints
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
        t_start = t_prev
        left = traj.knot_state(a, "left" if a > 0 else "right", m - 1)
    else:
        t_start = t_now
        j = bisect.bisect_left(bl, t_now)  # bl[j - 1] < now <= bl[j]
        if bl[j] == t_now:  # a breakpoint that is not a via point: its left limit
            left = traj.knot_state(j, "left", m - 1)
        else:
            left = np.reshape(traj.state(t_now, m - 1), (m, nj))
    d_given = None if derivatives is None else _as_derivatives(derivatives, m, nj)
    # ---- right end and the new knot time
    if final:
        t_end = t_knot
        if d_given is None:
            d_given = traj.knot_state(b, "left", m - 1)[1:]  # keep the end conditions
        right = None
        times: tuple[float, ...] = (t_start, t_end)
    else:
        c = vi[k + 1]
        t_end = bl[c]
        right = traj.knot_state(c, "right" if c < len(bl) - 1 else "left", m - 1)
        if equalize:
            t_knot = 0.5 * (t_start + t_end)
        times = (t_start, t_knot, t_end)
    # ---- the new segments
    block: SegmentBlock
    if method == "quintic":
        block, kd = polynomial_window(times, left, q_new, d_given, right, m)
    else:
        block, kd = trig_window(times, left, q_new, d_given, right, m)
    info: dict[str, Any] = {
        "producer": "replace_via_point",
        "base_method": traj.info.get("base_method", traj.method),
        "replaced_index": k,
        "replace_method": method,
        "order": m,
        "equalize": bool(equalize) and not final,
        "window": (t_start, t_end),
        "knot_time": times[-1] if final else t_knot,
        "knot_derivatives": kd,
    }
    return traj.splice(block, times, method="replanned", info=info)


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
