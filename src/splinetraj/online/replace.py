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

import threading
import weakref
from collections import OrderedDict
from functools import partial
from typing import Any

from numpy.typing import ArrayLike

from ..limits.spec import Limits
from ..trajectory import Trajectory
from .replanner import REPLACE_METHODS, Replanner, release, resume, thread_replanner

__all__ = ["replace_via_point", "REPLACE_METHODS", "RECENT_TRAJECTORIES"]

#: Per thread, `replace_via_point` keeps the replanners of this many recent
#: trajectories (its arguments and its results; held weakly: an entry goes with its
#: trajectory).
RECENT_TRAJECTORIES = 4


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
    limits: Limits | None = None,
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
    limits : Limits, optional
        Actuator limits the new window must meet, exactly as
        :func:`~splinetraj.check_limits` judges: if its times cannot, the window's
        intervals (after `now`) are stretched by the least common factor that works
        and the rest of the trajectory follows that much later
        (``info['added_time']``); see :class:`~splinetraj.online.Replanner`.

    Returns
    -------
    Trajectory
        ``method='replanned'``. Bit-for-bit the old trajectory before the window's
        start and after ``t_{i+1}`` (it reuses the old segment blocks). ``info``
        holds ``'base_method'``, ``'replaced_index'``, ``'replace_method'``,
        ``'order'``, ``'window'`` ((start, end) s), ``'knot_time'`` (the new knot's
        time: with `equalize` it moves) and ``'original_knot_time'``,
        ``'knot_derivatives'`` ((m, n_joints): derivatives 0..m-1 at the new knot),
        ``'added_time'`` (s the window was stretched by to meet `limits`; 0 otherwise)
        and ``'window_stretch'`` (the factor).

    Raises
    ------
    ReplanError
        The knot is already passed (``now >= t_i``); nothing is changed.
    InfeasibleLimitsError
        With `limits`: the state at the window's start or end, or the new position,
        already violates them, or no stretch up to ``MAX_WINDOW_STRETCH`` works.
    LimitsError
        `limits` is not a :class:`~splinetraj.Limits` or is for other joints.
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
    if order.__class__ is int and equalize.__class__ is bool and method.__class__ is str:
        key = (order, equalize, method, id(limits))
        planner = _recent_planner(trajectory, key, limits)
        try:
            new = planner.replace(index, position, now=now, derivatives=derivatives)
        finally:  # kept without its trajectory and result: they may be collected
            record = release(planner)
        _remember(new, key, limits, planner, record)
        return new
    planner = thread_replanner(trajectory, order, equalize, method, limits)
    return planner.replace(index, position, now=now, derivatives=derivatives)


def _recent_planner(trajectory: Trajectory, key: tuple[int, bool, str, int],
                    limits: Limits | None) -> Replanner:
    """This thread's replanner for `trajectory` with these options (`key`): the one
    kept since an earlier call on it, or moved on from the one whose replacement made
    it (its look-ups carried), or a new one; kept as the most recent."""
    recent = _RECENT.__dict__.get("planners")
    if recent is None:
        recent = _RECENT.planners = OrderedDict()
    full = (id(trajectory), *key)
    got = recent.pop(full, None)
    if got is not None and got[0]() is trajectory and got[1] is limits:
        ref = got[0]
        planner = resume(got[2], trajectory, got[3])
    else:  # new, or an entry of a trajectory since collected (its id reused)
        order, equalize, method, _ = key
        planner = thread_replanner(trajectory, order, equalize, method, limits)
        ref = weakref.ref(trajectory, partial(_forget, recent, full))
    recent[full] = (ref, limits, planner, None)
    return planner


def _remember(new: Trajectory, key: tuple[int, bool, str, int], limits: Limits | None,
              planner: Replanner, record: tuple[Any, ...] | None) -> None:
    """Keep `planner` (released; whose replacement `record` made `new`) for calls on
    `new`."""
    recent = _RECENT.planners
    full = (id(new), *key)
    recent[full] = (weakref.ref(new, partial(_forget, recent, full)), limits, planner, record)
    while len(recent) > RECENT_TRAJECTORIES:
        recent.popitem(last=False)


def _forget(recent: OrderedDict[Any, Any], key: tuple[Any, ...], ref: Any) -> None:
    """Drop the entry of a collected trajectory (from whichever thread collects it)."""
    got = recent.get(key)
    if got is not None and got[0] is ref:
        recent.pop(key, None)


#: Per thread: ``(id(trajectory), order, equalize, method, id(limits))`` -> (weak
#: reference to the trajectory, the limits, its replanner (kept without trajectory
#: or result) or the one whose last replacement made it, that replacement's window
#: or None), oldest first; an entry goes with its trajectory. Only options of the
#: exact types are kept, so that every entry's were validated by the replanner.
_RECENT = threading.local()
