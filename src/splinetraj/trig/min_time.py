"""The shortest trigonometric spline through via points within every limit.

:func:`min_time_spline` times a rest-to-rest trigonometric spline of order ``m``
through the via points, in order, so that the motion is as short as it can find while
every limit holds: joint range, velocity, acceleration and jerk. Interval lengths and
knot derivatives are both free, and free knots (``via_mask`` False) inside the
intervals add segments whose positions are free too.

The family: every segment has the normalised length ``theta = pi / m`` (eq (7) applied
per segment: ``s_i = pi / (m h_i)``), so a segment's shape in unit local time
``u = x / h_i`` does not depend on its length; derivative ``r`` at ``u`` is
``h_i**-r sum_c U_c^(r)(u) h_i**c d_c`` over the Hermite data ``d_c`` of its two knots,
with one fixed basis ``U`` (measured: the choice of ``theta`` in 0.3..2.5 changes the
durations by < 1 %; ``theta <= pi`` keeps every segment at rest monotone).

The search (:mod:`splinetraj.trig._slp`, sequential linear programming in the
intervals and the knot data) stops at a local optimum of the discretised problem;
then the result is made exact:

the search point, stretched by ``1 + MARGIN`` and then uniformly (exact: derivative
``r`` scales as ``k**-r``) until velocity..jerk pass ``check_limits``, is the result;
if the joint range is crossed between the search's points, the knot data at these
times are chosen by the fixed-time QP of :mod:`splinetraj.trig.limited` (minimum jerk
within the limits, ``check_limits`` as the arbiter), the intervals stretched further
while it is infeasible.

``scale_to_limits(method='per_interval')`` refuses the result (its registered
re-planner says why): the knot data are the search's at its own times, where they
are nearly the only feasible ones, so no rule of the via times alone reproduces them
(tried: the fixed-time QP at the found times, infeasible within its margins on 3 of 3
Panda sets until the times were stretched 5-20 %). Uniform scaling keeps them and is
exact.

The result is a local optimum of the discretised problem (an LP step from the
converged point gains less than `tolerance`), not a proven global one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_joint_names, as_knots, as_order, as_times, as_unit
from ..exceptions import InfeasibleLimitsError, InputError, LimitsError
from ..limits.check import check_limits
from ..limits.replan import register_replanner
from ..limits.spec import QUANTITIES, Limits, limits_fields
from ..segments import SegmentBlock
from ..trajectory import Trajectory
from ._slp import MARGIN, Search, rest_to_rest
from .limited import FixedTimes, per_segment_block, solve_within_limits

__all__ = ["min_time_spline"]

FloatArray = NDArray[np.float64]

#: Orders accepted (rest to rest needs derivatives 1..m-1 at the ends; m = 2 cannot
#: bound the jerk at knots).
_ORDERS = (3, 4, 5, 6)

#: Largest number of free knots per interval.
_MAX_EXTRA = 8

#: Exact checks of the search's point, each followed by its exact uniform stretch.
_FINISH_ROUNDS = 4

#: Stretch factors tried, in turn, when the fixed-time QP is infeasible at the found timing.
_FINISH_STRETCH = (1.0, 1.001, 1.01, 1.05, 1.2, 1.5, 2.0, 4.0)


def min_time_spline(
    positions: ArrayLike,
    limits: Limits,
    *,
    order: int = 4,
    extra_knots: int = 1,
    times: ArrayLike | None = None,
    tolerance: float = 1e-2,
    max_iterations: int = 40,
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """The shortest rest-to-rest trigonometric spline through `positions` within `limits`.

    Parameters
    ----------
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Via points, passed in this order (n_knots >= 2), inside the joint range of
        `limits` if it has one. Unit: that of `limits` (radians for
        :mod:`splinetraj.robots`).
    limits : Limits
        Every limit is met exactly (``check_limits`` passes): joint range, velocity,
        acceleration and jerk; at least one of velocity, acceleration and jerk must be
        finite for a moving joint, or nothing bounds the speed.
    order : int
        Order ``m`` of the segments, 3..6 (4: jerk continuous). Derivatives
        ``1..m-1`` are zero at both ends.
    extra_knots : int
        Free knots inside every interval (0..8): their positions and derivatives are
        chosen by the search, ``via_mask`` is False there. Default 1 (measured in
        docs/limits.md: 5-15 % shorter than none on the benchmark sets).
    times : (n_knots,) array_like, optional
        Initial knot times (a starting timing for the search, whose start scales each
        interval to the limits; the result starts at ``times[0]``). Default: per
        interval the slowest joint's rest-to-rest time.
    tolerance : float
        Stop when a step shortens the motion by less than this fraction, or by less
        than twice it while the next step's gain, predicted from the last two, would be
        less (:mod:`splinetraj.trig._slp`). In (0, 0.1). Default 1e-2 (on the benchmark
        sets: 5e-3 gives motions 0.2-0.8 % shorter (median) with 2 LPs more per plan,
        1.5e-2 the same at 5 via points and 0.9 % longer at 10 with 1-2 fewer).
    max_iterations : int
        Largest number of LP steps of the search (>= 1).
    unit, joint_names : optional
        The unit of `positions` and the joint names (as in
        :func:`~splinetraj.cubic_spline`); `limits` are matched to them
        (:meth:`~splinetraj.Limits.for_trajectory`: rad <-> deg converted, joints by
        name). Default: those of `limits`. The result declares them.

    Returns
    -------
    Trajectory
        ``method`` ``f"trig{order}"``, via points at ``knot_times``, free knots in
        between (``via_mask`` False). ``info``: ``'producer'`` (``'min_time_spline'``),
        ``'options'`` (order, extra_knots, the limits: a record; per-interval
        scaling refuses the result, see the module docstring), ``'knot_derivatives'``
        (every breakpoint), ``'min_time'`` (iterations, LP solves, the durations of
        the start, the search and the result, and the stretch the exact finish
        needed) and ``'limits_plan'``.

    Raises
    ------
    InputError
        Bad positions, order, extra_knots, times, tolerance or max_iterations;
        positions that do not move.
    LimitsError
        `limits` malformed, for another number of joints, or without a velocity,
        acceleration or jerk limit that bounds a moving joint.
    InfeasibleLimitsError
        A via point outside the joint range.

    Notes
    -----
    The search and its measured quality are in the module docstring of
    :mod:`splinetraj.trig.min_time` and in docs/limits.md (durations against TOPP-RA and
    Drake on random Panda via points). Each segment is Definition 1's eq (5) with
    ``theta = pi / m``, i.e. its own eq (7) time scale ``s_i = pi / (m h_i)``.

    Examples
    --------
    >>> from splinetraj import Limits, check_limits
    >>> lim = Limits(max_velocity=1.0, max_acceleration=2.0, max_jerk=20.0,
    ...              min_position=-1.0, max_position=2.0)
    >>> traj = min_time_spline([0.0, 1.0, 0.5], lim)
    >>> check_limits(traj, lim).ok, traj.n_segments, traj.knot_positions.tolist()
    (True, 4, [0.0, 1.0, 0.5])
    """
    q_in = as_float_array(positions, "positions")
    if q_in.ndim not in (1, 2) or q_in.shape[0] < 2:
        raise InputError(
            f"`positions` must have shape (n_knots,) or (n_knots, n_joints) with n_knots >= 2; "
            f"got shape {q_in.shape}"
        )
    q, scalar = as_knots(q_in, q_in.shape[0], "positions")
    nj = q.shape[1]
    if not isinstance(limits, Limits):
        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}")
    lim = limits._matched(nj, as_unit(unit), as_joint_names(joint_names, nj))
    names = as_joint_names(joint_names, nj) or lim.joint_names
    m = as_order(order, "order", _ORDERS[0], _ORDERS[-1])
    extra = as_order(extra_knots, "extra_knots", 0, _MAX_EXTRA)
    iters = as_order(max_iterations, "max_iterations", 1, 10_000)
    tol_arr = as_float_array(tolerance, "tolerance")
    if tol_arr.ndim != 0 or not (0.0 < float(tol_arr) < 0.1):
        raise InputError(f"`tolerance` must be a scalar in (0, 0.1); got {tolerance!r}")
    tol = float(tol_arr)
    t0 = 0.0
    dq = np.diff(q, axis=0)
    moving = np.any(dq != 0.0, axis=0)
    if not moving.any():
        raise InputError("`positions` do not move: every via point is the same, nothing to time")
    v, a, j = (np.full(nj, np.inf) if getattr(lim, f"max_{n}") is None
               else np.broadcast_to(getattr(lim, f"max_{n}"), (nj,)).astype(float)
               for n in ("velocity", "acceleration", "jerk"))
    # asymmetric limits: the tighter side bounds the rest-to-rest estimate
    for arr, name in ((v, "velocity"), (a, "acceleration"), (j, "jerk")):
        lo_q = lim.lower(name, nj)
        if lo_q is not None:
            np.minimum(arr, np.abs(lo_q), out=arr)
    bounded = np.isfinite(v) | np.isfinite(a) | np.isfinite(j)
    if np.any(moving & ~bounded):
        jj = int(np.flatnonzero(moving & ~bounded)[0])
        raise LimitsError(
            f"{lim.joint_label(jj, names)} moves but has no finite velocity, acceleration or "
            "jerk limit: nothing bounds how fast it may go, so there is no shortest motion"
        )
    if lim.max_position is not None:
        lo_p, hi_p = lim.lower("position", nj), lim.upper("position", nj)
        assert lo_p is not None and hi_p is not None
        bad = (q < lo_p) | (q > hi_p)
        if bad.any():
            k, jj = (int(x) for x in np.argwhere(bad)[0])
            raise InfeasibleLimitsError(
                f"via point {k} of {lim.joint_label(jj, names)} is {float(q[k, jj])!r}, outside "
                f"the joint range [{float(lo_p[jj])!r}, {float(hi_p[jj])!r}]"
            )
    if times is not None:
        t_in = as_times(times, "times")
        if t_in.size != q.shape[0]:
            raise InputError(
                f"`times` must hold one time per via point ({q.shape[0]}); got {t_in.size}"
            )
        t0 = float(t_in[0])
    h_default = rest_to_rest(dq, v[None, :], a[None, :], j[None, :]).max(axis=1)
    h_default = np.maximum(h_default, 1e-3 * float(h_default.max()))
    search = Search(q, lim, m, extra, h_default)
    search.start()
    if times is not None:
        # the given timing starts the search unless the default start is shorter (a
        # very uneven timing, scaled to the limits, can start far away: measured in
        # tests/trig/test_min_time.py)
        given = Search(q, lim, m, extra, np.diff(t_in))
        given.start()
        if float(given.h.sum()) <= float(search.h.sum()):
            search = given
    stats = search.run(tol, iters)
    options = {"order": m, "extra_knots": extra, "limits": limits_fields(lim)}
    g = 1.0 + MARGIN
    for check_round in range(1, _FINISH_ROUNDS + 1):
        h, d = search.scaled(search.h, search.d, g)
        breaks = t0 + np.concatenate([[0.0], np.cumsum(h)])
        traj = _trajectory(breaks, search.via, d, m, scalar, options, {})
        report = check_limits(traj, lim)
        stats.update(finish_stretch=g, duration=float(breaks[-1] - breaks[0]),
                     finish="search point")
        if report.ok:
            # the checked segments themselves (the block is immutable; its derivative
            # tables, computed by the check, come along)
            return _trajectory(breaks, search.via, d, m, scalar, options,
                               {"min_time": stats, "limits_plan": {"check_rounds": check_round}},
                               block=traj.blocks[0]).labelled(unit=lim.unit, joint_names=names)
        if any(v.quantity == "position" for v in report.violations):
            break
        # velocity..jerk only: the exact uniform factor (derivative r scales as k**-r)
        f = max(v.ratio ** (1.0 / QUANTITIES.index(v.quantity)) for v in report.violations)
        g *= f * (1.0 + 1e-12)
    # the joint range is crossed between the search's points: choose the knot data at
    # these times by the exact fixed-time QP (minimum jerk within the limits)
    last: InfeasibleLimitsError | None = None
    for stretch in _FINISH_STRETCH:
        h, d = search.scaled(search.h, search.d, g * stretch)
        breaks = t0 + np.concatenate([[0.0], np.cumsum(h)])
        stats.update(finish_stretch=g * stretch, duration=float(breaks[-1] - breaks[0]),
                     finish="fixed-time QP")
        try:
            return _plan_at(breaks, search.via, d, ~search.free, m, lim, scalar,
                            options=options, start=d, extra_info={"min_time": stats}
                            ).labelled(unit=lim.unit, joint_names=names)
        except InfeasibleLimitsError as exc:
            last = exc
    raise InfeasibleLimitsError(  # pragma: no cover - not reached on the benchmark sets
        f"min_time_spline: the exact finish failed even with the found timing stretched "
        f"{_FINISH_STRETCH[-1]}x: {last}"
    )


def _refuse_replanning(*args: Any, **options: Any) -> Trajectory:
    """The re-planner registered for ``min_time_spline``: it refuses, saying why."""
    raise InputError(
        "a min_time_spline result cannot be re-planned per interval: its knot data come "
        "from the search at its own times, where they are (nearly) the only feasible ones "
        "(the shortest timing leaves no room), so no rule of the via times alone gives it "
        "back, and the fixed-time QP at those times is infeasible within its 1e-9 margins "
        "(measured: 3 of 3 Panda sets needed 5-20 % more time); use method='uniform' (it "
        "keeps the knot data: exact), or plan again with min_time_spline(positions, "
        "new_limits, times=trajectory.knot_times) for other limits"
    )


def _trajectory(breaks: FloatArray, via: NDArray[np.bool_], d: FloatArray, m: int,
                scalar: bool, options: dict[str, Any], extra_info: dict[str, Any],
                block: SegmentBlock | None = None) -> Trajectory:
    """The family's segments at `breaks` with knot data `d` (`block`: those segments,
    already made)."""
    if block is None:
        h = np.diff(breaks)
        theta = np.full(h.size, math.pi / m)
        block = per_segment_block(theta, theta / h, d, m)
    info = {"producer": "min_time_spline", "options": options,
            "knot_derivatives": np.array(d), **extra_info}
    return Trajectory._trusted(np.array(breaks, dtype=np.float64), block, via=via.copy(),
                               method=f"trig{m}", info=info, scalar_joint=scalar)


def _plan_at(breaks: FloatArray, via: NDArray[np.bool_], d: FloatArray,
             pinned: NDArray[np.bool_], m: int, lim: Limits, scalar: bool,
             options: dict[str, Any], start: FloatArray | None,
             extra_info: dict[str, Any] | None = None) -> Trajectory:
    """Minimum-jerk knot data of the family at `breaks` within `lim` (exact), with the
    entries `pinned` (S+1, m) of `d` fixed."""
    h = np.diff(breaks)
    n_seg = h.size
    theta = np.full(n_seg, math.pi / m)
    scale = theta / h
    nj = d.shape[2]
    mask = np.repeat(pinned[:, :, None], nj, axis=2)
    ft = FixedTimes(breaks=breaks, theta=theta, scale=scale, order=m, cost_theta=theta,
                    cost_scale=scale, cost_order=m, power=3, mask=mask,
                    values=np.where(mask, d, 0.0))
    kd, block, report = solve_within_limits(ft, lim, start=start)
    info = {"producer": "min_time_spline", "options": options, "knot_derivatives": kd,
            "limits_plan": report, **(extra_info or {})}
    return Trajectory._trusted(np.array(breaks, dtype=np.float64), block, via=via.copy(),
                               method=f"trig{m}", info=info, scalar_joint=scalar)


register_replanner("min_time_spline", _refuse_replanning)
