"""Exact limit checks: :func:`check_limits` and its report."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validation import as_choice, as_finite_scalar
from ..exceptions import InfeasibleLimitsError, InputError, LimitsError
from ..segments import readonly
from ..trajectory import Trajectory
from .extremes import Extremes, _extremes, _position_usage, _usage
from .spec import QUANTITIES, Limits

__all__ = ["Violation", "LimitsCheck", "check_limits"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Violation:
    """One quantity of one joint beyond its limit on one segment (at its worst point).

    Attributes
    ----------
    quantity : {'position', 'velocity', 'acceleration', 'jerk'}
    joint, segment : int
    time : float
        Where the segment's extreme value occurs, seconds.
    value, limit : float
        The extreme value and the limit it crosses (the lower limit for a
        negative excursion), position unit / s**r. For a sampled family (trigonometric
        segments) the value is the extreme found plus `accuracy`: the largest value the
        search cannot exclude, so that a check that passes is certain.
    ratio : float
        ``value / limit`` (> 1; for positions: the excursion from the centre of the
        range over the half range). ``ratio - 1`` is the relative excess; ``inf`` for
        a NaN or infinite value (which never passes).
    joint_name : str or None
        The joint's name, when the trajectory or the limits declare names.
    accuracy : float
        What `value` adds to the extreme the search attained (``Extremes.max_accuracy``
        or ``min_accuracy``; 0 for polynomial segments, whose extremes are exact, and
        usually 0 otherwise).
    """

    quantity: str
    joint: int
    segment: int
    time: float
    value: float
    limit: float
    ratio: float
    joint_name: str | None = None
    accuracy: float = 0.0

    def __str__(self) -> str:
        who = f"joint {self.joint}" + (f" ({self.joint_name})" if self.joint_name else "")
        if self.accuracy > 0.0:
            what = (f"may reach {self.value:.6g} near t={self.time:.6g} s (attained "
                    f"{self.value - self.accuracy:.9g}, accuracy {self.accuracy:.3g})")
        else:
            what = f"is {self.value:.6g} at t={self.time:.6g} s"
        return (f"{self.quantity} of {who} {what} (segment {self.segment}); "
                f"limit {self.limit:.6g}, ratio {self.ratio:.4f}")


@dataclass(frozen=True, eq=False)
class LimitsCheck:
    """Result of :func:`check_limits`.

    Attributes
    ----------
    violations : tuple of Violation
        Every (quantity, joint, segment) whose extreme crosses a limit, in time order.
    extremes : mapping quantity -> Extremes
        Exact extremes per segment and joint, for every limited quantity (sampled
        families: the extremes found and their accuracy).
    ratios : mapping quantity -> (n_segments, n_joints) array
        Fraction of the limit used (1 = at the limit), by the extremes plus their
        accuracy (what the verdict judges); the margin is ``1 - ratio``.
    limits : Limits
        The limits as checked: in the trajectory's unit and joint order
        (:meth:`Limits.for_trajectory`).
    rtol : float
        A ratio above ``1 + rtol`` is a violation.
    """

    violations: tuple[Violation, ...]
    extremes: Mapping[str, Extremes]
    ratios: Mapping[str, FloatArray]
    limits: Limits
    rtol: float

    @property
    def ok(self) -> bool:
        """True when no limit is violated."""
        return not self.violations

    def max_ratio(self, quantity: str | None = None) -> float:
        """Largest ratio of one quantity, or of all (1 = exactly at a limit)."""
        if quantity is not None:
            quantity = as_choice(quantity, "quantity", tuple(self.ratios))
            return float(self.ratios[quantity].max())
        return max((float(r.max()) for r in self.ratios.values()), default=0.0)

    def summary(self, max_lines: int = 20) -> str:
        """A readable table: per quantity and joint (by index) the peak, the limit, the
        ratio; then what was not checked and the violations (at most `max_lines`), which
        name the joints by name where known."""
        lines = []
        status = "OK" if self.ok else f"{len(self.violations)} violation(s)"
        lines.append(f"limits check: {status} (largest ratio {self.max_ratio():.4f})")
        lines.append(f"{'quantity':<13}{'joint':>5}{'min':>13}{'max':>13}{'ratio':>9}")
        for q, ext in self.extremes.items():
            ratio = self.ratios[q].max(axis=0)
            lo, hi = ext.min_value.min(axis=0), ext.max_value.max(axis=0)
            for j in range(ratio.size):
                flag = "  !" if ratio[j] > 1.0 + self.rtol else ""
                lines.append(
                    f"{q:<13}{j:>5}{lo[j]:>13.6g}{hi[j]:>13.6g}{ratio[j]:>9.4f}{flag}"
                )
        unchecked = self.unchecked
        if unchecked:
            lines.append("not checked (no limit given): " + "; ".join(unchecked))
        for v in self.violations[:max_lines]:
            lines.append("  " + str(v))
        if len(self.violations) > max_lines:
            lines.append(f"  ... and {len(self.violations) - max_lines} more")
        return "\n".join(lines)

    @property
    def unchecked(self) -> tuple[str, ...]:
        """What has no limit, so was not checked: whole quantities (``'jerk'``), or one
        joint's (``'velocity of joint 2'``: an infinite limit; ``'position of joint 0'``:
        no range)."""
        n_j = next(iter(self.ratios.values())).shape[1] if self.ratios else None
        return _unlimited(self.limits, n_j)

    def __str__(self) -> str:
        return self.summary()


def _unlimited(limits: Limits, n_joints: int | None) -> tuple[str, ...]:
    """Quantities without a limit, and (given `n_joints`) joints with an infinite one."""
    out = []
    for r, q in enumerate(QUANTITIES):
        hi = limits.max_position if r == 0 else getattr(limits, f"max_{q}")
        if hi is None:
            out.append(q)
        elif n_joints is not None:
            free = np.flatnonzero(~np.isfinite(np.broadcast_to(hi, (n_joints,))))
            out += [f"{q} of {limits.joint_label(int(j))}" for j in free]
    return tuple(out)


def _as_limits(limits: Any) -> Limits:
    if not isinstance(limits, Limits):
        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}")
    return limits


def _as_trajectory(trajectory: Any) -> Trajectory:
    if not isinstance(trajectory, Trajectory):
        raise InputError(
            f"`trajectory` must be a splinetraj.Trajectory; got {type(trajectory).__name__}"
        )
    return trajectory


def check_limits(trajectory: Trajectory, limits: Limits, *, rtol: float = 1e-12) -> LimitsCheck:
    """Exact extreme values per joint and segment, and every limit violation.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory of this library (cubic, trigonometric, mixed, scaled).
    limits : Limits
        Only the quantities with limits are checked.
    rtol : float
        Relative tolerance: a ratio above ``1 + rtol`` is a violation (the default
        forgives rounding only).

    Returns
    -------
    LimitsCheck
        ``ok``, ``violations`` (joint, segment, time, value, limit, ratio), the
        extremes and usage ratios per segment and joint, and ``summary()``.

    Raises
    ------
    LimitsError
        If `limits` is not a :class:`Limits`, has per-joint entries for another
        number of joints, or lacks a joint the trajectory names.
    UnitError
        Trajectory and limits declare different units other than rad/deg (rad <-> deg
        is converted exactly: :meth:`Limits.for_trajectory`).
    InputError
        If `trajectory` is not a :class:`Trajectory` or `rtol` is negative.

    Notes
    -----
    Extremes of derivative ``r`` on a segment lie at its ends (one-sided values:
    a jerk that jumps at a knot is checked on both sides) or at stationary
    points, the roots of derivative ``r + 1``. For polynomial segments (the
    cubics of eqs 1-3, quintic ends) these roots are computed exactly - closed
    form up to degree 2, companion-matrix eigenvalues above - in unit local time,
    vectorised over all segments and joints. For other families (the
    trigonometric segments of eqs 4-7) each segment is sampled at 65 points,
    every sign change of derivative ``r + 1`` is refined by safeguarded Newton
    steps to machine precision, and ``Extremes.max_accuracy`` / ``min_accuracy``
    bound what an unbracketed extremum (two stationary points in one cell) could
    add: such a cell has ``|derivative r + 2| <= M3 * delta`` and ``|derivative r +
    1| <= M3 * delta**2 / 2`` at both ends (``delta`` the cell width, ``M3`` a bound
    of ``|derivative r + 3|`` from the segment's coefficients); it is cut into
    sub-cells, whose sign changes are refined and whose flat ones are bounded by
    Taylor (:mod:`splinetraj._sampled`), so the accuracy is a bound, up to rounding,
    and exactly 0 unless a sub-cell is flat (a flat top, a rest). The verdict and the
    ratios count each extreme with its side's accuracy, so a check that passes is
    certain: no value of the trajectory lies beyond ``(1 + rtol)`` of a limit, up to
    rounding. The value
    of a trajectory at ``t_0`` and ``t_n`` is checked, not the jump from or to
    rest outside the trajectory (a clamped cubic starts with a non-zero
    acceleration unless its end accelerations are fixed).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    >>> report = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=10.0))
    >>> report.ok, round(report.max_ratio("velocity"), 6)
    (False, 1.5)
    >>> print(report.violations[0])
    velocity of joint 0 is 1.5 at t=0.5 s (segment 0); limit 1, ratio 1.5000
    """
    traj = _as_trajectory(trajectory)
    lim = _as_limits(limits)
    rtol = as_finite_scalar(rtol, "rtol")
    if rtol < 0:
        raise InputError(f"`rtol` must be >= 0; got {rtol!r}")
    n_j = traj.n_joints
    lim = lim.for_trajectory(traj)
    if traj.joint_names is not None and lim.joint_names is None:
        lim = lim.with_limits(joint_names=traj.joint_names)  # reports name the joints
    orders = ((0,) if lim.max_position is not None else ()) + lim.derivative_orders
    ext = _extremes(traj, orders)
    extremes: dict[str, Extremes] = {}
    ratios: dict[str, FloatArray] = {}
    # violations as arrays (quantity, joint, segment, time, value, limit, ratio), in the
    # order found: per quantity the upper side, then the lower, each by (segment, joint)
    parts: list[tuple[NDArray[Any], ...]] = []
    for r in orders:
        q = QUANTITIES[r]
        e = ext[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: `orders` hold limited ones only
            continue
        # The verdict is certified: a sampled family's extreme counts with what its
        # search cannot exclude beyond it (per side; 0 for polynomials).
        top, bottom = e.max_value + e.max_accuracy, e.min_value - e.min_accuracy
        usage = (_position_usage(e, lo, hi, inflate=True) if r == 0
                 else _usage(e, lo, hi, inflate=True))
        # Non-finite values never pass: NaN compares False, so it is flagged explicitly.
        bad_hi, bad_lo = ~np.isfinite(top), ~np.isfinite(bottom)
        usage = np.where(bad_hi | bad_lo, np.inf, usage)
        extremes[q] = e
        ratios[q] = readonly(usage)
        if r == 0:
            slack = rtol * (0.5 * hi - 0.5 * lo)  # halves first: hi - lo may overflow
            up = (top > hi + slack) | bad_hi
            down = (bottom < lo - slack) | bad_lo
        else:
            up = (top > hi * (1.0 + rtol)) | bad_hi
            down = (bottom < lo * (1.0 + rtol)) | bad_lo
        for side_mask, val, tim, lim_arr, acc in (
            (up, top, e.max_time, hi, e.max_accuracy),
            (down, bottom, e.min_time, lo, e.min_accuracy),
        ):
            s, j = np.nonzero(side_mask)
            if s.size == 0:
                continue
            v = val[s, j]
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                if r == 0:
                    ratio = np.abs(v - (0.5 * hi[j] + 0.5 * lo[j])) / (0.5 * hi[j] - 0.5 * lo[j])
                else:
                    ratio = v / lim_arr[j]
            ratio = np.where(np.isfinite(v), ratio, np.inf)
            parts.append((np.full(s.size, r), j, s, tim[s, j], v, lim_arr[j], ratio,
                          acc[s, j]))
    found: list[Violation] = []
    if parts:
        r_v, j_v, s_v, t_v, v_v, l_v, ratio_v, a_v = (
            np.concatenate(c) for c in zip(*parts, strict=True))
        # in time order, then quantity, then joint (stable: ties keep the order found)
        order = np.lexsort((j_v, r_v, t_v))
        names = lim.joint_names
        found = [
            Violation(QUANTITIES[r], j, s, t, v, lm, ratio, names[j] if names else None, acc)
            for r, j, s, t, v, lm, ratio, acc in zip(
                *(a[order].tolist() for a in (r_v, j_v, s_v, t_v, v_v, l_v, ratio_v, a_v)),
                strict=True)
        ]
    return LimitsCheck(
        tuple(found), MappingProxyType(extremes), MappingProxyType(ratios), lim, rtol
    )


def _with_info(
    traj: Trajectory, extra: Mapping[str, Any], like: Trajectory | None = None
) -> Trajectory:
    """`traj` with `extra` info entries, and the unit and joint names of `like` (the
    trajectory it was re-planned from) where it has none."""
    src = traj if like is None else like
    return Trajectory(
        traj.breakpoints,
        traj.blocks,
        traj.segment_block,
        traj.segment_index,
        via=traj.via_mask,
        method=traj.method,
        info={**traj.info, **extra},
        scalar_joint=traj.scalar_joint,
        unit=traj.unit or src.unit,
        joint_names=traj.joint_names or src.joint_names,
    )


def _raise_positions(traj: Trajectory, lim: Limits, original: Trajectory | None = None) -> None:
    """Raise if `traj` leaves the joint range. `original`: the trajectory `traj` was
    re-timed from by re-planning (per interval), which can move the path between the
    via points; the message then says which of the two paths crosses, and the
    exception carries `traj` for inspection."""
    if lim.max_position is None:
        return
    lim_p = Limits(min_position=lim.min_position, max_position=lim.max_position,
                   joint_names=lim.joint_names, unit=lim.unit)
    pos = check_limits(traj, lim_p)
    if pos.ok:
        return
    where = f"{pos.violations[0]} ({len(pos.violations)} violation(s))"
    keep = ("plan within the limits instead (trig_spline(..., limits=...) or "
            "min_time_spline keep the joint range)")
    if original is None:
        msg = (f"position limits are crossed by the path itself, which time scaling cannot "
               f"change: {where}; choose other via points or intervals, or {keep}")
    elif check_limits(original, lim_p).ok:
        msg = (f"position limits are crossed by the re-timed path: re-planning at the new "
               f"interval lengths moved the path between the via points, while the original "
               f"path stays inside the range: {where}; the re-timed trajectory is this "
               f"exception's `trajectory` attribute; try method='uniform' or {keep}")
    else:
        msg = (f"position limits are crossed by the original path and by the re-timed one: "
               f"{where} (re-timed path); the re-timed trajectory is this exception's "
               f"`trajectory` attribute; {keep}")
    raise InfeasibleLimitsError(msg, trajectory=traj)
