"""Figures of merit of a trajectory: overshoot, peaks and integrals of squares.

These are the numbers by which the paper compares its methods (Sections 3 and
5): how far the position leaves the range of the knots it connects, how large
velocity, acceleration and jerk get, and the integrals of the squared jerk
(the objective of the knot optimisation) and of the squared acceleration (a
measure of actuator effort).

Every function works per joint on any :class:`~splinetraj.Trajectory`
(polynomial, trigonometric or mixed segments), optionally over a window
``[t_a, t_b]`` of its domain, and returns ``(n_joints,)`` (a float for a
trajectory built from 1-D knots).

Accuracy
--------
* Extrema: each segment is sampled at :data:`SAMPLES_PER_SEGMENT` points
  (both ends included, taken from the segment itself, i.e. one-sided limits at
  knots) and every sampled local maximum is refined by bounded Brent search
  on its bracket. The result agrees with the true extremum to far better than
  1e-6 relative (the tests check 1e-9 against closed forms).
* Integrals: Gauss-Legendre quadrature per segment, doubling the number of
  nodes (from 16) until two successive results agree to 1e-14 relative. For
  polynomial segments the first rule is already exact (16 nodes integrate
  degree 31 exactly); trigonometric segments are entire functions for which
  the rule converges geometrically.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from ._quadrature import gauss_legendre
from ._validation import as_finite_scalar
from .exceptions import InputError, TimeDomainError
from .trajectory import Trajectory

__all__ = [
    "FIGURES_OF_MERIT",
    "overshoot",
    "peak_velocity",
    "peak_acceleration",
    "peak_jerk",
    "jerk_integral",
    "acceleration_integral",
    "figures_of_merit",
]

FloatArray = NDArray[np.float64]

#: Names of the figures of merit, in the order of the paper's discussion.
FIGURES_OF_MERIT = (
    "overshoot",
    "peak_velocity",
    "peak_acceleration",
    "peak_jerk",
    "jerk_integral",
    "acceleration_integral",
)

#: Samples per segment before the Brent refinement of the extrema.
SAMPLES_PER_SEGMENT = 129

_QUAD_START = 16
_QUAD_MAX = 2048
_QUAD_RTOL = 1e-14

Window = tuple[float, float] | None
SegmentFn = Callable[[FloatArray, int], FloatArray]


# ----------------------------------------------------------------- helpers
def _check_trajectory(traj: object) -> Trajectory:
    if not isinstance(traj, Trajectory):
        raise InputError(f"`trajectory` must be a splinetraj Trajectory; got {type(traj).__name__}")
    return traj


def _window(traj: Trajectory, window: Window) -> tuple[float, float]:
    if window is None:
        return traj.t_start, traj.t_end
    try:
        t_a, t_b = window
    except (TypeError, ValueError):
        raise InputError(f"`window` must be a pair (t_a, t_b) in seconds; got {window!r}") from None
    t_a = as_finite_scalar(t_a, "window[0]")
    t_b = as_finite_scalar(t_b, "window[1]")
    if not t_a < t_b:
        raise InputError(f"`window` must satisfy t_a < t_b; got window=({t_a!r}, {t_b!r})")
    if t_a < traj.t_start or t_b > traj.t_end:
        raise TimeDomainError(
            f"`window` must lie in the trajectory's domain [{traj.t_start!r}, {traj.t_end!r}] s; "
            f"got window=({t_a!r}, {t_b!r})"
        )
    return t_a, t_b


def _segment_fn(traj: Trajectory, seg: int) -> SegmentFn:
    """Derivative ``d`` of segment `seg` at local times ``x`` -> (n, n_joints).

    Evaluates the segment's own formula, so the ends give one-sided limits.
    """

    def f(x: FloatArray, d: int) -> FloatArray:
        return traj.evaluate_segment(seg, x, d)

    return f


def _pieces_in(traj: Trajectory, t_a: float, t_b: float) -> list[tuple[int, float, float]]:
    """Segments overlapping ``[t_a, t_b]`` as (segment, local start, local end)."""
    br = traj.breakpoints
    out = []
    for i in range(traj.n_segments):
        lo, hi = max(br[i], t_a), min(br[i + 1], t_b)
        if hi > lo:
            out.append((i, float(lo - br[i]), float(hi - br[i])))
    return out


def _max_on(f: SegmentFn, d: int, xa: float, xb: float, sign: float) -> FloatArray:
    """Per joint, the maximum of ``sign * f^(d)`` over ``[xa, xb]``."""
    x = np.linspace(xa, xb, SAMPLES_PER_SEGMENT)
    g = sign * f(x, d)  # (n, nj)
    best = g.max(axis=0)
    # Sampled local maxima (strict on the left, so flat pieces give no candidates);
    # an end sample that beats its neighbour is a candidate too, since the true
    # maximum may lie between it and that neighbour.
    n = x.shape[0]
    pad = np.full((1, g.shape[1]), -np.inf)
    gp = np.concatenate([pad, g, pad])
    cand = (gp[1:-1] > gp[:-2]) & (gp[1:-1] >= gp[2:])
    span = xb - xa
    for k, j in zip(*np.nonzero(cand), strict=True):
        lo, hi = x[max(k - 1, 0)], x[min(k + 1, n - 1)]

        def neg(s: float, j: int = j) -> float:
            return -float(sign * f(np.array([s]), d)[0, j])

        res = minimize_scalar(
            neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13 * max(span, 1.0)}
        )
        best[j] = max(best[j], -float(res.fun))
    return best


def _square_integral_on(f: SegmentFn, d: int, xa: float, xb: float) -> FloatArray:
    mid, half = 0.5 * (xa + xb), 0.5 * (xb - xa)

    def rule(n: int) -> FloatArray:
        x, w = gauss_legendre(n)
        v = f(mid + half * x, d)
        return half * (w @ (v * v))

    n = _QUAD_START
    prev = rule(n)
    while n < _QUAD_MAX:
        n *= 2
        cur = rule(n)
        if np.all(np.abs(cur - prev) <= _QUAD_RTOL * np.maximum(np.abs(cur), 1e-300)):
            return cur
        prev = cur
    return prev


def _shape(traj: Trajectory, arr: FloatArray) -> FloatArray | float:
    arr = np.asarray(arr, dtype=np.float64)
    return float(arr[0]) if traj.scalar_joint else arr


def _peak(traj: Trajectory, derivative: int, window: Window) -> FloatArray | float:
    traj = _check_trajectory(traj)
    t_a, t_b = _window(traj, window)
    best = np.zeros(traj.n_joints)
    for seg, xa, xb in _pieces_in(traj, t_a, t_b):
        f = _segment_fn(traj, seg)
        for sign in (1.0, -1.0):
            best = np.maximum(best, _max_on(f, derivative, xa, xb, sign))
    return _shape(traj, best)


def _square_integral(traj: Trajectory, derivative: int, window: Window) -> FloatArray | float:
    traj = _check_trajectory(traj)
    t_a, t_b = _window(traj, window)
    total = np.zeros(traj.n_joints)
    for seg, xa, xb in _pieces_in(traj, t_a, t_b):
        total += _square_integral_on(_segment_fn(traj, seg), derivative, xa, xb)
    return _shape(traj, total)


# ------------------------------------------------------------------ public
def overshoot(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Largest excursion of the position outside the range of the knots it connects.

    Between consecutive via points ``q_{i-1}`` (at ``t_{i-1}``) and ``q_i`` the
    position should stay in ``[min(q_{i-1}, q_i), max(q_{i-1}, q_i)]``; the
    overshoot is the largest distance by which it leaves that range, over all
    such intervals (0 if it never does).

    Parameters
    ----------
    trajectory : Trajectory
    window : (t_a, t_b), optional
        Only the part of the trajectory inside ``[t_a, t_b]`` (seconds) counts; the
        range of an interval cut by the window is still that of its two knots.

    Returns
    -------
    (n_joints,) array, or float for a one-joint trajectory built from 1-D knots.
    Position unit, >= 0.

    Raises
    ------
    InputError
        `trajectory` is not a Trajectory; a malformed `window`.
    TimeDomainError
        `window` outside the trajectory's domain.

    Notes
    -----
    Breakpoints that are not via points (e.g. the free extra knots of a cubic)
    do not split an interval. Section 3 of the paper compares methods by this
    number ("overshoots").

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 4.0, -3.0]])  # 4t - 3t^2
    >>> round(overshoot(traj), 12)  # peak 4/3 at t = 2/3, knots 0 and 1
    0.333333333333
    """
    traj = _check_trajectory(trajectory)
    t_a, t_b = _window(traj, window)
    br = traj.breakpoints
    via = np.flatnonzero(traj.via_mask)
    q_via = np.asarray(traj.evaluate(br[via])).reshape(via.size, traj.n_joints)
    worst = np.zeros(traj.n_joints)
    for k in range(via.size - 1):
        lo_q = np.minimum(q_via[k], q_via[k + 1])
        hi_q = np.maximum(q_via[k], q_via[k + 1])
        for seg in range(int(via[k]), int(via[k + 1])):
            a, b = max(br[seg], t_a), min(br[seg + 1], t_b)
            if b <= a:
                continue
            f = _segment_fn(traj, seg)
            xa, xb = float(a - br[seg]), float(b - br[seg])
            above = _max_on(f, 0, xa, xb, 1.0) - hi_q
            below = _max_on(f, 0, xa, xb, -1.0) + lo_q  # -min(q) + lo = lo - min(q)
            worst = np.maximum(worst, np.maximum(above, below))
    return _shape(traj, worst)


def peak_velocity(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Largest absolute velocity (position unit / s), per joint.

    One-sided values at breakpoints count; see :func:`peak_jerk`.

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 3.0, -2.0]])  # 3t^2 - 2t^3
    >>> round(peak_velocity(traj), 12)  # 6t - 6t^2 peaks at t = 1/2
    1.5
    """
    return _peak(trajectory, 1, window)


def peak_acceleration(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Largest absolute acceleration (position unit / s**2), per joint.

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 3.0, -2.0]])
    >>> round(peak_acceleration(traj), 12)  # |6 - 12t| is 6 at both ends
    6.0
    """
    return _peak(trajectory, 2, window)


def peak_jerk(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Largest absolute jerk (position unit / s**3), per joint.

    Parameters
    ----------
    trajectory : Trajectory
    window : (t_a, t_b), optional
        Restrict to ``[t_a, t_b]`` seconds.

    Returns
    -------
    (n_joints,) array, or float for a one-joint trajectory built from 1-D knots.

    Raises
    ------
    InputError, TimeDomainError
        As :func:`overshoot`.

    Notes
    -----
    Each segment is evaluated on its closed interval with its own formula, so
    at a breakpoint both one-sided limits count and a jump counts by its larger
    side. Impulses (the Dirac jerk of a cubic spline that starts with nonzero
    acceleration, Section 3 of the paper) are not part of a Trajectory and are
    not counted.

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 3.0, -2.0]])
    >>> round(peak_jerk(traj), 12)
    12.0
    """
    return _peak(trajectory, 3, window)


def jerk_integral(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Integral of the squared jerk, ``int q'''(t)**2 dt`` (unit**2 / s**5), per joint.

    Parameters
    ----------
    trajectory : Trajectory
    window : (t_a, t_b), optional
        Integrate over ``[t_a, t_b]`` seconds only.

    Returns
    -------
    (n_joints,) array, or float for a one-joint trajectory built from 1-D knots.

    Raises
    ------
    InputError, TimeDomainError
        As :func:`overshoot`.

    Notes
    -----
    The objective minimised by the knot optimisation of Section 2.3 (ref. [6]
    of the paper). Computed by Gauss-Legendre quadrature per segment, exact for
    polynomials and converged to rounding for trigonometric segments.

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 2.0], [[0.0, 0.0, 0.0, 1.0]])  # t^3
    >>> round(jerk_integral(traj), 12)  # 36 * 2
    72.0
    """
    return _square_integral(trajectory, 3, window)


def acceleration_integral(trajectory: Trajectory, *, window: Window = None) -> FloatArray | float:
    """Integral of the squared acceleration (unit**2 / s**3), per joint.

    A measure of actuator effort (Section 5 of the paper). See
    :func:`jerk_integral` for the method.

    Examples
    --------
    >>> from splinetraj import Trajectory
    >>> traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 0.0, 1.0]])  # t^3
    >>> round(acceleration_integral(traj), 12)  # int (6t)^2 = 12
    12.0
    """
    return _square_integral(trajectory, 2, window)


def figures_of_merit(
    trajectory: Trajectory, *, window: Window = None
) -> dict[str, FloatArray | float]:
    """All figures of merit of :data:`FIGURES_OF_MERIT`, by name.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> fom = figures_of_merit(cubic_spline([0, 1, 2], [0, 1, 0]))
    >>> sorted(fom) == sorted(FIGURES_OF_MERIT)
    True
    """
    funcs = {
        "overshoot": overshoot,
        "peak_velocity": peak_velocity,
        "peak_acceleration": peak_acceleration,
        "peak_jerk": peak_jerk,
        "jerk_integral": jerk_integral,
        "acceleration_integral": acceleration_integral,
    }
    return {name: funcs[name](trajectory, window=window) for name in FIGURES_OF_MERIT}
