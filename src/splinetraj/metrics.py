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
The segment blocks answer (:class:`~splinetraj.segments.SegmentBlock`), as for
:func:`~splinetraj.check_limits`:

* Extrema: :meth:`SegmentBlock.extremes <splinetraj.segments.SegmentBlock.extremes>`,
  exact for polynomial segments (the ends and the real roots of the next
  derivative), for trigonometric segments samples refined by safeguarded Newton steps
  to the stationary points (to rounding; the tests check 1e-9 against closed forms).
  Ends are one-sided limits at knots.
* Integrals: :meth:`SegmentBlock.cost <splinetraj.segments.SegmentBlock.cost>`,
  Gauss-Legendre rules exact to rounding for each family.

A segment cut by the `window` (the window's ends inside it) is measured on its part:
extrema by the blocks' sampled search on that part, integrals (and those of a family
without an exact ``cost``) by Gauss-Legendre quadrature doubling the nodes (from 16)
until two results agree to 1e-14 relative.

Until issue 12 every segment was measured that way, with sampling plus bounded Brent
search for the extrema; the block's numbers differ from those by rounding only (the
paper's table, ``splinetraj reproduce``: at most 8.5e-14 relative, an overshoot that is
a difference of two positions; 2.3e-16 to 3.1e-15 for peaks and integrals).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._quadrature import gauss_legendre
from ._sampled import sampled_extremes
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

_QUAD_START = 16
_QUAD_MAX = 2048
_QUAD_RTOL = 1e-14

Window = tuple[float, float] | None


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


class _Pieces:
    """The parts of segments inside a window: segment, local start and length, and
    whether the part is the whole segment."""

    def __init__(self, traj: Trajectory, t_a: float, t_b: float, segments: range) -> None:
        br = traj.breakpoints
        seg = [i for i in segments if min(br[i + 1], t_b) > max(br[i], t_a)]
        self.traj = traj
        self.seg = np.array(seg, dtype=np.intp)
        lo, hi = np.maximum(br[self.seg], t_a), np.minimum(br[self.seg + 1], t_b)
        self.start = lo - br[self.seg]
        self.length = hi - lo
        self.whole = (lo == br[self.seg]) & (hi == br[self.seg + 1])

    def extremes(self, derivative: int) -> tuple[FloatArray, FloatArray]:
        """Largest and smallest value of `derivative` per piece and joint."""
        traj, r = self.traj, derivative
        n = self.seg.size
        mx, mn = np.empty((n, traj.n_joints)), np.empty((n, traj.n_joints))
        for k, rows, sel in self._by_block():
            block = traj.blocks[k]
            whole, cut = sel & self.whole, sel & ~self.whole
            if whole.any():
                got = block.extremes(rows[whole], self.length[whole], (r,), times=False)[r]
                mx[whole], mn[whole] = got[0], got[2]
            if cut.any():  # the blocks' sampled search, on the part inside the window
                got = sampled_extremes(block, rows[cut], self.length[cut], (r,),
                                       self.start[cut])[r]
                mx[cut], mn[cut] = got[0], got[2]
        return mx, mn

    def cost(self, derivative: int) -> FloatArray:
        """``int (y^(r))^2`` over the pieces, per joint."""
        total = np.zeros(self.traj.n_joints)
        by_quadrature = ~self.whole
        for k, rows, sel in self._by_block():
            block = self.traj.blocks[k]
            whole = sel & self.whole
            if whole.any():
                try:
                    total += block.cost(derivative, rows[whole], self.length[whole]).sum(axis=0)
                except NotImplementedError:  # a family without an exact cost
                    by_quadrature |= whole
        for i in np.flatnonzero(by_quadrature):
            total += _square_integral_on(self.traj, int(self.seg[i]), derivative,
                                         float(self.start[i]), float(self.length[i]))
        return total

    def _by_block(self) -> list[tuple[int, NDArray[np.intp], NDArray[np.bool_]]]:
        """(block, row of every piece in its block, pieces in this block) per block."""
        blocks = self.traj.segment_block[self.seg]
        rows = self.traj.segment_index[self.seg]
        return [(int(k), rows, blocks == k) for k in np.unique(blocks)]


def _square_integral_on(traj: Trajectory, seg: int, d: int, xa: float, length: float
                        ) -> FloatArray:
    """``int (y^(d))^2`` over local times ``[xa, xa + length]`` of segment `seg` (a part
    cut by a window): Gauss-Legendre, doubling the nodes until converged."""
    mid, half = xa + 0.5 * length, 0.5 * length

    def rule(n: int) -> FloatArray:
        x, w = gauss_legendre(n)
        v = traj.evaluate_segment(seg, mid + half * x, d)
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


def _pieces(traj: Trajectory, window: Window, segments: range | None = None) -> _Pieces:
    t_a, t_b = _window(traj, window)
    return _Pieces(traj, t_a, t_b, range(traj.n_segments) if segments is None else segments)


def _peak(traj: Trajectory, derivative: int, window: Window) -> FloatArray | float:
    traj = _check_trajectory(traj)
    mx, mn = _pieces(traj, window).extremes(derivative)
    best = np.zeros(traj.n_joints)
    if mx.size:
        best = np.maximum(best, np.maximum(mx.max(axis=0), -mn.min(axis=0)))
    return _shape(traj, best)


def _square_integral(traj: Trajectory, derivative: int, window: Window) -> FloatArray | float:
    traj = _check_trajectory(traj)
    return _shape(traj, _pieces(traj, window).cost(derivative))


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
    _window(traj, window)
    br = traj.breakpoints
    via = np.flatnonzero(traj.via_mask)
    q_via = np.asarray(traj.evaluate(br[via])).reshape(via.size, traj.n_joints)
    worst = np.zeros(traj.n_joints)
    for k in range(via.size - 1):
        lo_q = np.minimum(q_via[k], q_via[k + 1])
        hi_q = np.maximum(q_via[k], q_via[k + 1])
        mx, mn = _pieces(traj, window, range(int(via[k]), int(via[k + 1]))).extremes(0)
        for above, below in zip(mx - hi_q, lo_q - mn, strict=True):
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
