"""Time scaling within limits: :func:`scale_to_limits` (uniform, or per interval by
re-planning with the producer's method), and the producers' re-planner registry."""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from .._validation import as_choice, as_finite_scalar
from ..exceptions import IllConditionedError, InputError, LimitsError, UnlimitedQuantityWarning
from ..trajectory import Trajectory
from .check import _as_limits, _as_trajectory, _raise_positions, _unlimited, _with_info
from .extremes import _needed_factors
from .per_interval import _scale_per_interval
from .spec import Limits

__all__ = ["scale_to_limits", "SCALING_METHODS"]

FloatArray = NDArray[np.float64]

#: Values accepted by ``scale_to_limits(method=...)``.
SCALING_METHODS = ("uniform", "per_interval")


# ================================================================== scaling
def scale_to_limits(
    trajectory: Trajectory,
    limits: Limits,
    method: str = "uniform",
    *,
    shrink: bool | None = None,
    tolerance: float = 1e-3,
    max_iterations: int = 30,
    polish: bool | None = None,
) -> Trajectory:
    """The trajectory through the same via points, re-timed to respect `limits`.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory for ``'uniform'``; for ``'per_interval'`` one whose
        ``info['producer']`` can re-plan it (``cubic_spline``, ``trig_spline`` or a
        producer added with :func:`register_replanner`).
    limits : Limits
        At least one of velocity, acceleration and jerk limits. Position limits
        are not a time-scaling matter: they are checked on the result.
    method : {'uniform', 'per_interval'}
        * ``'uniform'``: the same path ``k`` times slower (``Trajectory.time_scaled``),
          with the exact smallest ``k = max_r max (peak_r / limit_r)**(1/r)`` over
          velocity (r=1), acceleration (r=2) and jerk (r=3), every joint and
          segment. Works for every trajectory, mixed ones included.
        * ``'per_interval'``: only the knot intervals whose segments violate are
          stretched, re-planning with the producer's method and options each
          time, until every limit holds (see Notes).
    shrink : bool, optional
        Whether the result may be faster than `trajectory`. Default (None) False for
        every method: the result is never faster than planned (intervals are only
        lengthened, the paper's "increase some of the spline times"; until issue 16
        ``'uniform'`` defaulted to True). ``shrink=True`` allows ``k < 1`` (uniform)
        and with ``'per_interval'`` frees every interval: the search then looks for
        the shortest timing through the via points with every interval at a limit.
    tolerance : float
        ``'per_interval'``: stop when every free interval uses at least
        ``1 - tolerance`` of its tightest limit. In (0, 0.5).
    max_iterations : int
        ``'per_interval'``: re-plans before giving up on tightness (the best
        feasible timing found so far is returned).
    polish : bool, optional
        ``'per_interval'``: finish with a local constrained minimisation of the
        total duration (SLSQP, see Notes). Default (None): whenever two or more
        intervals are free (one free interval at its limit is already optimal).
        ``False``: the fixed-point iteration alone (faster; typically 2-4x less
        planning time, durations up to ~25 % longer, see docs/limits.md).

    Returns
    -------
    Trajectory
        ``info['limits_scaling']`` records the method, the factor (uniform) or
        the interval factors ``h_new / h_old``, which intervals were stretched,
        the iterations and whether the search converged, and under ``'unlimited'``
        what had no limit and was left free (``('jerk',)``, ``'velocity of joint
        2'``, ``'position'``: see :attr:`LimitsCheck.unchecked`). Per interval, the
        producer's ``info['producer']``/``info['options']`` are kept, so the
        result can be scaled again.

    Warns
    -----
    UnlimitedQuantityWarning
        When `limits` leave the acceleration of some joint unlimited (a warning, not a
        refusal: robots.UR5E publishes no acceleration limit, and velocity-only scaling
        is a legitimate request; but the result may accelerate arbitrarily hard).

    Raises
    ------
    LimitsError
        Malformed `limits`, or no velocity, acceleration or jerk limit; limits for
        other joints (by count, or by name when both declare names).
    UnitError
        Limits and trajectory in declared units other than rad/deg that differ
        (rad <-> deg is converted exactly; the result keeps the trajectory's unit).
    IllConditionedError
        A uniform factor that double precision cannot carry out (e.g. limits 1e300).
    InfeasibleLimitsError
        Position limits crossed by the path; or (per interval) no timing found
        that meets the limits, e.g. fixed boundary velocities above the velocity
        limit (re-planning keeps the producer's boundary values, while uniform
        scaling divides them by ``k``).
    InputError
        Bad `method`, `tolerance`, `max_iterations`; per interval, a trajectory
        whose producer cannot re-plan it, or whose ``info`` does not reproduce it.

    Notes
    -----
    Time scaling ``t -> t_0 + k (t - t_0)`` divides derivative ``r`` by ``k**r``, so
    uniform scaling is exact: the limiting quantity ends exactly at its limit
    (rounding aside), the others below it.

    Per interval (the paper's Section 5 remedy), with knot intervals ``h_i``:

    1. *Needed local factor* ``f_i = max_r max (peak_r / limit_r)**(1/r)`` over the
       segments and joints of interval ``i``: the factor that would fix it if it
       could be scaled alone (exact law ``f ~ 1/h`` for one interval).
    2. Intervals with ``f_i > 1`` become *free* (with `shrink`, all are, and the
       search starts from the uniformly scaled timing). Free intervals take a
       Newton step in ``log h`` towards ``f_i = 1 - tolerance/2``, with the
       coupling between intervals (re-planning moves every knot velocity of a
       cubic) learnt by Broyden updates from the iterates and ``-I`` (the exact
       single-interval law) as the start; never below their original length
       unless `shrink`. The spline is re-planned with all joints on one time
       axis after every step.
    3. Safeguards: a step that makes the worst violation worse is retried at half
       length; after four halvings all free intervals are stretched alike (exact
       when all are free and the boundary values are zero); a timing the producer
       refuses (e.g. an ill-conditioned trigonometric segment) is retried
       shorter.
    4. Stop when no limit is violated and every free interval that is not at its
       lower bound has ``f_i >= 1 - tolerance``; or after `max_iterations`
       re-plans, or 10 re-plans without a shorter feasible timing.
    5. Tighten (step 7) the best timing, then polish it (`polish`; by default when
       two or more intervals are free): a local minimisation of ``sum(h)`` over the
       free intervals, warm-started from the best feasible timing found, by SLSQP in
       ``z = log(h / h_start)`` (objective tolerance 1e-4) within a trust region
       ``|z| <= log 2`` (and ``h >= h_original`` without `shrink`). The nonsmooth
       "largest usage <= 1" is split into one constraint per segment, joint and
       limited derivative, ``(peak / limit)**(1/r) <= 1``, each smooth while its
       extreme stays at one stationary point or end (entries below a quarter of the
       largest are left out: they cannot become active inside the trust region). The
       constraint Jacobian is a forward difference of re-planned splines evaluated
       at the extremes' *fixed* unit local times (envelope theorem: at an interior
       extreme the derivative in local time is 0), one re-plan per free interval and
       no new extreme search. The SLSQP point is then repaired with exact checks:
       every free interval stretched by the largest needed factor (exact when the
       producer is homogeneous, as a rest-to-rest cubic or an eq (7)-normalised
       trigonometric spline is), else the violating ones; kept only if shorter. This
       matters where the shortest timing has an interval *below* its own limits
       (shortening it would push a neighbour over through the spline's coupling):
       there is no fixed point "every interval at a limit" and step 2 stalls.
    6. If the polish won, tighten its result too.
    7. Tighten: a feasible timing whose largest needed factor is ``g < 1`` has
       its free intervals multiplied by ``g`` (not below their original length
       without `shrink`), verified exactly; kept if it passes. For a
       homogeneous producer with every interval free this puts the tightest
       limit at exactly 1.

    Guarantees: the result meets every limit (checked exactly, never assumed);
    it is never longer than the best feasible timing of the fixed-point
    iteration (``info['limits_scaling']['fixed_point_duration']``) nor than the
    result with ``polish=False`` (the polish starts from it, tightened); without
    `shrink`, an interval that never violated in any visited timing keeps its
    length (``interval_factors == 1.0``; knots before the first stretched
    interval keep their exact times) and no interval gets shorter; with
    `shrink`, the result is never longer than uniform scaling (the search
    starts there; if that start misses the limits by rounding or by the sampled
    extremes' accuracy bound, uniform scaling's factor padded by at most 1e-12 relative
    is kept as a fallback). A polished result is a local optimum of SLSQP (to its
    tolerance, inside the trust region), an unpolished converged fixed point
    has every free interval at one of its limits to within `tolerance`. Neither
    is a proven global minimum (polishing from other starts, the uniform timing
    or equal intervals, reached durations within 0.3 % on benchmark sets in a one-off
    experiment; for
    trigonometric splines eq (7)'s ``s = n pi / (m T_tot)`` couples every
    segment to the total duration, which the re-plans take into account).
    ``info['limits_scaling']`` says what was reached (``converged``,
    ``polished``, ``polish_replans``, ``tightened``).

    Examples
    --------
    >>> from splinetraj import check_limits, cubic_spline
    >>> traj = cubic_spline([0, 1, 2, 3], [0.0, 2.0, 1.0, 1.5])
    >>> lim = Limits(max_velocity=1.0, max_acceleration=2.0)
    >>> fast = scale_to_limits(traj, lim)
    >>> round(fast.duration, 4), check_limits(fast, lim).ok
    (8.3903, True)
    >>> local = scale_to_limits(traj, lim, method="per_interval")
    >>> check_limits(local, lim).ok, local.duration < fast.duration
    (True, True)
    """
    traj = _as_trajectory(trajectory)
    lim = _as_limits(limits)
    method = as_choice(method, "method", SCALING_METHODS)
    lim = lim.for_trajectory(traj)
    if not lim.derivative_orders:
        raise LimitsError(
            "`limits` need at least one of `max_velocity`, `max_acceleration`, `max_jerk` "
            "for time scaling"
        )
    if shrink is None:
        shrink = False  # the same default for every method: never faster than planned
    elif not isinstance(shrink, (bool, np.bool_)):
        raise InputError(f"`shrink` must be a bool or None; got {shrink!r}")
    _warn_unlimited(lim, traj)
    tol = as_finite_scalar(tolerance, "tolerance", positive=True)
    if tol >= 0.5:
        raise InputError(f"`tolerance` must be in (0, 0.5); got {tol!r}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or (
        max_iterations < 1
    ):
        raise InputError(f"`max_iterations` must be a positive integer; got {max_iterations!r}")
    if polish is not None and not isinstance(polish, (bool, np.bool_)):
        raise InputError(f"`polish` must be a bool or None; got {polish!r}")
    if method == "uniform":
        out = _scale_uniform(traj, lim, bool(shrink))
    else:
        out = _scale_per_interval(traj, lim, bool(shrink), tol, int(max_iterations), polish)
    record = {**out.info["limits_scaling"], "unlimited": _unlimited(lim, traj.n_joints)}
    return _with_info(out, {"limits_scaling": record}, like=traj)


def _warn_unlimited(lim: Limits, traj: Trajectory) -> None:
    """Warn when acceleration is left unlimited for some joint: the scaling then only
    sees velocity (and jerk) and may return an arbitrarily violent motion."""
    acc = lim.upper("acceleration", traj.n_joints)
    free = np.arange(traj.n_joints) if acc is None else np.flatnonzero(~np.isfinite(acc))
    if free.size:
        names = ", ".join(lim.joint_label(int(j), traj.joint_names) for j in free[:6])
        warnings.warn(
            f"`limits` leave the acceleration of {names} unlimited: the scaled trajectory "
            "may accelerate as hard as the other limits allow; give `max_acceleration` "
            "(a vendor may publish none, as for robots.UR5E)",
            UnlimitedQuantityWarning,
            stacklevel=3,
        )


def _scale_uniform(traj: Trajectory, lim: Limits, shrink: bool) -> Trajectory:
    _raise_positions(traj, lim)
    f = float(_needed_factors(traj, lim).max())
    if f == 0.0:  # nothing moves: every factor meets the limits
        f = 1.0
    k = f if shrink else max(f, 1.0)
    try:
        out = traj.time_scaled(k) if k != 1.0 else traj
    except IllConditionedError as exc:
        raise IllConditionedError(
            f"uniform scaling needs the factor k={k!r} (limits far from the motion's "
            f"scale?), which double precision cannot carry out: {exc}"
        ) from None
    return _with_info(
        out, {"limits_scaling": {"method": "uniform", "factor": k, "converged": True}}
    )

