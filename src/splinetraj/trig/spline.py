"""Trigonometric splines through via points: the producers of the trigonometric family.

:func:`trig_segments` builds segments from given end data; :func:`trig_spline` chooses
the knot derivatives in closed form (:mod:`splinetraj.trig.knots`) or takes them
given. Both return a :class:`~splinetraj.Trajectory` of one
:class:`~splinetraj.trig.TrigonometricBlock`.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
    overflow_guard,
)
from ..exceptions import InputError, LimitsError, OvershootWarning
from ..limits.replan import register_replanner
from ..trajectory import Trajectory
from ._kernels import MAX_ORDER, MIN_ORDER
from .block import TrigonometricBlock, build_block, default_scale, range_safe_scale
from .knots import (
    DEFAULT_OPTIMIZE_WITH,
    OBJECTIVES,
    OPTIMIZE_WITH,
    solve_knot_derivatives,
    spline_block,
)

__all__ = ["trig_segments", "trig_spline", "default_time_scale", "DEFAULT_OPTIMIZE_WITH"]

FloatArray = NDArray[np.float64]

#: `trig_spline` warns (:class:`~splinetraj.exceptions.OvershootWarning`) when a joint
#: leaves the range of an interval's two via points by more than this multiple of the
#: span of all its via points. In `benchmarks/study_optimize_with.py`'s cases
#: (docs/trig.md, "Default") the clamped cubic reaches 0.93 of the span on 600 random
#: cases and 1.06 on the paper's Example II/III intervals, 'equal' at most 0.37 and
#: 'actual' 4.2 on Example II/III (500 deg), over 1 in 4.7 % of the cases with intervals
#: unrelated to the moves and in none with intervals proportional to the moves.
OVERSHOOT_WARNING_RATIO = 1.0

#: Interior samples per segment of the overshoot check (a lower bound of the overshoot,
#: so the check never warns falsely; a bump past the span spans several samples).
_OVERSHOOT_SAMPLES = 7

#: Set while `_warn_overshoot` plans the other `optimize_with` for its message (per thread).
_REPLANNING = threading.local()


def default_time_scale(times: ArrayLike, order: int = 4) -> float:
    """Eq (7): ``s = n pi / (m T_tot)`` rad/s, so that equal intervals get ``theta = pi/m``.

    Examples
    --------
    >>> round(default_time_scale([0, 2, 4, 6, 8], 4), 6)  # Example I: pi/8 rad/s
    0.392699
    """
    t = as_times(times, "times")
    m = as_order(order, "order", MIN_ORDER, MAX_ORDER)
    return default_scale(t, m)


def _trajectory(
    t: FloatArray, block: TrigonometricBlock, m: int, scalar: bool, info: dict[str, Any],
    labels: tuple[str | None, tuple[str, ...] | None], finite: bool = False,
) -> Trajectory:
    traj = Trajectory._trusted(
        t,  # validated by as_times, which returns a fresh array
        block,
        method=f"trig{m}",
        info=info,
        scalar_joint=scalar,
        unit=labels[0],
        joint_names=labels[1],
    )
    if not finite:  # else proven by `TrigonometricBlock.screen` on these very segments
        traj._require_finite("the knot data (`times`, positions and derivatives, `time_scale`)")
    return traj


def _warn_overshoot(t: FloatArray, q: FloatArray, block: TrigonometricBlock, mode: str,
                    replan: Callable[[str], TrigonometricBlock]) -> bool:
    """OvershootWarning if the chosen knot derivatives carry a joint past its via points
    by more than OVERSHOOT_WARNING_RATIO times their span; `replan(other_mode)` builds
    the block of the other `optimize_with` for the message (only when warning). The
    sampled check runs only when the bound of `TrigonometricBlock.screen` does not rule
    it out; returns whether the screen proved the segments' position..jerk finite."""
    if getattr(_REPLANNING, "active", False):  # the other choice, for a message: no check
        return False
    bound, _, finite = block.screen(q, t[1:] - t[:-1])
    if bound <= OVERSHOOT_WARNING_RATIO:  # no sample can exceed it
        return finite
    ratio, i, j = block.overshoot_ratio(t, q, _OVERSHOOT_SAMPLES)
    if ratio <= OVERSHOOT_WARNING_RATIO:
        return finite
    span = float(q[:, j].max() - q[:, j].min())
    other = "equal" if mode == "actual" else "actual"
    _REPLANNING.active = True
    try:
        alt, _, alt_j = replan(other).overshoot_ratio(t, q, _OVERSHOOT_SAMPLES)
    finally:
        _REPLANNING.active = False
    h = np.diff(t)
    warnings.warn(
        f"trig_spline(optimize_with={mode!r}): joint {j} leaves the range of the via points "
        f"of interval {i} ([{t[i]:.6g}, {t[i + 1]:.6g}] s) by at least {ratio * span:.3g} "
        f"(position unit), {ratio:.2g}x the span {span:.3g} of its via points (intervals from "
        f"{h.min():.3g} to {h.max():.3g} s); with optimize_with={other!r} the worst is "
        f"{alt:.2g}x (joint {alt_j}). Choose optimize_with (CLI --optimize-with), re-time "
        "the via points, or plan within position limits (limits=, CLI --limits)",
        OvershootWarning,
        stacklevel=3,
    )
    return finite


def trig_segments(
    times: ArrayLike,
    knot_derivatives: ArrayLike,
    order: int = 4,
    *,
    time_scale: float | None = None,
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """Trigonometric segments of order `order` through given knot derivatives (Definition 1).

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
    m = as_order(order, "order", MIN_ORDER, MAX_ORDER)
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
    s = as_time_scale(time_scale)
    if s is None:
        s = default_scale(t, m)
    labels = (as_unit(unit), as_joint_names(joint_names, kd.shape[2]))
    with overflow_guard():  # the result is checked for finiteness
        block = build_block(np.diff(t), kd, m, s)
    info = {"producer": "trig_segments", "knot_derivatives": kd.copy(), "time_scale": s}
    return _trajectory(t, block, m, scalar, info, labels)


def trig_spline(
    times: ArrayLike,
    positions: ArrayLike,
    order: int = 4,
    derivatives: ArrayLike | None = None,
    *,
    objective: str | None = None,
    optimize_with: str = DEFAULT_OPTIMIZE_WITH,
    start_derivatives: ArrayLike | None = None,
    end_derivatives: ArrayLike | None = None,
    optimize_order: int | None = None,
    time_scale: float | None = None,
    limits: Any = None,
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """Trigonometric spline of order `order` through via points (paper Section 2.3).

    Position and derivatives ``1 .. order-1`` are continuous (order 4: jerk
    too). The knot derivatives are either given or chosen to minimise an
    objective in closed form (:func:`~splinetraj.min_jerk_derivatives`).

    Parameters
    ----------
    times : (n_knots,) array_like
        Strictly increasing knot times, seconds.
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Knot positions (radians or degrees; results in the same unit).
    order : int
        ``m`` in 2..6 (3 and 4 are the paper's).
    derivatives : array_like, optional
        The values of derivatives ``1 .. order-1`` at every knot, shape
        (n_knots, order-1, n_joints) (or (n_knots, order-1) for 1-D positions),
        real-time units (position / s**r). Default: chosen by `objective`. (A
        string, ``'min_jerk'`` or ``'min_acceleration'``, is the deprecated spelling
        of `objective`: DeprecationWarning.)
    objective : {'min_jerk', 'min_acceleration'}, optional
        Minimum integral of squared jerk / acceleration (the spelling of
        :func:`~splinetraj.min_jerk_derivatives`); default ``'min_jerk'``. With given
        `derivatives` it only chooses what ``info['cost']`` reports.
    optimize_with : {'equal', 'actual'}
        Intervals used in the optimisation: ``'equal'`` treats every interval as
        ``T_tot / n`` (the paper's recommendation, Examples II and IV) and builds
        on the real intervals with those real-time derivative values;
        ``'actual'`` (default) optimises the spline that is built (Example III): the
        true minimum of the objective. Measured (docs/trig.md, "Default"): on uneven
        intervals ``'actual'`` keeps peak acceleration within 1.5x the clamped cubic's
        and the jerk integral within 2x (median), while ``'equal'`` overshoots less but
        raises peak acceleration up to 24x the cubic's (median jerk integral 6-97x the
        cubic's for spreads max(h)/min(h) >= 1.5). ``'actual'`` can overshoot the via
        points where a long interval follows short ones with large moves (Example
        III: 500 deg); check with :func:`splinetraj.metrics.overshoot` or position
        limits.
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
        ``s`` in rad/s; default eq (7) ``n pi / (m T_tot)`` for each order used. With
        a joint range in `limits`, the default is capped at ``pi / h_max`` (the
        longest interval) so that every segment has ``theta <= pi``: zero knot
        derivatives then keep each segment between its knots, so the range can
        always be met (used for the objective and the built spline alike; it
        differs from eq (7) only when an interval is longer than ``order`` times
        the mean interval; ``info['time_scale']`` says which was used).
    limits : Limits, optional
        Choose the knot derivatives within these limits (joint range, velocity,
        acceleration, jerk; only with an objective): the same objective, minimised
        subject to the limits on the returned spline, exactly (``check_limits``
        passes; :mod:`splinetraj.trig.limited`). When the unconstrained optimum
        meets them it is returned unchanged. The times stay as given; limits they
        cannot meet raise :class:`~splinetraj.exceptions.InfeasibleLimitsError`.

    Returns
    -------
    Trajectory
        ``method`` ``f"trig{order}"``. ``info``: ``'producer'`` (``'trig_spline'``),
        ``'options'`` (JSON-able keyword arguments to re-plan with new times),
        ``'knot_derivatives'`` (n_knots, order, n_joints), ``'cost'`` (n_joints,):
        the exact objective of the returned trajectory (squared jerk when the
        derivatives were given), ``'objective'`` and ``'time_scale'`` (rad/s); with
        `limits`, ``'limits_plan'`` (``'constrained'``: whether a limit was active,
        the solver, rounds of the exact check, QP solves, constraints per joint) and
        ``options['limits']`` (plain lists: ``scale_to_limits(method='per_interval')``
        re-plans within them).

    Raises
    ------
    InputError
        Bad times, positions, derivative arrays, options; end derivatives
        together with given derivatives; ``optimize_order < order``; a segment with
        ``theta >= 2 pi``.
    IllConditionedError
        A segment too close to ``2 pi`` for its order (names the segment and theta).
    LimitsError
        `limits` malformed, for another number of joints, or given with a
        `derivatives` array.
    InfeasibleLimitsError
        No knot derivatives meet `limits` at these times: names the joint, the
        quantity, the segment and the time of the binding constraint.

    Warns
    -----
    OvershootWarning
        The chosen knot derivatives carry a joint beyond the two via points of an
        interval by more than `OVERSHOOT_WARNING_RATIO` (1.0) times the span (max - min)
        of that joint's via points, sampled at 7 interior points per segment; the
        message says what the other `optimize_with` gives there. Not checked with
        given `derivatives` or with `limits` (the limits say what is acceptable).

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
    t = as_times(times, "times")
    q, scalar = as_knots(positions, t.size, "positions")
    nj = q.shape[1]
    labels = (as_unit(unit), as_joint_names(joint_names, nj))
    lim = None
    if limits is not None:
        from ..limits.spec import limits_argument

        lim = limits_argument(limits, nj, *labels)
    m = as_order(order, "order", MIN_ORDER, MAX_ORDER)
    mode = as_choice(optimize_with, "optimize_with", OPTIMIZE_WITH)
    s_given = as_time_scale(time_scale)
    options: dict[str, Any] = {"order": m, "optimize_with": mode, "time_scale": s_given}
    block: TrigonometricBlock | None = None
    if s_given is None and lim is not None and lim.max_position is not None:
        # every segment theta <= pi, where zero knot derivatives make it monotone: the
        # joint range is then always feasible (docs/limits.md); eq (7) unless it exceeds
        s_given = range_safe_scale(t, m)
    s = default_scale(t, m) if s_given is None else s_given
    if isinstance(derivatives, str):  # the deprecated spelling of `objective`
        warnings.warn(
            "trig_spline(derivatives='min_jerk'|'min_acceleration') is deprecated; pass "
            "objective=... (derivatives= is for given knot derivatives)",
            DeprecationWarning,
            stacklevel=2,
        )
        if objective is not None:
            raise InputError("give `objective`, not also a string `derivatives`")
        objective = as_choice(derivatives, "derivatives", tuple(OBJECTIVES))
        derivatives = None
    objective = "min_jerk" if objective is None else as_choice(
        objective, "objective", tuple(OBJECTIVES)
    )
    if derivatives is None:
        mo = m if optimize_order is None else as_order(
            optimize_order, "optimize_order", MIN_ORDER, MAX_ORDER
        )
        if mo < m:
            raise InputError(f"`optimize_order` must be >= `order`={m}; got {optimize_order!r}")
        ends = [_as_end_derivatives(start_derivatives, "start_derivatives", m, mo, nj),
                _as_end_derivatives(end_derivatives, "end_derivatives", m, mo, nj)]
        end_values = np.zeros((2, mo, nj))  # ends pinned, interior free
        end_values[0, 1:], end_values[1, 1:] = ends
        p = OBJECTIVES[objective]
        with overflow_guard():
            kd_opt, cost, exact = solve_knot_derivatives(
                t, q, mo, p, mode, None, end_values, s_given, m
            )
            if lim is None:  # built under the same guard: one np.errstate entered, not two
                block, cost = spline_block(t, kd_opt, m, p, s, cost, exact)
        if lim is not None:
            from .limited import plan_trig

            kd_lim, _, plan_report = plan_trig(
                t, q, mo, p, mode, None, end_values, s_given, m, lim, kd_opt, None
            )
            if plan_report["constrained"]:
                kd_opt, exact = kd_lim, False
        kd = kd_opt if mo == m else np.array(kd_opt[:, :m])  # kd_opt is fresh
        options.update(
            objective=objective, optimize_order=mo,
            start_derivatives=ends[0][: m - 1].tolist(), end_derivatives=ends[1][: m - 1].tolist(),
        )
    else:
        if lim is not None:
            raise LimitsError(
                "`limits` apply to an objective: the given `derivatives` array leaves "
                "nothing to choose"
            )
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
                f"`derivatives` must be an array of shape {want} (knots, derivatives "
                f"1..{m - 1}, joints); got shape {given.shape}"
            )
        check_finite(given, "derivatives")
        kd = np.concatenate([q[:, None, :], given], axis=1)
        cost, exact = np.empty(0), False
        options.update(derivatives=given.tolist(), objective=objective, optimize_order=None,
                       start_derivatives=None, end_derivatives=None)
    if block is None:
        with overflow_guard():
            block, cost = spline_block(t, kd, m, OBJECTIVES[objective], s, cost, exact)
    finite = False
    if derivatives is None and lim is None:
        def replan(other: str) -> TrigonometricBlock:
            alt = trig_spline(t, q, m, objective=objective, optimize_with=other,
                              start_derivatives=ends[0][: m - 1], end_derivatives=ends[1][: m - 1],
                              optimize_order=mo, time_scale=s_given)
            return cast(TrigonometricBlock, alt.blocks[0])

        finite = _warn_overshoot(t, q, block, mode, replan)
    info = {
        "producer": "trig_spline",
        "options": options,
        "knot_derivatives": kd,
        "cost": cost,
        "objective": objective,
        "time_scale": s,
    }
    if lim is not None:
        from ..limits.spec import limits_fields

        options["limits"] = limits_fields(lim)
        info["limits_plan"] = plan_report
    return _trajectory(t, block, m, scalar, info, labels, finite)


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


def _replan(times: ArrayLike, positions: ArrayLike, **options: Any) -> Trajectory:
    """`trig_spline` for per-interval time scaling, also reading the options of files
    saved before ``objective=`` existed (``derivatives='min_jerk'``), without a warning."""
    given = options.get("derivatives")
    if isinstance(given, str):
        options = {**options, "objective": given, "derivatives": None}
    return trig_spline(times, positions, **options)


register_replanner("trig_spline", _replan)
